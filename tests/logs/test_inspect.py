"""``fireline log info|cat|export|recover`` on Fireline's files and on files it did not write."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap.writer import Writer
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mav

from gcs.cli import main
from logs import RecordingError
from logs._inspect import cat, export_tlog, info
from logs._record_process import Capture
from logs._recorder import Recorder
from logs._recover import recover

T0 = 1_700_000_000_000_000_000
S = 1_000_000_000


def _incidents(t: int, state: str, vehicle: int | None = None) -> bytes:
    inc = {
        "id": "inc-1",
        "cells": [[3, 4]],
        "state": state,
        "first_seen_ns": T0 + S,
        "reported_by": [[3, 4]],
        "vehicle": vehicle,
    }
    return json.dumps({"version": 1, "stamp_ns": t, "incidents": [inc]}).encode()


def _alert(t: int) -> bytes:
    return json.dumps(
        {
            "version": 1,
            "x": 3,
            "y": 4,
            "seq": 0,
            "stamp_ns": t,
            "sim_s": 1.0,
            "temperature_c": 95.0,
            "rule": "threshold",
        }
    ).encode()


@pytest.fixture
def drill(tmp_path: Path) -> Path:
    """A small drill: an alert, an incident through its states, MAVLink both ways."""
    out = tmp_path / "drill.mcap"
    gcs = mav.MAVLink(None, srcSystem=255, srcComponent=190)
    ugv = mav.MAVLink(None, srcSystem=1, srcComponent=1)
    with Recorder(out, metadata={"fireline": {"site": "drill", "speedup": "10.0"}}) as rec:
        cap = Capture(recorder=rec, site="drill")
        cap.handle("fireline/drill/wsan/alerts/3/4", _alert(T0 + S // 2), T0 + S // 2)
        for i, state in enumerate(["new", "assigned", "en_route", "extinguishing", "out"]):
            t = T0 + (i + 1) * S
            cap.handle("fireline/drill/gcs/incidents", _incidents(t, state, 1 if i else None), t)
            cap.handle(
                "fireline/drill/gcs/incidents", _incidents(t + 1, state, 1 if i else None), t + 1
            )
        for n in range(10):
            t = T0 + n * S // 2
            cap.handle(
                "fireline/drill/gcs/mavlink/1/rx", ugv.heartbeat_encode(10, 3, 0, 0, 0).pack(ugv), t
            )
            cap.handle(
                "fireline/drill/gcs/mavlink/1/tx",
                gcs.heartbeat_encode(6, 8, 0, 0, 0).pack(gcs),
                t + 1000,
            )
    return out


def test_info_counts_rates_and_timeline(drill: Path) -> None:
    result = info(drill)
    assert not result.truncated
    assert result.library == "fireline"
    assert result.duration_s == pytest.approx(5.0, abs=1e-6)
    by_topic = {c.topic: c for c in result.channels}
    assert by_topic["fireline/drill/gcs/incidents"].messages == 10
    assert by_topic["fireline/drill/gcs/mavlink/1/rx"].messages == 10
    assert by_topic["/mavlink/1/tx/HEARTBEAT"].messages == 10
    assert by_topic["fireline/drill/gcs/incidents"].rate_hz(result.duration_s) == pytest.approx(2.0)
    events = [(e.t_s, e.event) for e in result.timeline]
    assert events == [
        (0.5, "alert"),
        (1.0, "incident"),
        (2.0, "dispatch"),
        (3.0, "mission accepted"),
        (4.0, "arrival"),
        (5.0, "fire out"),
    ]
    assert dict(result.metadata)["fireline"]["speedup"] == "10.0"
    table = result.table()
    assert "fire out" in table
    assert "fireline.gcs.Incidents" in table


def test_info_json_from_the_cli(drill: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["log", "info", str(drill), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["messages"] == info(drill).messages
    assert [e["event"] for e in out["timeline"]][-1] == "fire out"
    assert {"name": "fireline.gcs.Incidents", "encoding": "jsonschema"} in out["schemas"]


def test_cat_filters_topic_and_time(drill: Path, capsys: pytest.CaptureFixture[str]) -> None:
    lines = list(cat(drill, topics=["*/gcs/incidents"], start_s=1.5, end_s=4.0))
    assert [line["data"]["incidents"][0]["state"] for line in lines] == [
        "assigned",
        "assigned",
        "en_route",
        "en_route",
    ]
    assert main(["log", "cat", str(drill), "--topic", "*/mavlink/1/rx", "--end", "0.1"]) == 0
    (raw,) = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert raw["schema"] == "mavlink.v2.Frame"
    assert "base64" in raw


def test_export_tlog_reads_back_in_pymavlink(drill: Path, tmp_path: Path) -> None:
    tlog = tmp_path / "drill.tlog"
    assert export_tlog(drill, tlog) == 20
    conn = mavutil.mavlink_connection(str(tlog), dialect="ardupilotmega")
    try:
        got = []
        while (msg := conn.recv_match()) is not None:
            got.append((msg.get_srcSystem(), msg.get_type(), msg._timestamp))
    finally:
        conn.close()
    assert len(got) == 20
    assert got[0] == (1, "HEARTBEAT", pytest.approx(T0 / 1e9, abs=1e-6))
    assert got[1][0] == 255
    assert all(a[2] <= b[2] for a, b in itertools.pairwise(got))


def test_foreign_file_with_unknown_channels(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "foreign.mcap"
    with open(path, "wb") as f:
        w = Writer(f)
        w.start(profile="ros2", library="someone-else")
        schema = w.register_schema("pkg/Thing", "ros2msg", b"int32 a")
        cam = w.register_channel("/camera/info", "cdr", schema)
        note = w.register_channel("/notes", "json", 0)
        for i in range(5):
            w.add_message(cam, log_time=i * S, data=bytes([i, 0, 0, 0]), publish_time=i * S)
        w.add_message(note, log_time=2 * S, data=b'{"text": "hello"}', publish_time=2 * S)
        w.finish()
    result = info(path)
    assert {c.topic: c.messages for c in result.channels} == {"/camera/info": 5, "/notes": 1}
    assert result.library == "someone-else"
    assert result.timeline == ()
    lines = list(cat(path))
    assert len(lines) == 6
    assert lines[-1]["base64"] == "BAAAAA=="
    assert {"text": "hello"} in [line.get("data") for line in lines]
    assert main(["log", "info", str(path)]) == 0
    assert "/camera/info" in capsys.readouterr().out
    assert export_tlog(path, tmp_path / "none.tlog") == 0


def test_not_an_mcap_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bogus = tmp_path / "bogus.mcap"
    bogus.write_bytes(b"this is not mcap at all")
    with pytest.raises(RecordingError, match="not an MCAP file"):
        info(bogus)
    assert main(["log", "info", str(bogus)]) == 1
    assert "not an MCAP file" in capsys.readouterr().err
    assert main(["log", "info", str(tmp_path / "missing.mcap")]) == 1
    with pytest.raises(RecordingError):
        recover(bogus, tmp_path / "out.mcap")
    assert not (tmp_path / "out.mcap").exists()


def test_recover_a_truncated_file(drill: Path, tmp_path: Path) -> None:
    whole = drill.read_bytes()
    cut = tmp_path / "cut.mcap"
    # Drop the summary and footer and a few bytes more: the tail of the data section is damaged.
    cut.write_bytes(whole[: len(whole) // 2])
    assert info(cut).truncated
    # Everything reads the cut file as far as it goes, before any recover.
    readable = info(cut).messages
    assert readable > 0
    assert len(list(cat(cut))) == readable
    assert export_tlog(cut, tmp_path / "cut.tlog") > 0
    result = recover(cut, tmp_path / "fixed.mcap")
    assert result.was_truncated
    assert result.messages == readable
    with open(result.out_path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        assert summary.statistics.message_count == result.messages
    # A complete file recovers to the same messages.
    again = recover(drill, tmp_path / "again.mcap")
    assert not again.was_truncated
    assert again.messages == info(drill).messages
    with pytest.raises(RecordingError, match="new file"):
        recover(drill, drill)
