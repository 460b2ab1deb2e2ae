"""Ground control fights a fire to the end: out only when the fire stops reporting, the pump
switched once, a failed upload retried, a vehicle caught by the fire planning its way out, and
home along a planned path rather than RTL's straight line."""

from __future__ import annotations

import asyncio
import time
from collections.abc import Sequence
from typing import Any

from gcs._dispatch import NoApproach, approach_or_reason, planning_grid
from gcs._errors import MissionTransferError
from gcs._fire_mission import fire_response_builder
from missions import Cmd, MissionItem, MissionType
from planners import Georef, Grid, plan
from tests.gcs._gcscore_harness import running_gcs
from tests.gcs._gcscore_rover import FakeRover
from tests.gcs.test_app_mission_gcscore import full_mission

GEO = Georef(origin_lat_deg=-35.36, origin_lon_deg=149.16, cell_size_m=4.0)


def _states(h: object, incident_id: str) -> list[str]:
    out = []
    for book in h.incidents:  # type: ignore[attr-defined]
        for i in book["incidents"]:
            if i["id"] == incident_id and (not out or out[-1] != i["state"]):
                out.append(i["state"])
    return out


def _fire_missions(rover: FakeRover) -> list[list[MissionItem]]:
    return [u for _, u in rover.uploads if any(i.command == Cmd.NAV_LOITER_TIME for i in u)]


def test_a_pumped_fire_that_still_reports_is_fought_again_and_out_only_when_silent() -> None:
    grid = Grid.from_ascii("\n".join(["." * 30] * 6), georef=GEO)

    async def scenario() -> None:
        rover = FakeRover(sysid=1, grid=grid, cell=(0, 0), speedup=40.0)
        async with running_gcs({"fake:1": rover}, grid, extinguish_s=1.0, check_s=1.5) as h:
            h.alert(20, 4)
            await h.until(lambda: (i := h.incident("F1")) and i.get("checking_since_ns"), 15)
            checking = h.incident("F1")
            assert checking is not None
            assert checking["state"] == "extinguishing" and checking["cells"] == []
            assert checking["suspect"] == [[20, 4]]
            # The node at 20,4 still senses fire after the pump: it reports again.
            h.alert(20, 4, stamp_ns=time.time_ns() + 1)
            await h.until(lambda: len(_fire_missions(rover)) >= 2, 10)
            await h.until(lambda: (i := h.incident("F1")) and i["state"] == "out", 20)
            states = _states(h, "F1")
            # Never out before the re-report; fought again (a second fire mission) in between.
            assert states.index("out") == len(states) - 1
            assert len(_fire_missions(rover)) == 2
            assert len(h.gcs.book) == 1  # the re-report rejoined F1, no new incident

    asyncio.run(scenario())


def test_a_mission_that_switches_the_pump_is_not_switched_again_from_ground_control() -> None:
    grid = Grid.from_ascii("\n".join(["." * 30] * 6), georef=GEO)

    async def scenario(builder: object) -> list[str]:
        rover = FakeRover(sysid=1, grid=grid, cell=(0, 0), speedup=40.0)
        kw = {} if builder is None else {"builder": builder}
        async with running_gcs({"fake:1": rover}, grid, extinguish_s=1.0, **kw) as h:
            h.alert(20, 4)
            await h.until(lambda: (i := h.incident("F1")) and i["state"] == "out", 20)
        return [c for c in rover.commands if c.startswith("pump")]

    # The relay items of the missions-style layout switch it: no set_pump at all.
    assert asyncio.run(scenario(full_mission)) == []
    # The bare mission has no pump items: ground control switches it, once on and once off.
    assert asyncio.run(scenario(None)) == ["pump on", "pump off"]


class CancellingRover(FakeRover):
    """Cancels its first ``cancels`` uploads, as a vehicle does whose next item came late."""

    def __init__(self, *, cancels: int, **kw: Any) -> None:
        super().__init__(**kw)
        self.cancels = cancels

    async def upload(self, items: Sequence[MissionItem], mission_type: MissionType) -> None:
        if self.cancels > 0:
            self.cancels -= 1
            self.upload_started_ns.append(time.perf_counter_ns())
            raise MissionTransferError(operation="upload", result="OPERATION_CANCELLED",
                                       mission_type=mission_type.name)  # fmt: skip
        await super().upload(items, mission_type)


def test_a_cancelled_upload_is_retried_and_the_fire_never_called_unreachable() -> None:
    grid = Grid.from_ascii("\n".join(["." * 30] * 6), georef=GEO)

    async def scenario() -> None:
        # Three at once in the first try, one more after the pause: then it goes through.
        rover = CancellingRover(sysid=1, grid=grid, cell=(0, 0), speedup=40.0, cancels=4)
        async with running_gcs(
            {"fake:1": rover}, grid, extinguish_s=1.0, refuse_s=0.5
        ) as h:  # fmt: skip
            h.alert(20, 4)
            await h.until(lambda: (i := h.incident("F1")) and i["state"] == "out", 20)
            assert len(rover.upload_started_ns) >= 5
            assert "unreachable" not in _states(h, "F1")

    asyncio.run(scenario())


