"""Replanning: a vehicle whose remaining path is cut (an obstacle, a fire, its own report)
gets a new mission while it drives, and still reaches the fire."""

from __future__ import annotations

import asyncio

from gcs._replan import cell_ahead, path_cut, progress_index, reports_blocked
from planners import Georef, Grid
from tests.gcs._gcscore_harness import running_gcs
from tests.gcs._gcscore_rover import FakeRover

GEO = Georef(origin_lat_deg=-35.36, origin_lon_deg=149.16, cell_size_m=4.0)
CORRIDOR = "\n".join(["." * 40] * 5)


def test_a_cut_is_found_only_ahead_of_the_vehicle() -> None:
    grid = Grid.from_ascii("......\n......").with_blocked([(2, 0)])
    cells = [(0, 0), (1, 0), (2, 0), (3, 0), (4, 0)]
    cut = path_cut(grid, cells, 0, burning={(2, 0)})
    assert cut is not None
    assert (cut.index, cut.cell) == (2, (2, 0))
    assert "burning" in cut.reason
    assert path_cut(grid, cells, 2) is None  # already past it


def test_a_diagonal_past_a_new_corner_is_a_cut() -> None:
    grid = Grid.from_ascii("...\n...").with_blocked([(1, 0)])
    cut = path_cut(grid, [(0, 0), (1, 1), (2, 1)], 0)
    assert cut is not None
    assert "corner" in cut.reason


def test_progress_follows_the_leg_the_vehicle_is_on() -> None:
    cells = [(i, 0) for i in range(10)]
    # Items 0, 1, 2 at path indices 0, 5, 9; driving to item 2, seen at cell 7.
    assert progress_index(cells, [0, 5, 9], 2, (7, 0)) == 7
    assert progress_index(cells, [0, 5, 9], 2, (30, 30)) == 5  # position off the leg
    assert cell_ahead(cells, 7) == (8, 0)
    assert cell_ahead(cells, 9) is None
    assert reports_blocked("PreArm: obstructed path")
    assert not reports_blocked("Reached command #3")


async def _en_route(h, rover: FakeRover, past_x: int) -> None:
    await h.until(lambda: h.incident("F1") and h.incident("F1")["state"] == "en_route")
    await h.until(lambda: rover.cell()[0] >= past_x)


def test_an_obstacle_on_the_remaining_path_replans_without_stopping() -> None:
    grid = Grid.from_ascii(CORRIDOR, georef=GEO)

    async def scenario() -> None:
        rover = FakeRover(sysid=1, grid=grid, cell=(0, 2), speedup=10.0)
        async with running_gcs({"fake:1": rover}, grid, extinguish_s=1.0) as h:
            h.alert(36, 2)
            await _en_route(h, rover, 4)
            first = rover.uploads[0][1]
            rover.world_blocked.add((20, 2))
            reply = await h.query("replan", {"blocked": [[20, 2]]})
            assert reply["result"] == {"replanned": [1], "obstacles_added": [[20, 2]]}
            await h.until(lambda: len(rover.uploads) == 2)
            await h.until(lambda: h.incident("F1")["state"] == "out", 20)
            assert rover.uploads[1][1] != first
            assert (20, 2) not in rover.driven_cells
            # Replaced on the move: re-pointed, never stopped, armed or started again.
            assert "set_current 1" in rover.commands
            assert "mode HOLD" not in rover.commands
            # (After the fire, the planned way home is a mission of its own, started anew.)
            assert rover.commands[: rover.commands.index("pump off")].count("start") == 1
            assert h.gcs.vehicles[1].mission is None

    asyncio.run(scenario())


def test_a_fire_spreading_onto_the_path_replans() -> None:
    grid = Grid.from_ascii(CORRIDOR, georef=GEO)

    async def scenario() -> None:
        rover = FakeRover(sysid=1, grid=grid, cell=(0, 2), speedup=10.0)
        async with running_gcs({"fake:1": rover}, grid, extinguish_s=1.0) as h:
            h.alert(36, 2)
            await _en_route(h, rover, 3)
            h.alert(20, 2)  # a second fire, on the way
            await h.until(lambda: len(rover.uploads) == 2)
            new_cells = h.gcs.vehicles[1].mission.cells
            assert (20, 2) not in new_cells
            assert all(max(abs(c[0] - 20), abs(c[1] - 2)) > 0 for c in new_cells)

    asyncio.run(scenario())


