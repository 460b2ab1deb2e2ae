"""The decision path's shortcuts give the answers of the long way: a fire's ring kept per
tuple, a vehicle walled into a pocket or a fire in one answered before any grid is opened (or
the costly grid built), the aim cell looked
up around the approach cell; and a new fire's mission starts before the extra places of a
large fire are planned (DecisionTiming's stages)."""

from __future__ import annotations

import asyncio
import time

import numpy as np
import pytest

from gcs._alerts import Alert
from gcs._app import GcsConfig, GroundControl, _Tracked, aim_cell
from gcs._dispatch import FireMap, dispatch, region, ring_array
from planners import Georef, Grid, Path
from tests.gcs._gcscore_rover import FakeRover

GEO = Georef(origin_lat_deg=-35.36, origin_lon_deg=149.16, cell_size_m=4.0)


def _alert(cell: tuple[int, int], seq: int) -> Alert:
    now = time.time_ns()
    return Alert(cell=cell, seq=seq, stamp_ns=now, sim_s=0.0, temperature_c=95.0,
                 rule="threshold", via="test", received_ns=now)  # fmt: skip


def test_a_ring_is_kept_per_tuple_and_is_the_same_as_computed_afresh() -> None:
    cells = tuple((x, y) for x in range(3, 9) for y in range(2, 5))
    kept = ring_array(cells)
    assert ring_array(cells) is kept  # the same tuple: not computed again
    assert np.array_equal(kept, ring_array(list(cells)))  # a list is computed every time
    assert ring_array(list(cells)) is not ring_array(list(cells))
    with pytest.raises(ValueError, match="read-only"):
        kept[0, 0] = 99


def test_a_vehicle_walled_into_a_pocket_is_told_so_and_the_other_goes() -> None:
    # Vehicle 1 stands in a 3 x 3 pocket walled by obstacles (the drill's eighth rover); the
    # fire is outside it. Vehicle 2 is far away in the open.
    rows = [["."] * 30 for _ in range(10)]
    for x in range(0, 5):
        rows[4][x] = "#"
    for y in range(0, 5):
        rows[y][4] = "#"
    base = Grid.from_ascii("\n".join("".join(r) for r in reversed(rows)))
    fm = FireMap(base)
    fire = ((8, 2),)
    fm.update(set(fire), set())
    decision = dispatch(fm.grid_later(), {1: (1, 1), 2: (28, 9)}, {"F1": fire}, planner="auto",
                        escape=fm.escape(), uniform=fm.uniform(), passable=fm.passable())  # fmt: skip
    ((a, path),) = decision.assignments
    assert a.sysid == 2 and max(abs(path.goal[0] - 8), abs(path.goal[1] - 2)) == 1
    # Alone, the walled vehicle says why, the same words as a planned attempt.
    alone = dispatch(fm.grid_later(), {1: (1, 1)}, {"F1": fire}, planner="auto",
                     escape=fm.escape(), uniform=fm.uniform(), passable=fm.passable())  # fmt: skip
    assert alone.unreachable == {
        "F1": "vehicle 1: no path from 1,1: the fire is walled off from it"
    }
    # A pocket with the fire's edge in it is not walled off.
    inside = dispatch(fm.grid_later(), {1: (1, 1)}, {"F2": ((3, 3),)}, planner="auto",
                      escape=fm.escape())  # fmt: skip
    assert [a.sysid for a, _ in inside.assignments] == [1]


def test_a_fire_in_a_pocket_is_walled_off_from_every_vehicle_before_any_costly_grid() -> None:
    # The fire burns in a 3 x 3 pocket walled by obstacles (a stand of trees around it); the
    # vehicles are in the open. Each is told so from the map's regions: the costly grid,
    # which a vehicle that fails on the uniform grid falls back to, is never built.
    # The open map is larger than a pocket (POCKET_CELLS), so no flood settles it.
    rows = [["."] * 70 for _ in range(20)]
    for i in range(5):
        rows[2][20 + i] = rows[6][20 + i] = rows[2 + i][20] = rows[2 + i][24] = "#"
    base = Grid.from_ascii("\n".join("".join(r) for r in reversed(rows)))
    fm = FireMap(base)
    fire = ((22, 4),)
    fm.update(set(fire), set())
    built = []

    def costly() -> Grid:
        built.append(1)
        return fm.grid()

    decision = dispatch(costly, {1: (1, 1), 2: (68, 18)}, {"F1": fire}, planner="auto",
                        escape=fm.escape(), uniform=fm.uniform(), passable=fm.passable())  # fmt: skip
    assert decision.assignments == ()
    reasons = sorted(decision.unreachable["F1"].split("; "))
    assert reasons == [f"vehicle {s}: no path from {x},{y}: the fire is walled off from it"
                       for s, (x, y) in ((1, (1, 1)), (2, (68, 18)))]  # fmt: skip
    assert built == []
    # The same fire with a gap in its pocket's wall is reached.
    rows[6][22] = "."
    opened = FireMap(Grid.from_ascii("\n".join("".join(r) for r in reversed(rows))))
    opened.update(set(fire), set())
    reached = dispatch(opened.grid_later(), {1: (1, 1), 2: (68, 18)}, {"F1": fire},
                       planner="auto", escape=opened.escape(), uniform=opened.uniform(),
                       passable=opened.passable())  # fmt: skip
    assert [a.sysid for a, _ in reached.assignments] in ([1], [2])


