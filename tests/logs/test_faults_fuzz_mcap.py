"""MCAP files given to ``fireline log info|cat|recover``: a real recording truncated anywhere,
with bytes flipped, or replaced by random bytes gives a result or a RecordingError (exit 1 with
a message), never a crash or a hang; recover never writes over its input and what it writes
reads back."""

from __future__ import annotations

import json
import struct
import tempfile
from pathlib import Path

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from gcs.cli import main
from logs import LogError
from logs._inspect import cat, info
from logs._recorder import ChannelSpec, Recorder
from logs._recover import recover

SCHEMA = {"type": "object", "properties": {"n": {"type": "integer"}}, "required": ["n"]}
SPECS = [
    ChannelSpec.json(f"fireline/fz/{name}", schema_name=f"fz.{name}", schema=SCHEMA)
    for name in ("alerts", "incidents")
]


def _real_file(path: Path, compression: str) -> bytes:
    with Recorder(
        path,
        compression=compression,
        chunk_size_bytes=2048,  # type: ignore[arg-type]
        metadata={"fireline": {"site": "fz"}},
    ) as rec:
        for n in range(300):
            rec.write(
                SPECS[n % 2],
                json.dumps({"n": n}).encode(),
                log_time_ns=10**9 + n * 10**6,
                publish_time_ns=n,
            )
    return path.read_bytes()


with tempfile.TemporaryDirectory() as _tmp:
    REAL = {c: _real_file(Path(_tmp) / f"{c}.mcap", c) for c in ("zstd", "none")}


def _every_reader(path: Path) -> None:
    """Each reader either answers or raises the package's typed error; the input is untouched."""
    before = path.read_bytes()
    try:
        got = info(path)
        assert got.as_json() is not None
    except LogError as exc:
        assert str(exc)
    try:
        lines = list(cat(path))
        assert all("topic" in line for line in lines)
    except LogError as exc:
        assert str(exc)
    out = path.with_name("out.mcap")
    try:
        result = recover(path, out)
    except LogError as exc:
        assert str(exc)
        assert not out.exists()  # nothing half-written is left behind
    else:
        again = info(out)  # what recover writes is a whole, readable file
        assert again.as_json() is not None
        assert result.messages == sum(1 for _ in cat(out))
        out.unlink()
    assert path.read_bytes() == before


def _case(data: bytes) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "in.mcap"
        path.write_bytes(data)
        _every_reader(path)


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(sorted(REAL)), st.floats(0.0, 1.0))
def test_truncated_anywhere(compression: str, fraction: float) -> None:
    data = REAL[compression]
    _case(data[: int(len(data) * fraction)])


@settings(max_examples=60, deadline=None)
@given(
    st.sampled_from(sorted(REAL)),
    st.lists(
        st.tuples(st.floats(0.0, 1.0, exclude_max=True), st.integers(0, 255)),
        min_size=1,
        max_size=6,
    ),
)
@example("zstd", [(0.2972625585835331, 1)])  # a chunk's length of petabytes (MemoryError)
@example("none", [(0.46814556430399007, 128)])  # a length past 2**63 inside a chunk
@example("zstd", [(0.5710995361458249, 224)])  # a zstd frame claiming petabytes (MemoryError)
@example("zstd", [(0.90625, 1)])  # an index pointing before the file's start (EINVAL)
def test_bytes_corrupted(compression: str, flips: list[tuple[float, int]]) -> None:
    data = bytearray(REAL[compression])
    for where, value in flips:
        data[int(where * len(data))] = value
    _case(bytes(data))


@pytest.mark.parametrize("compression", sorted(REAL))
def test_a_chunk_length_of_petabytes_is_a_damaged_record(compression: str) -> None:
    # A flipped high byte of a chunk's records length (found by the test above): the reader must not
    # try to allocate what the length says.
    data = bytearray(REAL[compression])
    at = 8  # past the magic: walk the records (opcode, length, body) to the first chunk
    while data[at] != 0x06:
        at += 9 + struct.unpack_from("<Q", data, at + 1)[0]
    # A chunk's body: start and end time, uncompressed size, CRC, compression, records length.
    named = at + 9 + 8 + 8 + 8 + 4
    records_length_at = named + 4 + struct.unpack_from("<I", data, named)[0]
    data[records_length_at + 7] = 0x01  # its top byte: 2**56 bytes and more
    _case(bytes(data))


@settings(max_examples=40, deadline=None)
@given(st.binary(max_size=600))
def test_random_bytes(data: bytes) -> None:
    # Random bytes behind a real magic number too: the reader gets past the first check.
    _case(data)
    _case(REAL["none"][:8] + data)


def test_the_cli_says_why_and_exits_1(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"\x89MCAP0\r\n" + b"\xff" * 64)
    for sub in ("info", "cat"):
        assert main(["log", sub, str(bad)]) in (0, 1)
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file at all")
    for sub in ("info", "cat", "recover"):
        assert main(["log", sub, str(junk)]) == 1, sub
        assert "not an MCAP file" in capsys.readouterr().err
    assert not (tmp_path / "junk.recovered.mcap").exists()
