"""Several vehicles on one large fire: how many a fire takes, which vehicles go (by road, not as
the crow flies), each to its own part of the fire, never two at one approach cell; every
waiting fire gets its first vehicle before a large one gets a second."""

from __future__ import annotations

import dataclasses
import math

from hypothesis import given, settings
from hypothesis import strategies as st

from gcs._dispatch import (
    Assignment,
    DispatchProblem,
    NoApproach,
    approach,
    dispatch,
    nearest_by_path_cost,
    planning_grid,
    spacing_cells,
    vehicles_wanted,
)
from planners import Cell, Grid

# A wall along y = 5 from x = 0 to 39, open only at x = 40; seven free rows above it.
WALL = "\n".join(["." * 41] * 7 + ["#" * 40 + "."] + ["." * 41] * 5)  # y = 12 .. 6 | 5 | 4 .. 0
# A 7 x 3 fire above the wall: 21 cells.
FIRE = tuple((x, y) for x in range(2, 9) for y in range(7, 10))


def chebyshev(a: Cell, b: Cell) -> int:
    return max(abs(a[0] - b[0]), abs(a[1] - b[1]))


def next_to(cell: Cell, fire: tuple[Cell, ...]) -> bool:
    return any(chebyshev(cell, c) == 1 for c in fire)


def test_how_many_vehicles_a_fire_takes() -> None:
    assert [vehicles_wanted(n, 10) for n in (0, 1, 10, 11, 21)] == [1, 1, 1, 2, 3]
    # Apart enough that two vehicles' shares of the fire do not overlap.
    assert spacing_cells(11) == 4


def test_a_large_fire_takes_the_two_vehicles_nearest_by_road_each_at_its_own_part() -> None:
    grid = Grid.from_ascii(WALL)
    # Vehicle 1 is three cells from the fire as the crow flies, seventy by road (round the
    # wall's end); 2 and 3 are on the fire's side.
    vehicles = {1: (5, 4), 2: (16, 8), 3: (22, 11)}
    assert min(vehicles, key=lambda s: min(math.dist(vehicles[s], c) for c in FIRE)) == 1
    assert vehicles_wanted(len(FIRE), 11) == 2
    decision = dispatch(planning_grid(grid, set(FIRE)), vehicles, {"F1": FIRE},
                        slots={"F1": 2}, spacing=spacing_cells(11))  # fmt: skip
    assert [a.sysid for a, _ in decision.assignments] == [2, 3]
    (first, p1), (second, p2) = decision.assignments
    assert first.apart_from == () and second.apart_from == (p1.goal,)
    assert next_to(p1.goal, FIRE) and next_to(p2.goal, FIRE)
    # Different parts of the fire: at least the spacing apart, so not the same cell.
    assert chebyshev(p1.goal, p2.goal) >= 4
    for path in (p1, p2):
        assert not set(path.cells) & set(FIRE)
        assert all(c[1] != 5 or c[0] == 40 for c in path.cells)  # nobody drove through the wall
    assert decision.unreachable == {}


def test_every_waiting_fire_gets_its_first_vehicle_before_a_large_one_gets_a_second() -> None:
    grid = Grid.from_ascii(WALL)
    small = ((35, 10),)
    vehicles = {1: (12, 8), 2: (14, 8)}  # both nearer the large fire than the small one
    fires = {"F1": FIRE, "F2": small}
    decision = dispatch(planning_grid(grid, {*FIRE, *small}), vehicles, fires,
                        slots={"F1": 2, "F2": 1}, spacing=4)  # fmt: skip
    assert {(a.sysid, a.incident) for a, _ in decision.assignments} == {(1, "F1"), (2, "F2")}


def test_a_vehicle_joins_a_fought_fire_apart_from_the_one_there() -> None:
    grid = Grid.from_ascii(WALL)
    held = (9, 8)  # the approach cell of the vehicle already on the east side of the fire
    decision = dispatch(planning_grid(grid, set(FIRE)), {2: (16, 8)}, {"F1": FIRE},
                        slots={"F1": 1}, held={"F1": (held,)}, spacing=4)  # fmt: skip
    ((a, path),) = decision.assignments
    assert a == Assignment(sysid=2, incident="F1", apart_from=(held,))
    assert next_to(path.goal, FIRE) and chebyshev(path.goal, held) >= 4


def test_a_fought_fire_with_no_part_left_takes_nobody_and_is_not_unreachable() -> None:
    grid = Grid.from_ascii(WALL)
    decision = dispatch(planning_grid(grid, set(FIRE)), {2: (16, 8)}, {"F1": FIRE},
                        slots={"F1": 1}, held={"F1": ((9, 8),)}, spacing=40)  # fmt: skip
    assert decision.assignments == ()
    assert decision.unreachable == {}  # it is being fought: waiting for nothing


def test_never_two_vehicles_at_one_approach_cell() -> None:
    grid = planning_grid(Grid.from_ascii("...\n...\n..."), {(1, 1)})
    ring = [(x, y) for x in range(3) for y in range(3) if (x, y) != (1, 1)]
    # Spacing 0 or 1 still keeps a held cell for its vehicle alone.
    for spacing in (0, 1):
        found = approach(grid, (0, 0), [(1, 1)], planner="astar", apart_from=[(0, 0)],
                         spacing=spacing)  # fmt: skip
        assert not isinstance(found, NoApproach) and found.goal != (0, 0)
    every = approach(grid, (0, 0), [(1, 1)], planner="astar", apart_from=ring)
    assert isinstance(every, NoApproach) and "from the vehicles on it" in every.reason


def test_the_rule_decides_how_many_go() -> None:
    # A rule that ignores the extra places: one vehicle per fire, whatever its size.
    def one_each(problem: DispatchProblem) -> tuple[Assignment, ...]:
        return nearest_by_path_cost(dataclasses.replace(problem, approach_to=None))

    grid = Grid.from_ascii(WALL)
    args = (planning_grid(grid, set(FIRE)), {2: (16, 8), 3: (22, 11)}, {"F1": FIRE})
    assert len(dispatch(*args, slots={"F1": 2}, spacing=4).assignments) == 2
    assert [a.sysid for a, _ in dispatch(*args, slots={"F1": 2}, rule=one_each).assignments] == [2]


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    nv=st.integers(1, 4),
    slots=st.integers(1, 4),
    spacing=st.integers(1, 5),
)
def test_vehicles_on_one_fire_hold_distinct_spaced_cells(
    seed: int, nv: int, slots: int, spacing: int
) -> None:
    import numpy as np

    rng = np.random.default_rng(seed)
    occupied = rng.random((16, 20)) < 0.15
    fire = tuple((int(x), int(y)) for x in range(8, 12) for y in range(6, 10) if not occupied[y, x])
    free = [
        (x, y) for y in range(16) for x in range(20) if not occupied[y, x] and (x, y) not in fire
    ]
    picks = rng.choice(len(free), size=min(nv, len(free)), replace=False)
    vehicles = {i + 1: free[int(k)] for i, k in enumerate(picks)}
    grid = planning_grid(Grid(occupied=occupied), set(fire))
    decision = dispatch(grid, vehicles, {"F1": fire}, slots={"F1": slots}, spacing=spacing)
    goals = [p.goal for _, p in decision.assignments]
    assert len(decision.assignments) <= slots
    assert len({a.sysid for a, _ in decision.assignments}) == len(decision.assignments)
    for i, g in enumerate(goals):
        assert next_to(g, fire)
        assert all(chebyshev(g, h) >= spacing for h in goals[:i])
