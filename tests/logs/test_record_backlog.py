"""The recorder's memory is bounded when the traffic outruns its writer.

The soak (``benchmarks/soak.py``) found the recorder growing by 70 MiB in four simulated hours:
its queue from Zenoh's callback to the writer thread had no bound, and the writer (validating
each alert with python-jsonschema, about 70 us apiece) was slower than a long fire's alerts.
Here a real recorder on a real Zenoh link is given a writer made slow on purpose (a live sink
that takes 2 ms a message) and a burst of alerts: the queue stays within its bound, the excess
is dropped and counted (never lost silently), and the file says so. The faster validation that
fixed the soak must accept and refuse exactly what :func:`logs.decode` does."""

from __future__ import annotations

import json
import threading
import time
import tracemalloc
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from mcap.reader import make_reader

from logs import ZenohOptions, free_tcp_endpoint, open_session
from logs._record_process import Capture, record
from logs._recorder import ChannelSpec, Recorder

SITE = "backlog"
BACKLOG_BYTES = 256 * 1024
BURST = 20_000


def _alert(x: int, y: int, seq: int) -> dict[str, Any]:
    return {
        "version": 1,
        "x": x,
        "y": y,
        "seq": seq,
        "stamp_ns": 1_000 + seq,
        "sim_s": seq * 0.5,
        "temperature_c": 80.0,
        "rule": "threshold",
    }


class _SlowSink:
    """A Foxglove-like live sink that takes 2 ms a message: the writer can do 500 a second."""

    def __init__(self) -> None:
        self.sent = 0

    def send(self, spec: ChannelSpec, data: bytes, *, log_time_ns: int) -> None:
        self.sent += 1
        time.sleep(0.002)


@pytest.fixture
def publisher() -> Iterator[tuple[Any, ZenohOptions]]:
    endpoint = free_tcp_endpoint()
    with open_session(ZenohOptions(site=SITE, listen=(endpoint,))) as session:
        yield session, ZenohOptions(site=SITE, connect=(endpoint,))


def test_a_writer_slower_than_the_traffic_stays_within_its_backlog(
    tmp_path: Path, publisher: tuple[Any, ZenohOptions]
) -> None:
    session, options = publisher
    out = tmp_path / "burst.mcap"
    stop, ready = threading.Event(), threading.Event()
    result: dict[str, Any] = {}
    tracemalloc.start()
    try:

        def body() -> None:
            result["report"] = record(
                options, out, stop=stop, on_ready=ready.set, live=_SlowSink(),
                max_backlog_bytes=BACKLOG_BYTES,
            )  # fmt: skip

        thread = threading.Thread(target=body)
        thread.start()
        try:
            assert ready.wait(10)
            pub = session.declare_publisher(f"fireline/{SITE}/wsan/alerts/**")
            deadline = time.monotonic() + 10
            while not pub.matching_status.matching:
                assert time.monotonic() < deadline, "the recorder never matched"
                time.sleep(0.02)
            pub.undeclare()
            payloads = [json.dumps(_alert(i % 30, i // 30 % 30, i)).encode() for i in range(BURST)]
            base, _ = tracemalloc.get_traced_memory()
            tracemalloc.reset_peak()
            for i, data in enumerate(payloads):
                session.put(f"fireline/{SITE}/wsan/alerts/{i % 30}/{i // 30 % 30}", data)
            time.sleep(0.5)  # the last samples cross the link
            _, peak = tracemalloc.get_traced_memory()
        finally:
            stop.set()
            thread.join(60)
        assert not thread.is_alive()
    finally:
        tracemalloc.stop()
    report = result["report"]
    # Unbounded, the queue held most of the burst: 20,000 alerts of ~400 bytes (8 MiB and more).
    assert report.peak_backlog_bytes <= BACKLOG_BYTES
    assert peak - base < 4 * 2**20, f"memory grew {(peak - base) / 2**20:.1f} MiB in the burst"
    assert report.dropped > 0, "the slowed writer kept up: the test did not overload it"
    # Nothing is lost silently: every sample received is written or counted as dropped.
    assert report.received == report.written + report.dropped
    assert report.lost == report.dropped
    with out.open("rb") as f:
        reader = make_reader(f)
        counts = next(m.metadata for m in reader.iter_metadata() if m.name == "fireline.counts")
        logs = [
            json.loads(m.data)["message"]
            for _, ch, m in reader.iter_messages()
            if ch.topic == "/log"
        ]
        alerts = sum(1 for _, ch, _ in reader.iter_messages() if "wsan/alerts" in ch.topic)
    assert counts["dropped"] == str(report.dropped)
    assert alerts == report.written
    assert any("MiB behind" in line for line in logs), logs


def test_a_channel_per_alert_cell_costs_under_a_kilobyte_and_a_half(tmp_path: Path) -> None:
    """Each alert cell is a channel of its own (10,000 in the soak); each once held its own
    1.8 KB copy of the alert schema's bytes. What is left per channel is the format's: the
    channel record the summary repeats, and the writer's entries for it."""
    with Recorder(tmp_path / "cells.mcap", flush_interval_s=None) as rec:
        capture = Capture(recorder=rec, site=SITE)
        capture.handle(f"fireline/{SITE}/wsan/alerts/0/0", json.dumps(_alert(0, 0, 0)).encode(), 1)
        payloads = [
            (f"fireline/{SITE}/wsan/alerts/{i % 50}/{i // 50}", json.dumps(_alert(i % 50, i // 50, i)).encode())
            for i in range(1, 2001)
        ]  # fmt: skip
        tracemalloc.start()
        try:
            before, _ = tracemalloc.get_traced_memory()
            for i, (key_, data) in enumerate(payloads):
                capture.handle(key_, data, 2 + i)
            rec.flush()
            after, _ = tracemalloc.get_traced_memory()
        finally:
            tracemalloc.stop()
    per_channel = (after - before) / len(payloads)
    assert per_channel < 1500, f"{per_channel:.0f} bytes per alert channel"
