"""Initial attack, end to end: a fire lit after every vehicle has left for another fire gets a
vehicle re-pointed from that fire (one of its two), with a mission that replaces the old one
while the vehicle drives; the fire it left keeps its other vehicle."""

from __future__ import annotations

import asyncio

from missions import Cmd, MissionItem, latlon_to_cell
from planners import Georef, Grid
from tests.gcs._gcscore_harness import Harness, fire_missions, running_gcs
from tests.gcs._gcscore_rover import FakeRover

GEO = Georef(origin_lat_deg=-35.36, origin_lon_deg=149.16, cell_size_m=4.0)
GRID = Grid.from_ascii("\n".join(["." * 40] * 7), georef=GEO)
# A 3 x 3 fire in the middle: with 4 cells per vehicle it takes three; two are there. Its
# alerts are its burning cells (no sensors around it): ``alert_reach_cells=0``.
FIRE = [(x, y) for x in range(19, 22) for y in range(2, 5)]
SECOND = (3, 6)  # a small fire near the west rover's base, lit once both have left


def goal_of(mission: list[MissionItem]) -> tuple[int, int]:
    wait = next(i for i in mission if i.command == Cmd.NAV_LOITER_TIME)
    return latlon_to_cell(GEO, wait.lat_deg, wait.lon_deg)


async def _both_on_their_way(h: Harness) -> None:
    await h.file_fire(FIRE)
    await h.until(lambda: all(h.gcs.vehicles[s].started for s in (1, 2)))


def test_a_fire_lit_after_every_vehicle_left_gets_one_re_pointed() -> None:
    async def scenario() -> None:
        west = FakeRover(sysid=1, grid=GRID, cell=(0, 3), speedup=2.0)
        east = FakeRover(sysid=2, grid=GRID, cell=(39, 3), speedup=2.0)
        rovers = {"fake:1": west, "fake:2": east}
        async with running_gcs(rovers, GRID, extinguish_s=1.0, cells_per_vehicle=4,
                               alert_reach_cells=0.0) as h:  # fmt: skip
            await _both_on_their_way(h)
            assert sorted(h.gcs.book.get("F1").vehicles) == [1, 2]
            assert not any(h.gcs._available(s) for s in (1, 2))  # nobody idle
            h.alert(*SECOND)
            await h.until(lambda: (i := h.incident("F2")) and i["vehicles"] == [1])
            # The nearer one by road went; the first fire keeps the other.
            assert h.gcs.book.get("F1").vehicles == (2,)
            # The incident list can go out before the new mission's upload (5 ms) is through.
            await h.until(lambda: len(fire_missions(west)) == 2)
            missions = fire_missions(west)
            assert (
                len(missions) == 2
                and max(abs(a - b) for a, b in zip(goal_of(missions[1]), SECOND, strict=True)) == 1
            )
            timing = next(t for t in h.gcs.timings if t.incident == "F2")
            assert timing.sysid == 1 and timing.repointed_from == "F1" and timing.first
            await h.until(lambda: h.gcs.vehicles[1].started)
            # Replaced on the move: re-pointed, never stopped, armed or started again.
            assert "set_current 1" in west.commands and "mode HOLD" not in west.commands
            assert west.commands.count("start") == 1 and west.commands.count("arm") == 1
            await h.until(lambda: h.incident("F2")["state"] == "out", 20)
            assert h.incident("F2")["fought_by"] == [1]
            # East was never re-pointed: one fire mission, to the first fire.
            assert len(fire_missions(east)) == 1

    asyncio.run(scenario())


def test_the_last_vehicle_on_a_fire_is_not_re_pointed() -> None:
    async def scenario() -> None:
        west = FakeRover(sysid=1, grid=GRID, cell=(0, 3), speedup=2.0)
        rovers = {"fake:1": west}
        async with running_gcs(rovers, GRID, extinguish_s=1.0, cells_per_vehicle=4,
                               alert_reach_cells=0.0) as h:  # fmt: skip
            await h.query("hold")
            for x, y in FIRE:
                h.alert(x, y)
            await h.until(lambda: (i := h.incident("F1")) and len(i["cells"]) == len(FIRE))
            await h.query("resume")
            await h.until(lambda: h.gcs.vehicles[1].started)
            h.alert(*SECOND)
            await h.until(lambda: h.incident("F2"))
            await asyncio.sleep(0.5)  # rounds run; none takes F1's only vehicle
            assert h.incident("F2")["vehicles"] == [] and h.incident("F2")["state"] == "new"
            assert h.gcs.book.get("F1").vehicles == (1,) and len(fire_missions(west)) == 1

    asyncio.run(scenario())