def _ground_control(grid: Grid, vehicles: dict[int, tuple[int, int]]) -> GroundControl:
    # The tests' alerts are the burning cells themselves (no sensors around them): a reach of
    # 0, the size is the alert area.
    config = GcsConfig(grid=grid, connections=tuple(f"fake:{s}" for s in vehicles),
                       cells_per_vehicle=4, alert_reach_cells=0.0)  # fmt: skip
    gcs = GroundControl(config, session=None)
    for sysid, cell in vehicles.items():
        rover = FakeRover(sysid=sysid, grid=grid, cell=cell)
        gcs.vehicles[sysid] = _Tracked(control=rover, connection=f"fake:{sysid}")
    return gcs


def test_the_aim_cell_looked_up_around_the_approach_cell_is_the_scanned_one() -> None:
    grid = Grid.from_ascii("\n".join(["." * 20] * 12), georef=GEO)
    gcs = _ground_control(grid, {1: (0, 0)})
    rng = np.random.default_rng(3)
    cells = {(int(x), int(y)) for x, y in rng.integers(4, 12, size=(40, 2))}
    for seq, cell in enumerate(sorted(cells)):
        gcs._file(_alert(cell, seq), 0)
    incidents = gcs.book.live()
    assert len(incidents) > 1  # a goal can be next to another fire's cells as well
    # Every cell as the path's end: free ones (the planned case) and burning ones (a cell that
    # caught fire after it was planned: the pump aims at it).
    everywhere = [(x, y) for x in range(20) for y in range(12)]
    for incident in incidents:
        for goal in everywhere:
            path = Path(cells=(goal,), cost=0.0, length_m=0.0, hops=0, expanded=0,
                        planner="test")  # fmt: skip
            assert gcs._aim(incident, path) == aim_cell(gcs.book.fire(incident), path), (
                incident.id,
                goal,
            )


def test_a_new_fire_starts_its_upload_before_the_extra_places_are_planned() -> None:
    grid = Grid.from_ascii("\n".join(["." * 40] * 12), georef=GEO)

    async def scenario() -> None:
        gcs = _ground_control(grid, {1: (0, 5), 2: (39, 5), 3: (20, 0), 4: (20, 11)})
        async with asyncio.TaskGroup() as tg:
            gcs._tg = tg
            # A 4 x 3 fire: with 4 cells per vehicle it takes three.
            for seq, cell in enumerate((x, y) for x in range(18, 22) for y in range(5, 8)):
                gcs._file(_alert(cell, seq), time.perf_counter_ns())
            await gcs._assign()
            first, *extra = gcs.timings
            assert first.first and len(extra) == 2 and not any(t.first for t in extra)
            assert first.stages_ms() and first.plan_s > 0
            # Asked apart: the first vehicle's upload started before the extras were handed
            # to the planning thread.
            assert first.upload_started_perf_ns < min(t.handed_perf_ns for t in extra)
            assert len(gcs.book.get("F1").vehicles) == 3
            await asyncio.sleep(0.05)
            for t in gcs.vehicles.values():
                if t.task is not None:
                    t.task.cancel()

    asyncio.run(scenario())


def test_a_bounded_region_is_the_flood_s_answer() -> None:
    # Seeded random maps from open to nearly walled, starts anywhere: the windowed labelling
    # and the flood agree (the window is 65 x 65 cells; these maps are larger, and their
    # pockets both small and past the limit).
    rng = np.random.default_rng(12)
    for density in (0.2, 0.4, 0.5, 0.6):
        grid = Grid(occupied=rng.random((90, 140)) < density)
        for _ in range(40):
            start = (int(rng.integers(0, 140)), int(rng.integers(0, 90)))
            whole = region(grid, start)
            assert whole is not None
            for limit in (1, 30, 512):
                expected = whole if len(whole) <= limit else None
                assert region(grid, start, limit=limit) == expected, (density, start, limit)
