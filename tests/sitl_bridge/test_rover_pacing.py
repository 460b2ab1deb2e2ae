"""The rover paced like ArduPilot's scheduler (``RoverConfig.loop_hz``, ``fireline sitl
--loop-hz``) and its mission trace (``trace_mission``, ``--mission-trace``): real MAVLink over
TCP on loopback, uploaded with Fireline's own client."""

from __future__ import annotations

import asyncio
import json
import math
import signal
import time
from pathlib import Path

import pytest

from gcs.link import connect
from logs import SimClock
from missions import Cmd, Frame, ItemInt, MissionItem, to_item_int
from sitl_bridge import Impairment, RoverConfig, RoverConfigError, TraceEvent, running_rover
from tests.sitl_bridge.test_rover_cli import fireline

HOME = (-35.363261, 149.165230)
LOOP_HZ = 50.0  # ArduPilot Rover's SCHED_LOOP_RATE


def wire(n: int) -> list[ItemInt]:
    """Home as item 0, then ``n - 1`` waypoints north of it."""
    items = [
        MissionItem(command=Cmd.NAV_WAYPOINT, frame=Frame.GLOBAL, lat_deg=HOME[0], lon_deg=HOME[1])
    ]
    items += [
        MissionItem(command=Cmd.NAV_WAYPOINT, lat_deg=HOME[0] + i * 1e-5, lon_deg=HOME[1])
        for i in range(1, n)
    ]
    return [to_item_int(it, seq) for seq, it in enumerate(items)]


async def upload_and_read_back(port: int, items: list[ItemInt]) -> tuple[float, list[ItemInt]]:
    async with connect(f"tcp:127.0.0.1:{port}", timeout_s=20) as vehicle:
        began = time.perf_counter()
        await vehicle.upload_only(items)
        took = time.perf_counter() - began
        return took, await vehicle.download_raw()


def same_route(stored: list[ItemInt], sent: list[ItemInt]) -> bool:
    return len(stored) == len(sent) and all(
        (a.x, a.y, a.command) == (b.x, b.y, b.command)
        for a, b in zip(stored[1:], sent[1:], strict=True)
    )


def test_a_paced_rover_takes_one_loop_per_item_and_an_unpaced_one_does_not() -> None:
    items = wire(25)
    period_s = 1.0 / LOOP_HZ

    def upload(config: RoverConfig) -> float:
        with running_rover(config) as sim:
            took, back = asyncio.run(asyncio.wait_for(upload_and_read_back(sim.port, items), 60))
        assert same_route(back, items)
        return took

    paced = upload(RoverConfig(port=0, loop_hz=LOOP_HZ))
    unpaced = upload(RoverConfig(port=0))
    # One item per tick: item k is read at the tick after the one that requested it.
    assert paced >= len(items) * period_s, paced
    assert unpaced < len(items) * period_s, unpaced


def test_the_loop_rate_is_in_vehicle_time() -> None:
    # At --speedup 5 a 50 Hz loop ticks 250 times a wall second, as ArduPilot SITL's does.
    items = wire(25)
    with running_rover(RoverConfig(port=0, loop_hz=LOOP_HZ), clock=SimClock(speedup=5.0)) as sim:
        took, back = asyncio.run(asyncio.wait_for(upload_and_read_back(sim.port, items), 60))
    assert same_route(back, items)
    assert took >= len(items) / (LOOP_HZ * 5.0), took


def test_a_paced_rover_still_takes_a_mission_at_thirty_percent_loss() -> None:
    items = wire(15)
    config = RoverConfig(port=0, loop_hz=LOOP_HZ, impairment=Impairment(drop=0.3, seed=4))
    with running_rover(config) as sim:
        took, back = asyncio.run(asyncio.wait_for(upload_and_read_back(sim.port, items), 120))
    assert same_route(back, items)
    assert took >= len(items) / LOOP_HZ


def test_the_trace_times_each_request_and_the_item_that_answers_it() -> None:
    items = wire(12)
    config = RoverConfig(port=0, loop_hz=LOOP_HZ, trace_mission=True)
    with running_rover(config) as sim:
        asyncio.run(asyncio.wait_for(upload_and_read_back(sim.port, items), 60))
        trace = sim.mission_trace
    assert trace is not None
    # The read-back is a download: the rover sends items and reads requests, none traced.
    requests = [e for e in trace if e.kind == "request"]
    answers = [e for e in trace if e.kind == "item"]
    assert [e.seq for e in requests] == list(range(12))
    assert [e.seq for e in answers] == list(range(12))
    assert all(isinstance(e, TraceEvent) and e.mission_type == 0 for e in trace)
    for request, item in zip(requests, answers, strict=True):
        assert request.stamp_ns <= item.stamp_ns
    # Paced: each request leaves in a later loop tick than the one before. A request is
    # stamped when its poll ends, so the span can be short by one poll's time, not a tick.
    span_s = (requests[-1].stamp_ns - requests[0].stamp_ns) / 1e9
    assert span_s >= (len(requests) - 2) / LOOP_HZ, span_s


def test_an_unpaced_rover_keeps_no_trace_unless_asked() -> None:
    with running_rover(RoverConfig(port=0)) as sim:
        assert sim.mission_trace is None


@pytest.mark.parametrize("hz", [0.0, -50.0, math.nan, math.inf, 20_000.0])
def test_a_loop_rate_that_cannot_run_is_refused(hz: float) -> None:
    with pytest.raises(RoverConfigError, match="loop_hz"):
        RoverConfig(loop_hz=hz)


def test_fireline_sitl_refuses_a_bad_loop_rate() -> None:
    proc = fireline("sitl", "--port", "0", "--no-zenoh", "--loop-hz", "0")
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 1, err
    assert "loop_hz" in err


def test_fireline_sitl_writes_the_mission_trace_on_exit(tmp_path: Path) -> None:
    out = tmp_path / "trace.jsonl"
    proc = fireline(
        "sitl", "--port", "0", "--no-zenoh", "--loop-hz", "50", "--mission-trace", str(out)
    )
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()
        port = int(line.rsplit(":", 1)[1])
        items = wire(5)
        asyncio.run(asyncio.wait_for(upload_and_read_back(port, items), 60))
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=10) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.communicate(timeout=10)
    events = [json.loads(line) for line in out.read_text().splitlines()]
    assert [(e["kind"], e["seq"]) for e in events] == [
        (kind, seq) for seq in range(5) for kind in ("request", "item")
    ]
    assert {e["mission_type"] for e in events} == {0}
