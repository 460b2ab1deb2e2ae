"""The recorder on a real Zenoh network on loopback: everything it hears ends up in the file."""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import zenoh
from mcap.reader import make_reader
from pymavlink.dialects.v20 import ardupilotmega as mav

from logs import ZenohOptions, free_tcp_endpoint, open_session
from logs._record_process import RecordingReport, record, recording_metadata

SITE = "rectest"


def alert(x: int, y: int, seq: int) -> bytes:
    return json.dumps(
        {
            "version": 1,
            "x": x,
            "y": y,
            "seq": seq,
            "stamp_ns": 1_000 + seq,
            "sim_s": seq * 0.5,
            "temperature_c": 80.0,
            "rule": "threshold",
        }
    ).encode()


def wait_matched(pub: Any, timeout_s: float = 10.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not pub.matching_status.matching:
        assert time.monotonic() < deadline, "the recorder's subscriber never matched"
        time.sleep(0.02)


@pytest.fixture
def network() -> Iterator[tuple[Any, ZenohOptions]]:
    """A publishing peer listening on a free loopback port, and options to connect to it."""
    endpoint = free_tcp_endpoint()
    with open_session(ZenohOptions(site=SITE, listen=(endpoint,))) as session:
        yield session, ZenohOptions(site=SITE, connect=(endpoint,))


def run_recorder(options: ZenohOptions, out: Path, **kw: Any) -> tuple[threading.Event, Any]:
    stop, ready = threading.Event(), threading.Event()
    result: dict[str, RecordingReport] = {}

    def body() -> None:
        result["report"] = record(options, out, stop=stop, on_ready=ready.set, **kw)

    thread = threading.Thread(target=body)
    thread.start()
    assert ready.wait(10)

    def finish() -> RecordingReport:
        stop.set()
        thread.join(10)
        assert not thread.is_alive()
        return result["report"]

    return stop, finish


def test_records_every_message_valid_or_not(
    network: tuple[Any, ZenohOptions], tmp_path: Path
) -> None:
    session, options = network
    out = tmp_path / "drill.mcap"
    meta = recording_metadata(
        site=SITE, speedup=20.0, map_name="forest.map", planner="astar", scenario="s1"
    )
    _, finish = run_recorder(options, out, metadata=meta)
    try:
        alerts = session.declare_publisher(
            f"fireline/{SITE}/wsan/alerts/3/4", congestion_control=zenoh.CongestionControl.BLOCK
        )
        wait_matched(alerts)
        link = mav.MAVLink(None, srcSystem=1, srcComponent=1)
        for seq in range(200):
            alerts.put(alert(3, 4, seq))
        session.put(f"fireline/{SITE}/wsan/alerts/3/4", b'{"version": 1, "x": "three"}')
        session.put(
            f"fireline/{SITE}/gcs/mavlink/1/rx", link.heartbeat_encode(10, 3, 0, 0, 0).pack(link)
        )
        session.put(
            f"fireline/{SITE}/gcs/mavlink/1/rx",
            link.statustext_encode(4, b"Low battery").pack(link),
        )
        session.put(f"fireline/{SITE}/unknown/thing", b"\x00\xff raw")
        session.put("fireline/othersite/wsan/alerts/1/1", alert(1, 1, 0))  # not our site
        time.sleep(0.3)
    finally:
        report = finish()
    assert report.received == 204
    assert report.written == 204
    assert report.invalid == 1
    assert report.lost == 0
    with open(out, "rb") as f:
        reader = make_reader(f)
        by_topic: dict[str, list[bytes]] = {}
        for _, channel, message in reader.iter_messages():
            by_topic.setdefault(channel.topic, []).append(message.data)
        meta_read = {m.name: m.metadata for m in reader.iter_metadata()}
        summary = reader.get_summary()
    alert_key = f"fireline/{SITE}/wsan/alerts/3/4"
    assert [json.loads(d)["seq"] for d in by_topic[alert_key]] == list(range(200))
    assert by_topic[f"/invalid/{alert_key}"] == [b'{"version": 1, "x": "three"}']
    assert by_topic[f"fireline/{SITE}/unknown/thing"] == [b"\x00\xff raw"]
    assert len(by_topic[f"fireline/{SITE}/gcs/mavlink/1/rx"]) == 2
    heartbeat = json.loads(by_topic["/mavlink/1/rx/HEARTBEAT"][0])
    assert heartbeat["type"] == 10
    assert heartbeat["header"]["sysid"] == 1
    logs = [json.loads(d)["message"] for d in by_topic["/log"]]
    assert "Low battery" in logs
    assert any("bad payload" in m for m in logs)
    assert not any(t.startswith("fireline/othersite") for t in by_topic)
    assert meta_read["fireline"]["speedup"] == "20.0"
    assert meta_read["fireline"]["planner"] == "astar"
    assert meta_read["fireline"]["scenario"] == "s1"
    assert meta_read["fireline.counts"]["received"] == "204"
    assert meta_read["fireline.counts"]["lost"] == "0"
    assert summary is not None
    channels = {c.topic: c for c in summary.channels.values()}
    schemas = summary.schemas
    assert channels[alert_key].message_encoding == "json"
    assert schemas[channels[alert_key].schema_id].name == "fireline.wsan.Alert"
    assert schemas[channels[alert_key].schema_id].encoding == "jsonschema"
    assert channels[alert_key].metadata["zenoh_key"] == alert_key


def test_publish_time_is_the_payload_stamp(
    network: tuple[Any, ZenohOptions], tmp_path: Path
) -> None:
    session, options = network
    out = tmp_path / "t.mcap"
    _, finish = run_recorder(options, out)
    try:
        pub = session.declare_publisher(f"fireline/{SITE}/wsan/alerts/0/0")
        wait_matched(pub)
        before = time.time_ns()
        pub.put(alert(0, 0, 7))
        time.sleep(0.3)
    finally:
        finish()
    with open(out, "rb") as f:
        (msg,) = [m for _, c, m in make_reader(f).iter_messages() if c.topic.endswith("alerts/0/0")]
    assert msg.publish_time == 1_007
    assert before <= msg.log_time <= time.time_ns()


def test_liveliness_tokens_and_deletes_are_recorded(
    network: tuple[Any, ZenohOptions], tmp_path: Path
) -> None:
    session, options = network
    out = tmp_path / "nodes.mcap"
    early = session.liveliness().declare_token(f"fireline/{SITE}/wsan/nodes/1/1")
    _, finish = run_recorder(options, out)
    try:
        pub = session.declare_publisher(f"fireline/{SITE}/wsan/alerts/5/5")
        wait_matched(pub)
        late = session.liveliness().declare_token(f"fireline/{SITE}/wsan/nodes/2/2")
        time.sleep(0.3)
        late.undeclare()
        session.delete(f"fireline/{SITE}/wsan/alerts/5/5")
        time.sleep(0.3)
    finally:
        report = finish()
        early.undeclare()
    with open(out, "rb") as f:
        messages = list(make_reader(f).iter_messages())
    events = [
        (c.topic, json.loads(m.data)["key"], json.loads(m.data)["event"])
        for _, c, m in messages
        if c.topic in ("/liveliness", "/delete")
    ]
    # One channel per kind of event, however many nodes there are.
    assert {c.topic for _, c, _ in messages if c.topic.startswith(("/liv", "/del"))} == {
        "/liveliness",
        "/delete",
    }
    nodes = f"fireline/{SITE}/wsan/nodes"
    assert ("/liveliness", f"{nodes}/1/1", "alive") in events  # present before: history
    assert events.index(("/liveliness", f"{nodes}/2/2", "alive")) < events.index(
        ("/liveliness", f"{nodes}/2/2", "gone")
    )
    assert ("/delete", f"fireline/{SITE}/wsan/alerts/5/5", "delete") in events
    assert report.lost == 0


class _BrokenViewer:
    """A live sink that fails on the first alert it is sent (a bug, a dropped viewer)."""

    def __init__(self) -> None:
        self.failed = False

    def send(self, spec: Any, data: bytes, *, log_time_ns: int) -> None:
        if "alerts" in spec.topic and not self.failed:
            self.failed = True
            raise RuntimeError("viewer went away")


def test_one_failing_sample_does_not_end_the_recording(
    network: tuple[Any, ZenohOptions], tmp_path: Path
) -> None:
    session, options = network
    out = tmp_path / "f.mcap"
    _, finish = run_recorder(options, out, live=_BrokenViewer())
    try:
        pub = session.declare_publisher(
            f"fireline/{SITE}/wsan/alerts/2/2", congestion_control=zenoh.CongestionControl.BLOCK
        )
        wait_matched(pub)
        for seq in range(20):
            pub.put(alert(2, 2, seq))
        time.sleep(0.3)
    finally:
        report = finish()
    assert report.received == 20
    assert report.failed == 1
    with open(out, "rb") as f:
        reader = make_reader(f)
        seqs = [
            json.loads(m.data)["seq"] for _, c, m in reader.iter_messages() if "alerts" in c.topic
        ]
        logs = [json.loads(m.data)["message"] for _, c, m in reader.iter_messages(topics=["/log"])]
        counts = {m.name: m.metadata for m in reader.iter_metadata()}["fireline.counts"]
    assert seqs == list(range(20))  # the file got the sample the viewer choked on
    assert any("viewer went away" in m for m in logs)
    assert counts["failed"] == "1"
