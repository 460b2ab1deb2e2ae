"""``logs.message_count``: what a drill's report asks of a recording of hours, without reading
every message when the file has its summary."""

from __future__ import annotations

import json
import tracemalloc
from pathlib import Path

import pytest

from logs import RecordingError, info, message_count
from logs._record_process import Capture
from logs._recorder import Recorder

T0 = 1_700_000_000_000_000_000


def _alert(x: int, y: int, t: int) -> bytes:
    return json.dumps(
        {"version": 1, "x": x, "y": y, "seq": 0, "stamp_ns": t, "sim_s": 1.0,
         "temperature_c": 95.0, "rule": "threshold"}
    ).encode()  # fmt: skip


def _recording(path: Path, n: int, chunk_size_bytes: int = 1024 * 1024) -> Path:
    with Recorder(
        path, metadata={"fireline": {"site": "drill"}}, chunk_size_bytes=chunk_size_bytes
    ) as rec:
        cap = Capture(recorder=rec, site="drill")
        for i in range(n):
            t = T0 + i * 1_000_000
            x, y = i % 10, i // 10 % 10  # a channel per cell, as in a drill: 100 of them
            cap.handle(f"fireline/drill/wsan/alerts/{x}/{y}", _alert(x, y, t), t)
    return path


def test_the_count_of_a_finished_file_comes_from_its_summary(tmp_path: Path) -> None:
    path = _recording(tmp_path / "drill.mcap", 6000)
    assert message_count(path) == info(path).messages == 6000
    # From the summary (the channels and chunk indexes), not through the 6000 messages.
    tracemalloc.start()
    try:
        message_count(path)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    tracemalloc.start()
    try:
        info(path)
        _, peak_info = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < peak_info / 4


def test_a_file_cut_short_is_counted_through(tmp_path: Path) -> None:
    # Small chunks: a file of many, so that the cut falls after some and before the rest
    # whatever the timing (the recorder also closes a chunk every half second of wall time).
    path = _recording(tmp_path / "drill.mcap", 6000, chunk_size_bytes=32 * 1024)
    cut = tmp_path / "cut.mcap"
    whole = path.read_bytes()
    cut.write_bytes(whole[: len(whole) // 2])  # no summary, no footer
    readable = info(cut).messages
    assert 0 < readable < 6000
    assert message_count(cut) == readable


def test_not_a_recording_is_a_recording_error(tmp_path: Path) -> None:
    bad = tmp_path / "notes.mcap"
    bad.write_text("not a recording")
    with pytest.raises(RecordingError, match="not an MCAP file"):
        message_count(bad)
    with pytest.raises(RecordingError):
        message_count(tmp_path / "missing.mcap")