def test_a_vehicle_reporting_it_is_blocked_is_replanned_round_the_obstacle() -> None:
    grid = Grid.from_ascii(CORRIDOR, georef=GEO)

    async def scenario() -> None:
        # Ground control does not know of the fallen tree at 12,2; the rover finds it.
        rover = FakeRover(sysid=1, grid=grid, cell=(0, 2), speedup=30.0, world_blocked={(12, 2)})
        async with running_gcs({"fake:1": rover}, grid, extinguish_s=1.0) as h:
            h.alert(30, 2)
            await h.until(lambda: (12, 2) in h.gcs.obstacles)
            await h.until(lambda: h.incident("F1")["state"] == "out", 20)
            # Two fire missions (the first, the replanned one); a way home may follow.
            fire = [u for _, u in rover.uploads if any(i.command == 19 for i in u)]
            assert len(fire) == 2
            assert (12, 2) not in rover.driven_cells
            status = await h.query("status")
            assert status["result"]["obstacles_reported"] == 1

    asyncio.run(scenario())


class FarSightedRover(FakeRover):
    """Stops at the first blocked cell but names the one two cells further on."""

    def blocked_text(self, cell: tuple[int, int]) -> str:
        return super().blocked_text((cell[0] + 2, cell[1]))


def test_the_cell_a_blocked_vehicle_names_is_the_one_marked() -> None:
    # Ground control's own guess (the next cell on its path, from a position a report or two
    # old) once marked free cells as obstacles for good; a named cell is taken as named.
    grid = Grid.from_ascii(CORRIDOR, georef=GEO)

    async def scenario() -> None:
        rover = FarSightedRover(
            sysid=1, grid=grid, cell=(0, 2), speedup=30.0, world_blocked={(12, 2)}
        )
        async with running_gcs({"fake:1": rover}, grid, extinguish_s=1.0) as h:
            h.alert(30, 2)
            await h.until(lambda: (14, 2) in h.gcs.obstacles)
            assert (12, 2) not in h.gcs.obstacles and (13, 2) not in h.gcs.obstacles

    asyncio.run(scenario())


def test_a_cut_with_no_way_round_makes_the_fire_unreachable() -> None:
    grid = Grid.from_ascii(CORRIDOR, georef=GEO)

    async def scenario() -> None:
        rover = FakeRover(sysid=1, grid=grid, cell=(0, 2), speedup=10.0)
        async with running_gcs({"fake:1": rover}, grid, extinguish_s=1.0) as h:
            h.alert(36, 2)
            await _en_route(h, rover, 2)
            wall = [[20, y] for y in range(5)]
            await h.query("replan", {"blocked": wall})
            await h.until(lambda: h.incident("F1")["state"] == "unreachable")
            assert "walled off" in h.incident("F1")["reason"]
            # Home by a planned path (its way back is open), not RTL's straight line.
            await h.until(lambda: rover.cell() == (0, 2), 20)
            assert "rtl" not in rover.commands

    asyncio.run(scenario())


def test_a_cut_far_ahead_waits_until_the_vehicle_is_near_it() -> None:
    from gcs._app import REPLAN_AHEAD_CELLS

    # A long corridor: the fire that cuts the path burns well over REPLAN_AHEAD_CELLS ahead.
    long_grid = Grid.from_ascii("\n".join(["." * 90] * 5), georef=GEO)

    async def scenario() -> None:
        rover = FakeRover(sysid=1, grid=long_grid, cell=(0, 2), speedup=4.0)
        async with running_gcs({"fake:1": rover}, long_grid, extinguish_s=1.0) as h:
            h.alert(85, 2)
            await _en_route(h, rover, 1)
            h.alert(60, 2)  # on the way, far ahead
            await h.until(lambda: h.incident("F2") is not None)
            await asyncio.sleep(0.5)
            assert rover.cell()[0] < 60 - REPLAN_AHEAD_CELLS and len(rover.uploads) == 1
            # Closer, it is replanned round the fire.
            await h.until(lambda: len(rover.uploads) == 2, 30)
            assert rover.cell()[0] >= 60 - REPLAN_AHEAD_CELLS - 3
            assert (60, 2) not in h.gcs.vehicles[1].mission.cells

    asyncio.run(scenario())
