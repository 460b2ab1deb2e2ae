"""The typed MCAP writer: round trip through the mcap reader, compression, flushing, splits."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader

from logs import RecordingError
from logs._recorder import ChannelSpec, Recorder, part_path

SCHEMA = {"type": "object", "properties": {"n": {"type": "integer"}}, "required": ["n"]}
SPEC = ChannelSpec.json("fireline/t/a", schema_name="t.A", schema=SCHEMA, metadata={"k": "v"})


def _read(path: Path) -> list[tuple[str, int, int, bytes]]:
    with open(path, "rb") as f:
        reader = make_reader(f)
        return [
            (ch.topic, m.log_time, m.publish_time, m.data)
            for _, ch, m in reader.iter_messages(log_time_order=False)
        ]


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_round_trip_through_the_mcap_reader(tmp_path: Path, compression: str) -> None:
    out = tmp_path / "a.mcap"
    with Recorder(out, compression=compression, metadata={"fireline": {"site": "t"}}) as rec:  # type: ignore[arg-type]
        for n in range(100):
            rec.write(SPEC, json.dumps({"n": n}).encode(), log_time_ns=1000 + n, publish_time_ns=n)
    got = _read(out)
    assert [json.loads(d)["n"] for _, _, _, d in got] == list(range(100))
    assert got[5][:3] == ("fireline/t/a", 1005, 5)
    with open(out, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        assert summary.statistics.message_count == 100
        (schema,) = summary.schemas.values()
        assert (schema.name, schema.encoding, json.loads(schema.data)) == (
            "t.A",
            "jsonschema",
            SCHEMA,
        )
        (channel,) = summary.channels.values()
        assert channel.message_encoding == "json"
        assert channel.metadata == {"k": "v"}
        chunk_compression = {c.compression for c in summary.chunk_indexes}
        assert chunk_compression == {"" if compression == "none" else compression}
        assert dict((m.name, m.metadata) for m in reader.iter_metadata())["fireline"] == {
            "site": "t"
        }


def test_time_based_flush_puts_messages_on_disk_before_close(tmp_path: Path) -> None:
    """With 1 MiB chunks the raw writer would hold these in memory; the recorder must not."""
    out = tmp_path / "f.mcap"
    rec = Recorder(out, flush_interval_s=0.2)
    try:
        for n in range(50):
            rec.write(SPEC, b'{"n": %d}' % n, log_time_ns=n + 1)
        deadline = time.monotonic() + 2.0
        while time.monotonic() < deadline and b'{"n": 49}' not in _uncompressed(out):
            time.sleep(0.05)
        assert b'{"n": 49}' in _uncompressed(out)
    finally:
        rec.close()


def _uncompressed(path: Path) -> bytes:
    """Every message payload readable from the file so far (it has no summary yet)."""
    from logs._read import read_messages

    return b"".join(m.data for m in read_messages(path))


def test_split_by_duration_makes_complete_parts(tmp_path: Path) -> None:
    out = tmp_path / "s.mcap"
    with Recorder(out, split_duration_s=1.0, metadata={"fireline": {"site": "t"}}) as rec:
        for n in range(30):  # 0.0, 0.1, ... 2.9 s
            rec.write(SPEC, b'{"n": %d}' % n, log_time_ns=n * 100_000_000)
    assert rec.paths == (out, part_path(out, 1), part_path(out, 2))
    counts = [len(_read(p)) for p in rec.paths]
    assert counts == [10, 10, 10]
    for index, path in enumerate(rec.paths):
        with open(path, "rb") as f:
            meta = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
        assert meta["fireline"] == {"site": "t"}
        assert meta["fireline.part"]["part"] == str(index)


def test_split_by_size(tmp_path: Path) -> None:
    out = tmp_path / "z.mcap"
    payload = json.dumps({"n": 1, "pad": "x" * 1000}).encode()
    with Recorder(out, compression="none", chunk_size_bytes=4096, split_size_bytes=20_000) as rec:
        for n in range(100):
            rec.write(SPEC, payload, log_time_ns=n + 1)
    assert len(rec.paths) >= 4
    assert sum(len(_read(p)) for p in rec.paths) == 100
    # Each part stops soon after the limit: at most one chunk over.
    assert all(p.stat().st_size < 20_000 + 8192 for p in rec.paths)


def test_bad_options_and_use_after_close(tmp_path: Path) -> None:
    with pytest.raises(RecordingError, match="compression"):
        Recorder(tmp_path / "x.mcap", compression="gzip")  # type: ignore[arg-type]
    with pytest.raises(RecordingError, match="split duration"):
        Recorder(tmp_path / "x.mcap", split_duration_s=0)
    (tmp_path / "plain").write_text("")
    with pytest.raises(RecordingError, match=r"plain/x\.mcap"):
        Recorder(tmp_path / "plain" / "x.mcap")
    rec = Recorder(tmp_path / "c.mcap")
    rec.close()
    rec.close()  # safe to repeat
    with pytest.raises(RecordingError, match="closed"):
        rec.write(SPEC, b"{}", log_time_ns=1)


@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    messages=st.lists(
        st.tuples(
            st.sampled_from(["a", "b", "c/d"]),
            st.binary(max_size=300),
            st.integers(min_value=0, max_value=10**12),
        ),
        max_size=60,
    ),
    compression=st.sampled_from(["zstd", "lz4", "none"]),
    split_s=st.none() | st.floats(min_value=1.0, max_value=500.0),
)
def test_every_message_comes_back_across_parts(
    tmp_path_factory: pytest.TempPathFactory,
    messages: list[tuple[str, bytes, int]],
    compression: str,
    split_s: float | None,
) -> None:
    out = tmp_path_factory.mktemp("prop") / "p.mcap"
    messages = sorted(messages, key=lambda m: m[2])  # the recorder writes in arrival order
    specs = {t: ChannelSpec(topic=t, message_encoding="raw") for t in ("a", "b", "c/d")}
    with Recorder(
        out, compression=compression, split_duration_s=split_s, chunk_size_bytes=512
    ) as rec:  # type: ignore[arg-type]
        for topic, data, t in messages:
            rec.write(specs[topic], data, log_time_ns=t, publish_time_ns=t + 1)
    got = [(topic, t, data) for p in rec.paths for topic, t, _, data in _read(p)]
    assert got == [(topic, t, data) for topic, data, t in messages]
