"""The planning grid kept cell by cell (``FireMap``) is the grid built from scratch, and the
vehicle's region is settled without flooding it cell by cell, at forest scale too."""

from __future__ import annotations

import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs._dispatch import (
    FireMap,
    NoApproach,
    _ring,
    approach,
    dispatch,
    planning_grid,
    ring_array,
)
from planners import Cell, Grid

BASE = Grid.from_ascii("\n".join(["..#......", ".........", "....#....", ".........", "#........"]))
CELLS = st.tuples(st.integers(-1, 9), st.integers(-1, 5))


def same(a: Grid, b: Grid) -> bool:
    assert a.cost is not None and b.cost is not None
    return bool(np.array_equal(a.blocked, b.blocked) and np.array_equal(a.cost, b.cost))


@settings(max_examples=60, deadline=None)
@given(steps=st.lists(st.tuples(st.sets(CELLS, max_size=12), st.sets(CELLS, max_size=3),
                                st.sets(CELLS, max_size=14)),
                      min_size=1, max_size=6))  # fmt: skip
def test_the_kept_grid_equals_the_grid_built_from_every_cell(
    steps: list[tuple[set[Cell], set[Cell], set[Cell]]],
) -> None:
    fm = FireMap(BASE, near_fire_cost=7.0)
    later = None
    for burning, obstacles, warm in steps:  # fires grow, go out, obstacles come and go
        if later is not None:  # built from the map as it was when asked for, not as it is now
            assert same(later[0](), later[1])
        fm.update(burning, obstacles, warm=warm)
        expected = planning_grid(BASE, burning, obstacles, near_fire_cost=7.0, warm=warm)
        # Warm cells (an alert area) are blocked on the uniform grid and count as near a fire.
        uniform = fm.uniform()
        assert uniform is not None
        for x, y in warm:
            if BASE.in_bounds((x, y)):
                assert not uniform.is_free((x, y)) and fm.near_fire((x, y))
        later = (fm.grid_later(), expected)
        assert np.array_equal(fm.passable().blocked, expected.blocked)
        assert same(fm.grid(), expected)
        assert same(fm.escape(), planning_grid(BASE, set(), obstacles, near_fire_cost=1.0))
        extra = {(1, 1), (8, 4)}
        assert same(
            fm.grid(also_burning=extra),
            planning_grid(BASE, burning | extra, obstacles, near_fire_cost=7.0, warm=warm),
        )
    # The extra cells were for that one grid only.
    assert same(fm.grid(), planning_grid(BASE, burning, obstacles, near_fire_cost=7.0, warm=warm))


def test_an_unchanged_world_keeps_its_grid_and_a_change_makes_a_new_one() -> None:
    fm = FireMap(BASE)
    assert fm.update({(5, 1)}, set())
    first = fm.grid()
    assert not fm.update({(5, 1)}, set()) and fm.grid() is first
    assert fm.update({(5, 1), (6, 1)}, set()) and fm.grid() is not first
    assert not first.is_free((5, 1)) and first.is_free((6, 1))  # a handed-out grid never changes


@settings(max_examples=60, deadline=None)
@given(st.sets(CELLS, min_size=1, max_size=30))
def test_the_ring_array_is_the_ring(cells: set[Cell]) -> None:
    fire = sorted(cells)
    assert [tuple(c) for c in ring_array(fire).tolist()] == sorted(_ring(fire))


def test_a_fire_beyond_a_wall_across_a_large_map_is_walled_off_at_once() -> None:
    # A wall across a 1000 x 1000 map: both sides are far larger than a pocket, so the search
    # to the far side fails after searching the vehicle's whole side; then the vehicle's region
    # decides, which flooded cell by cell in Python took seconds.
    occupied = np.zeros((1000, 1000), dtype=bool)
    occupied[500, :] = True
    fire = (500, 700)
    grid = planning_grid(Grid.from_occupancy(occupied), {fire})
    began = time.perf_counter()
    found = approach(grid, (500, 300), [fire], planner="auto")
    took_s = time.perf_counter() - began
    assert isinstance(found, NoApproach) and "walled off" in found.reason
    assert took_s < 5.0, took_s  # generous: the 2-core machine is shared
    # From the fire's side it plans as before.
    path = approach(grid, (500, 900), [fire], planner="auto")
    assert not isinstance(path, NoApproach) and path.goal == (500, 701)


def test_a_large_fire_is_bounded_and_approached_from_its_nearest_free_side() -> None:
    # A 60 x 60 fire: its ring is hundreds of cells, the vehicle east of it.
    fire = tuple((x, y) for x in range(20, 80) for y in range(20, 80))
    grid = planning_grid(Grid.from_ascii("\n".join(["." * 120] * 100)), set(fire))
    decision = dispatch(grid, {1: (90, 50), 2: (2, 98)}, {"F1": fire}, planner="auto")
    ((assignment, path),) = decision.assignments
    assert assignment.sysid == 1 and path.goal == (80, 50)


def test_the_uniform_grid_blocks_the_fire_and_its_edge_and_costs_nothing_else() -> None:
    fm = FireMap(BASE)
    burning, obstacles = {(5, 1), (6, 1)}, {(1, 3)}
    fm.update(burning, obstacles)
    uniform, grid = fm.uniform(), fm.grid()
    assert uniform is not None and uniform.uniform
    edge = {c for c in _ring(sorted(burning)) if BASE.in_bounds(c)}
    for y in range(BASE.height):
        for x in range(BASE.width):
            assert uniform.is_free((x, y)) == (grid.is_free((x, y)) and (x, y) not in edge)
    # A map with terrain costs of its own is never made uniform.
    costly = BASE.with_cost(np.where(BASE.blocked, np.inf, 2.0))
    assert FireMap(costly).uniform() is None


