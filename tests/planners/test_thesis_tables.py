"""Ch. 10, Tables 10.4.1 and 10.4.2: A*, direction and line on the thesis's 10 x 10 grid.

The grid is 10 x 10, the start (2, 3), the goal (7, 8), the path cost in hops (10.5: "one unit
as one hop moving from one cell to another cell in an 8-point neighbourhood"), and diagonals
may pass between obstacles, as in every chapter of the thesis. The thesis does not print its
obstacle cells, so they are fixed here by the protocol it describes:

Phase I (Table 10.4.1) -- "the obstacles are placed in the intermediate points one by one" of
the obstacle-free path, which is the diagonal (3, 4) (4, 5) (5, 6) (6, 7), from the start's
end: {(3, 4)}, {(3, 4), (4, 5)}, {..., (5, 6)}, {..., (6, 7)}.

Phase II (Table 10.4.2) -- "the obstacles are kept one by one, which destroys the path obtained
in the previous step": it starts from phase I's one obstacle (3, 4), and each new obstacle is
the middle intermediate cell of A*'s path of the step before: (4, 5), then (5, 5), (4, 6),
(6, 5), giving the two- to five-obstacle rows.

Published path costs against what a faithful implementation gives:

=========  ===========================  =============================
row        published A* / dir / line    measured A* / dir / line
=========  ===========================  =============================
I-0        5 / 5 / 5                    5 / 5 / 5
I-1..I-4   6,6,6,6 / 6,6,6,6 / 6,7,8,9  6,6,6,6 / 6,6,6,6 / obstacle x4
II-2..II-5 6,6,6,6 / 6,6,6,6 / 6,7,8,9  6,6,7,7 / 6,6,7,7 / obstacle x4
=========  ===========================  =============================

Why they differ:

- Line: phase two replaces the blocked diagonal cell (3, 4) by its up cell (3, 5), leaving
  (2, 3) -> (3, 5), two rows in one column. Stepping x, as 8.3.1 prints, finds no cell between
  them, so the printed integrity check never ends; stepping y (the module's reading of the
  check's intent) puts the cell at x = 2.5, which MATLAB's rounding takes to 3 -- back onto
  the obstacle (3, 4). Every row with an obstacle on the line ends in ``obstacle``. The
  published 6, 7, 8, 9 cannot be reached from the printed pseudo-code by any reading found.
- A* and direction in phase II: the thesis's obstacles are unknown; with this protocol the
  third and fourth obstacles close the 6-hop routes, and both planners need 7. Direction
  equals A* in every row, which is the thesis's claim for it.
"""

from __future__ import annotations

import numpy as np
import pytest

from planners import Grid, PlannerFailedError, plan

START, GOAL = (2, 3), (7, 8)
EMPTY = Grid.from_occupancy(np.zeros((10, 10), dtype=bool))
PHASE_I = [(3, 4), (4, 5), (5, 6), (6, 7)]
PHASE_II = [(3, 4), (4, 5), (5, 5), (4, 6), (6, 5)]


def hops(grid: Grid, planner: str) -> int | str:
    try:
        return plan(grid, START, GOAL, planner=planner, metric="hops", corner_cutting=True).hops
    except PlannerFailedError as exc:
        return exc.kind


def test_the_obstacle_free_path_is_the_diagonal_and_all_three_agree() -> None:
    p = plan(EMPTY, START, GOAL, metric="hops", corner_cutting=True)
    assert p.cells[1:-1] == tuple(PHASE_I)
    assert [hops(EMPTY, name) for name in ("astar", "direction", "line")] == [5, 5, 5]


@pytest.mark.parametrize(
    ("count", "expected"),
    [
        (1, (6, 6, "obstacle")),
        (2, (6, 6, "obstacle")),
        (3, (6, 6, "obstacle")),
        (4, (6, 6, "obstacle")),
    ],
)
def test_table_10_4_1_phase_i(count: int, expected: tuple[int | str, ...]) -> None:
    grid = EMPTY.with_blocked(PHASE_I[:count])
    assert tuple(hops(grid, name) for name in ("astar", "direction", "line")) == expected


def test_phase_ii_obstacles_follow_the_protocol() -> None:
    placed = [PHASE_II[0]]
    for nxt in PHASE_II[1:]:
        path = plan(EMPTY.with_blocked(placed), START, GOAL, metric="hops", corner_cutting=True)
        middle = path.cells[len(path.cells) // 2]
        assert middle == nxt
        placed.append(middle)


@pytest.mark.parametrize(
    ("count", "expected"),
    [
        (2, (6, 6, "obstacle")),
        (3, (6, 6, "obstacle")),
        (4, (7, 7, "obstacle")),
        (5, (7, 7, "obstacle")),
    ],
)
def test_table_10_4_2_phase_ii(count: int, expected: tuple[int | str, ...]) -> None:
    grid = EMPTY.with_blocked(PHASE_II[:count])
    assert tuple(hops(grid, name) for name in ("astar", "direction", "line")) == expected


def test_direction_never_longer_than_astar_on_both_tables() -> None:
    for obstacles in [PHASE_I[:k] for k in range(5)] + [PHASE_II[:k] for k in range(2, 6)]:
        grid = EMPTY.with_blocked(obstacles)
        assert hops(grid, "direction") == hops(grid, "astar")
