"""Replay: recorded alerts re-published into a live Zenoh subscriber, in order, on a new site."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path
from typing import Any

import pytest
import zenoh

from gcs.cli import main
from logs import RecordingError, ZenohOptions, free_tcp_endpoint, open_session
from logs._record_process import Capture
from logs._recorder import Recorder
from logs._replay import plan, replay

T0 = 1_700_000_000_000_000_000
MS = 1_000_000
CELLS = [(3, 4), (9, 1), (3, 4), (0, 7), (9, 1), (5, 5), (0, 7), (2, 2)]


def _alert(x: int, y: int, seq: int) -> bytes:
    return json.dumps(
        {
            "version": 1,
            "x": x,
            "y": y,
            "seq": seq,
            "stamp_ns": T0 + seq,
            "sim_s": seq * 0.1,
            "temperature_c": 88.0,
            "rule": "threshold",
        }
    ).encode()


def _vehicle(t: int) -> bytes:
    return json.dumps(
        {
            "version": 1,
            "sysid": 1,
            "stamp_ns": t,
            "sim_s": 0.0,
            "lat_deg": 45.0,
            "lon_deg": 7.0,
            "x_m": 0.0,
            "y_m": 0.0,
            "heading_deg": 0.0,
            "speed_m_s": 0.0,
            "pump_on": False,
        }
    ).encode()


@pytest.fixture
def drill(tmp_path: Path) -> Path:
    """Alerts from several cells among vehicle traffic, 20 ms apart (160 ms in all)."""
    out = tmp_path / "drill.mcap"
    with Recorder(out) as rec:
        cap = Capture(recorder=rec, site="drill")
        for seq, (x, y) in enumerate(CELLS):
            t = T0 + seq * 20 * MS
            cap.handle(f"fireline/drill/wsan/alerts/{x}/{y}", _alert(x, y, seq), t)
            cap.handle("fireline/drill/sim/vehicles/1", _vehicle(t), t + 1)
        cap.handle("fireline/drill/wsan/alerts/1/1", b"not json", T0 + 200 * MS)
    return out


def test_replayed_alerts_arrive_in_recorded_order_on_the_new_site(drill: Path) -> None:
    endpoint = free_tcp_endpoint()
    got: list[tuple[str, bytes]] = []
    done = threading.Event()

    def on_sample(sample: Any) -> None:
        got.append((str(sample.key_expr), sample.payload.to_bytes()))
        if len(got) == len(CELLS) + 1:
            done.set()

    with (
        open_session(ZenohOptions(site="whatif", listen=(endpoint,))) as live,
        open_session(ZenohOptions(site="whatif", connect=(endpoint,))) as player,
    ):
        sub = live.declare_subscriber("fireline/**", on_sample)
        try:
            pub = player.declare_publisher("fireline/whatif/wsan/alerts/0/0")
            deadline = time.monotonic() + 10
            while not pub.matching_status.matching:
                assert time.monotonic() < deadline
                time.sleep(0.02)
            pub.undeclare()

            def put(key: str, data: bytes) -> None:
                player.put(key, data, congestion_control=zenoh.CongestionControl.BLOCK)

            report = replay(drill, put, rate=0, topics=["*/wsan/alerts/*"], site="whatif")
            assert done.wait(10)
        finally:
            sub.undeclare()
    assert report.published == len(CELLS) + 1
    expected = [
        (f"fireline/whatif/wsan/alerts/{x}/{y}", _alert(x, y, seq))
        for seq, (x, y) in enumerate(CELLS)
    ]
    assert got[: len(CELLS)] == expected  # same alerts, same bytes, same order
    assert got[-1] == ("fireline/whatif/wsan/alerts/1/1", b"not json")  # evidence, replayed too
    # The incidents a ground control opens follow each cell's first alert: same order.
    first_seen = list(dict.fromkeys(k for k, _ in got[: len(CELLS)]))
    assert first_seen == [f"fireline/whatif/wsan/alerts/{x}/{y}" for x, y in dict.fromkeys(CELLS)]


def test_pace_rate_start_and_loop(drill: Path) -> None:
    sent: list[tuple[float, str]] = []

    def put(key: str, data: bytes) -> None:
        sent.append((time.monotonic(), key))

    report = replay(drill, put, rate=1.0, topics=["*/wsan/alerts/*"])
    span = sent[-1][0] - sent[0][0]
    assert report.published == 9
    assert 0.19 <= span < 0.6  # recorded 200 ms apart end to end
    sent.clear()
    replay(drill, put, rate=4.0, topics=["*/wsan/alerts/*"])
    assert sent[-1][0] - sent[0][0] < 0.19

    items = plan(drill, start_s=0.1)
    assert all(log_ns >= T0 + 100 * MS for log_ns, _, _ in items)
    assert not any(key.startswith("/") for _, key, _ in plan(drill))  # derived never published

    stop = threading.Event()
    count = [0]

    def put_and_stop(key: str, data: bytes) -> None:
        count[0] += 1
        if count[0] == 25:
            stop.set()

    looped = replay(drill, put_and_stop, rate=0, topics=["*/alerts/*"], loop=True, stop=stop)
    assert looped.passes >= 3
    assert looped.published == 25

    with pytest.raises(RecordingError, match="rate"):
        replay(drill, put, rate=-1)


def test_replay_from_the_cli(drill: Path, capsys: pytest.CaptureFixture[str]) -> None:
    endpoint = free_tcp_endpoint()
    got: list[str] = []
    with open_session(ZenohOptions(site="cli", listen=(endpoint,))) as live:
        sub = live.declare_subscriber("fireline/cli/**", lambda s: got.append(str(s.key_expr)))
        try:
            code = main(
                [
                    "replay",
                    str(drill),
                    "--rate",
                    "0",
                    "--site",
                    "cli",
                    "--connect",
                    endpoint,
                    "--topic",
                    "*/sim/vehicles/*",
                ]
            )
            deadline = time.monotonic() + 5
            while len(got) < len(CELLS) and time.monotonic() < deadline:
                time.sleep(0.02)
        finally:
            sub.undeclare()
    assert code == 0
    assert "published 8 messages" in capsys.readouterr().err
    assert got == ["fireline/cli/sim/vehicles/1"] * len(CELLS)


def test_foreign_file_replays_only_its_fireline_keys(tmp_path: Path) -> None:
    from mcap.writer import Writer

    path = tmp_path / "foreign.mcap"
    with open(path, "wb") as f:
        w = Writer(f)
        w.start(profile="", library="someone-else")
        cam = w.register_channel("/camera", "cdr", 0)
        alerts = w.register_channel("fireline/old/wsan/alerts/1/1", "json", 0)
        # Written out of log-time order: replay must still publish in log-time order.
        w.add_message(alerts, log_time=3 * MS, data=b"third", publish_time=0)
        w.add_message(cam, log_time=1 * MS, data=b"\x00", publish_time=0)
        w.add_message(alerts, log_time=2 * MS, data=b"second", publish_time=0)
        w.finish()
    sent: list[tuple[str, bytes]] = []
    seen: list[tuple[int, int]] = []
    report = replay(
        path,
        lambda k, d: sent.append((k, d)),
        rate=0,
        site="new",
        progress=lambda done, total, t_s: seen.append((done, total)),
    )
    assert sent == [
        ("fireline/new/wsan/alerts/1/1", b"second"),
        ("fireline/new/wsan/alerts/1/1", b"third"),
    ]
    assert seen == [(1, 2), (2, 2)]
    assert report.passes == 1
