"""The mission builder is swappable: a builder laid out like the missions package's (speed,
pump relay items, the way back, RTL) drives the same ground control to the same result."""

from __future__ import annotations

import asyncio

import pytest

from gcs._fire_mission import PlannedMission, fire_mission_from_items, interim_fire_mission
from missions import Cmd, Frame, MissionItem, MissionItemError
from planners import Georef, Grid, Path, plan
from tests.gcs._gcscore_harness import running_gcs
from tests.gcs._gcscore_rover import FakeRover

GEO = Georef(origin_lat_deg=-35.36, origin_lon_deg=149.16, cell_size_m=4.0)


def relay(on: bool) -> MissionItem:
    return MissionItem(command=Cmd.DO_SET_RELAY, frame=Frame.MISSION, param1=0.0,
                       param2=1.0 if on else 0.0)  # fmt: skip


def full_mission(
    grid: Grid, path: Path, fire: tuple[int, int], extinguish_s: float
) -> PlannedMission:
    """home, speed, out leg, pump on, loiter, pump off, way back, RTL."""
    interim = interim_fire_mission(grid, path, fire, extinguish_s)
    home, *out_leg, loiter = interim.items
    speed = MissionItem(command=Cmd.DO_CHANGE_SPEED, frame=Frame.MISSION, param2=3.0)
    back = list(reversed(out_leg[:-1]))
    rtl = MissionItem(command=Cmd.NAV_RETURN_TO_LAUNCH, frame=Frame.MISSION)
    items = [home, speed, *out_leg, relay(True), loiter, relay(False), *back, rtl]
    return fire_mission_from_items(grid, path, items)


def test_arrival_and_done_are_read_from_any_layout() -> None:
    grid = Grid.from_ascii("\n".join(["." * 10] * 4), georef=GEO)
    path = plan(grid, (0, 0), (6, 3))
    m = full_mission(grid, path, (7, 3), 5.0)
    assert Cmd(m.items[m.arrive_seq].command) is Cmd.NAV_WAYPOINT
    assert Cmd(m.items[m.arrive_seq + 1].command) is Cmd.DO_SET_RELAY
    assert Cmd(m.items[m.done_seq].command) is Cmd.NAV_LOITER_TIME
    assert m.waypoint_index[0] == 0
    assert m.waypoint_index[1] == 0  # the speed item has no position
    assert m.waypoint_index[-1] == len(path.cells) - 1
    assert list(m.waypoint_index) == sorted(m.waypoint_index)
    with pytest.raises(ValueError, match="NAV_LOITER_TIME"):
        fire_mission_from_items(grid, path, m.items[: m.done_seq])


def test_ground_control_runs_a_missions_style_builder_to_the_end() -> None:
    grid = Grid.from_ascii("\n".join(["." * 30] * 6), georef=GEO)

    async def scenario() -> None:
        rover = FakeRover(sysid=1, grid=grid, cell=(0, 0), speedup=40.0)
        async with running_gcs({"fake:1": rover}, grid, builder=full_mission,
                               extinguish_s=1.0) as h:  # fmt: skip
            h.alert(20, 4)
            await h.until(lambda: h.incident("F1") and h.incident("F1")["state"] == "out", 15)
            assert rover.pump_on is False
            # Home by its own mission (the way back, then its RTL item): no RTL command sent.
            await h.until(lambda: rover.cell() == (0, 0), 15)
            assert "rtl" not in rover.commands

    asyncio.run(scenario())


def test_a_builder_that_refuses_does_not_stop_ground_control() -> None:
    grid = Grid.from_ascii("\n".join(["." * 30] * 6), georef=GEO)

    def refusing(
        grid: Grid, path: Path, fire: tuple[int, int], extinguish_s: float
    ) -> PlannedMission:
        raise MissionItemError(reason="the pump does not reach the fire")

    async def scenario() -> None:
        rover = FakeRover(sysid=1, grid=grid, cell=(0, 0))
        async with running_gcs({"fake:1": rover}, grid, builder=refusing) as h:
            h.alert(20, 4)
            await h.until(lambda: h.incident("F1") and h.incident("F1")["state"] == "unreachable")
            assert rover.uploads == []
            reply = await h.query("dispatch", {"vehicle": 1, "incident": "F1"})
            assert reply["error"]["code"] == "vehicle_refused"
            assert (await h.query("status"))["ok"]

    asyncio.run(scenario())


def test_the_pump_aims_at_the_fire_as_it_is_now_not_as_the_replan_read_it() -> None:
    # A replan reads the incident, plans on a worker thread, then builds: alerts filed
    # meanwhile have grown the fire, and the aim is taken from the fire the book holds.
    grid = Grid.from_ascii("\n".join(["." * 40] * 5), georef=GEO)

    async def scenario() -> None:
        rover = FakeRover(sysid=1, grid=grid, cell=(0, 0))
        async with running_gcs({"fake:1": rover}, grid) as h:
            await h.query("hold")  # no dispatch of its own meanwhile
            h.alert(20, 2)
            await h.until(lambda: h.incident("F1"))
            read_before = h.gcs.book.get("F1")
            h.alert(21, 2)  # the fire spreads while the replan plans
            await h.until(lambda: len(h.gcs.book.get("F1").cells) == 2)
            path = plan(grid, (30, 2), (22, 2))
            assert h.gcs._aim(read_before, path) == (21, 2)  # beside the vehicle, burning now

    asyncio.run(scenario())