def test_uploads_that_keep_breaking_delay_the_vehicle_but_never_take_it_off_the_fire() -> None:
    # Ten cancels: three missions fail in transfer (three tries each), each failure doubling
    # the wait before the pair is offered again; the fourth goes through. A loaded 30x drill
    # once lost every vehicle from one large fire to three such failures.
    grid = Grid.from_ascii("\n".join(["." * 30] * 6), georef=GEO)

    async def scenario() -> None:
        rover = CancellingRover(sysid=1, grid=grid, cell=(0, 0), speedup=40.0, cancels=10)
        async with running_gcs(
            {"fake:1": rover}, grid, extinguish_s=1.0, refuse_s=0.2
        ) as h:  # fmt: skip
            h.alert(20, 4)
            await h.until(lambda: (i := h.incident("F1")) and i["state"] == "out", 30)
            starts = rover.upload_started_ns
            assert len(starts) >= 11
            # The pauses between failed missions grew: 0.2 s, 0.4 s, 0.8 s at least.
            gaps_s = [(starts[k + 1] - starts[k]) / 1e9 for k in (2, 5, 8)]
            assert gaps_s[0] >= 0.2 and gaps_s[1] >= 0.4 and gaps_s[2] >= 0.8, gaps_s

    asyncio.run(scenario())


def test_a_vehicle_in_or_next_to_the_fire_can_still_plan_its_way_out() -> None:
    base = Grid.from_ascii("\n".join(["." * 12] * 12), georef=GEO)
    # The vehicle at 2,2 stands in a burning patch; a second fire burns at 9,9.
    patch = {(x, y) for x in range(0, 5) for y in range(0, 5) if (x, y) != (2, 2)}
    grid = planning_grid(base, patch | {(9, 9)})
    walled = approach_or_reason(grid, (2, 2), [(9, 9)], planner="astar")
    assert isinstance(walled, NoApproach) and "walled off" in walled.reason
    escape = planning_grid(base, set())
    found = approach_or_reason(grid, (2, 2), [(9, 9)], planner="astar", escape=escape)
    assert not isinstance(found, NoApproach)
    assert found.start == (2, 2) and max(abs(found.goal[0] - 9), abs(found.goal[1] - 9)) == 1
    # Out through the burning cells next to it, then never through another burning cell.
    assert all(c not in patch for c in found.cells[3:])
    # A fire far from the vehicle stays blocked: the way out is only near the vehicle.
    assert (9, 9) not in found.cells


def test_going_home_follows_a_planned_path_around_obstacles_not_rtl() -> None:
    # A wall between the fire and home, open only at the top: RTL's straight line would hit it.
    rows = ["." * 20] + ["........#..........."] * 7  # the top row is the way round
    grid = Grid.from_ascii("\n".join(rows), georef=GEO)
    assert not grid.is_free((8, 1)) and grid.is_free((8, 7))

    async def scenario() -> None:
        rover = FakeRover(sysid=1, grid=grid, cell=(1, 1), speedup=40.0)
        async with running_gcs({"fake:1": rover}, grid, extinguish_s=1.0) as h:
            h.alert(15, 1)
            await h.until(lambda: (i := h.incident("F1")) and i["state"] == "out", 20)
            await h.until(lambda: rover.cell() == (1, 1), 20)
            assert "rtl" not in rover.commands
            # The way home is a waypoint mission, driven without touching the wall.
            home_leg = rover.uploads[-1][1]
            assert all(Cmd(i.command) is Cmd.NAV_WAYPOINT for i in home_leg)
            assert all(grid.is_free(c) for c in rover.driven_cells)

    asyncio.run(scenario())


def test_the_fire_response_runs_its_pump_during_the_wait() -> None:
    """DO items run when the NAV item before them starts (ArduPilot, the simulated rover):
    "pump on" follows the wait, "pump off" the first leg after it."""
    grid = Grid.from_ascii("\n".join(["." * 10] * 3), georef=GEO)
    m = fire_response_builder(grid, plan(grid, (0, 0), (6, 0)), (7, 0), 30.0)
    names = [Cmd(i.command).name for i in m.items]
    wait = m.done_seq
    assert names[wait] == "NAV_LOITER_TIME" and names[wait + 1] == "DO_SET_RELAY"
    assert m.items[wait + 1].param2 == 1.0
    assert names[wait + 2].startswith("NAV_")
    assert names[wait + 3] == "DO_SET_RELAY" and m.items[wait + 3].param2 == 0.0
    assert names[m.arrive_seq] == "NAV_WAYPOINT"
    assert "DO_SET_RELAY" not in names[:wait]