def _two_fires() -> tuple[FireMap, Grid]:
    # Fire B (x = 10..12, y = 3..5) stands between the vehicle (x = 2) and fire A (x = 20); the
    # way round it (rows 0 and 8) keeps a cell from its edge.
    base = Grid.from_ascii("\n".join(["." * 24] * 9))
    fire_b = {(x, y) for x in range(10, 13) for y in range(3, 6)}
    fm = FireMap(base)
    fm.update(fire_b | {(20, 4)}, set())
    return fm, base


def test_on_the_uniform_grid_jps_plans_and_keeps_off_the_edge_of_other_fires() -> None:
    fm, _ = _two_fires()
    decision = dispatch(fm.grid(), {1: (2, 4)}, {"A": ((20, 4),)}, planner="auto",
                        uniform=fm.uniform())  # fmt: skip
    ((_, path),) = decision.assignments
    assert path.planner == "jps" and path.goal == (19, 4)
    edge_b = _ring([(x, y) for x in range(10, 13) for y in range(3, 6)])
    assert not set(path.cells) & edge_b
    # Costly, not blocked, on the planning grid alone: A* there cuts along B's edge or round
    # it, and the uniform path costs no more cells than that one drives.
    alone = dispatch(fm.grid(), {1: (2, 4)}, {"A": ((20, 4),)}, planner="auto")
    ((_, weighted),) = alone.assignments
    assert weighted.planner == "auto:astar" and path.hops <= weighted.hops + 4


def test_a_way_only_past_another_fire_falls_back_to_the_costly_edge() -> None:
    # A one-row corridor (y = 1) between two walls; fire B burns in the northern wall at x = 11,
    # so the corridor's cells 10-12 are its edge: the only way to fire A passes them.
    base = Grid.from_ascii("\n".join(["#" * 24, "." * 24, "#" * 24]))
    fm = FireMap(base)
    fm.update({(11, 2), (20, 1)}, set())
    uniform = fm.uniform()
    assert uniform is not None and not uniform.is_free((11, 1))
    decision = dispatch(fm.grid(), {1: (2, 1)}, {"A": ((20, 1),)}, planner="auto",
                        uniform=uniform)  # fmt: skip
    ((_, path),) = decision.assignments
    assert path.planner == "auto:astar" and (11, 1) in path.cells and path.goal == (19, 1)
    assert decision.unreachable == {}


def test_a_vehicle_on_the_edge_of_a_fire_it_pumped_is_sent_on_from_there() -> None:
    # It stands next to fire B (the edge is blocked on the uniform grid); fire A is free to
    # reach once it is out of B's edge. And one standing in a burning patch gets out through
    # it on the costly grid, as without the uniform grid.
    base = Grid.from_ascii("\n".join(["." * 14] * 14))
    patch = {(x, y) for x in range(0, 5) for y in range(0, 5) if (x, y) != (2, 2)}
    fm = FireMap(base)
    fm.update({(6, 12), (7, 12)} | patch | {(11, 11)}, set())
    vehicles = {1: (6, 11), 2: (2, 2)}
    fires = {"A": ((11, 11),)}
    decision = dispatch(fm.grid(), vehicles, fires, planner="auto", escape=fm.escape(),
                        uniform=fm.uniform())  # fmt: skip
    ((a, path),) = decision.assignments
    assert a.sysid == 1 and path.planner == "jps" and path.cells[0] == (6, 11)
    alone = dispatch(fm.grid(), {2: (2, 2)}, fires, planner="auto", escape=fm.escape(),
                     uniform=fm.uniform())  # fmt: skip
    ((b, out),) = alone.assignments
    assert b.sysid == 2 and out.planner == "auto:astar" and out.cells[0] == (2, 2)


def test_fires_waiting_for_a_vehicle_are_not_each_planned_to_say_they_are_reachable(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import gcs._dispatch as d

    base = Grid.from_ascii("\n".join(["." * 60] * 60))
    fires = {f"F{i}": ((5 + 5 * (i % 10), 10 + 20 * (i // 10)),) for i in range(30)}
    fm = FireMap(base)
    fm.update({c for cells in fires.values() for c in cells}, set())
    planned = []
    real = d.approach_or_reason

    def counting(*args: object, **kw: object) -> object:
        planned.append(args[1])
        return real(*args, **kw)  # type: ignore[arg-type]

    monkeypatch.setattr(d, "approach_or_reason", counting)
    decision = dispatch(fm.grid(), {1: (32, 20)}, fires, planner="auto", escape=fm.escape(),
                        uniform=fm.uniform(), passable=fm.passable())  # fmt: skip
    assert len(decision.assignments) == 1 and decision.unreachable == {}
    assert len(planned) <= 3, len(planned)  # the nearest fire's pairs, not one per fire
    # A fire walled off from the vehicle is still found out, with its reason.
    walled = base.with_blocked(
        [(x, y) for x in range(0, 7) for y in range(0, 7) if x == 6 or y == 6]
    )
    fm2 = FireMap(walled)
    fm2.update({(2, 2)}, set())
    lone = dispatch(fm2.grid(), {1: (30, 30)}, {"W": ((2, 2),)}, planner="auto",
                    uniform=fm2.uniform(), passable=fm2.passable())  # fmt: skip
    assert "walled off" in lone.unreachable["W"]
