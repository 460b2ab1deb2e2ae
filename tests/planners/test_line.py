"""Ch. 8: the three cases, alternate cells, the integrity check and the rotation plan."""

from __future__ import annotations

import numpy as np
import pytest

from planners import Grid, Moves, PlannerFailedError, plan
from planners._line import (
    NEXT_CELL,
    LinePath,
    alternate_cells,
    integrity_check,
    intermediate_cells,
    line,
    rotation_plan,
)

CUT = Moves(corner_cutting=True)
EMPTY = Grid.from_occupancy(np.zeros((10, 10), dtype=bool))


def test_fig_8_4_1_case_i_x1_equals_x2_without_obstacles() -> None:
    up = line(EMPTY, (3, 1), (3, 8), moves=CUT)
    assert up.cells == tuple((3, y) for y in range(1, 9))
    # Case (i)b, which as printed never runs (it loops on y1 < y2 while decrementing).
    down = line(EMPTY, (3, 8), (3, 1), moves=CUT)
    assert down.cells == tuple((3, y) for y in range(8, 0, -1))


def test_fig_8_4_2_case_i_with_an_obstacle_fails_as_published() -> None:
    # Going up, the up cell of (3, 5) is the line's own next cell; the integrity check
    # recomputes the cell between (3, 4) and (3, 6), which is (3, 5) again: "obstacle".
    with pytest.raises(PlannerFailedError) as err:
        line(EMPTY.with_blocked([(3, 5)]), (3, 1), (3, 8), moves=CUT)
    assert err.value.kind == "obstacle"
    # Going down, the up cell is the cell just visited, so it repeats: "jump".
    with pytest.raises(PlannerFailedError) as err:
        line(EMPTY.with_blocked([(3, 5)]), (3, 8), (3, 1), moves=CUT)
    assert err.value.kind == "jump"


def test_fig_8_4_4_case_ii_x1_less_than_x2_without_obstacles() -> None:
    p = line(EMPTY, (0, 0), (9, 4), moves=CUT)
    # y = 4x/9 rounded half away from zero at x = 0..9.
    assert [c[1] for c in p.cells] == [0, 0, 1, 1, 2, 2, 3, 3, 4, 4]


def test_fig_8_4_3_case_ii_with_an_obstacle_takes_the_up_cell() -> None:
    p = line(EMPTY.with_blocked([(5, 2)]), (0, 0), (9, 4), moves=CUT)
    assert p.cells[5] == (5, 3)
    assert p.hops == 9


def test_case_ii_obstacle_whose_up_cell_is_two_rows_off_fails() -> None:
    # (4, 2) -> up (4, 3) leaves (3, 1) -> (4, 3); the cell between is at x = 3.5, which rounds
    # half away from zero back onto the obstacle (4, 2).
    with pytest.raises(PlannerFailedError) as err:
        line(EMPTY.with_blocked([(4, 2)]), (0, 0), (9, 4), moves=CUT)
    assert err.value.kind == "obstacle"


def test_fig_8_4_5_and_8_4_6_case_iii_x1_greater_than_x2() -> None:
    free = line(EMPTY, (9, 6), (1, 2), moves=CUT)
    assert [c[0] for c in free.cells] == list(range(9, 0, -1))
    blocked = line(EMPTY.with_blocked([(5, 4)]), (9, 6), (1, 2), moves=CUT)
    assert blocked.cells[4] == (5, 5)
    assert blocked.hops == free.hops


def test_phase_one_as_printed_is_repaired_as_documented() -> None:
    # Case (ii) stores x1 .. x2 once each; the goal is the last cell.
    assert intermediate_cells((0, 0), (3, 3)) == [(0, 0), (1, 1), (2, 2), (3, 3)]
    assert intermediate_cells((3, 3), (0, 0)) == [(3, 3), (2, 2), (1, 1), (0, 0)]


def test_alternate_cells_up_else_right_unchecked() -> None:
    grid = EMPTY.with_blocked([(1, 1), (1, 2), (2, 2)])
    # (1, 1)'s up cell is blocked so it takes the right cell (2, 1); (2, 2)'s up (2, 3) is free.
    assert alternate_cells(grid, [(0, 0), (1, 1), (2, 2), (3, 3)]) == [
        (0, 0),
        (2, 1),
        (2, 3),
        (3, 3),
    ]
    # The right cell is not checked: both blocked gives a blocked cell.
    grid = EMPTY.with_blocked([(1, 1), (1, 2), (2, 1)])
    assert alternate_cells(grid, [(0, 0), (1, 1), (2, 2)]) == [(0, 0), (2, 1), (2, 2)]


def test_integrity_check_splits_steep_steps_stepping_y() -> None:
    assert integrity_check([(0, 0), (1, 3)]) == [(0, 0), (0, 1), (1, 2), (1, 3)]
    assert integrity_check([(0, 0), (4, 0)]) == [(0, 0), (1, 0), (2, 0), (3, 0), (4, 0)]


def test_steep_lines_without_obstacles_succeed() -> None:
    p = line(EMPTY, (0, 0), (3, 9), moves=CUT)
    assert p.hops == 9


def test_rotation_plan_matches_fig_8_3_6() -> None:
    # Every (target, facing) pair of the printed table: (c - f) * 45.
    compass = {v: k for k, v in NEXT_CELL.items()}
    for f in range(1, 9):
        for c in range(1, 9):
            # Face f (one step), then step c.
            fx, fy = compass[f]
            cx, cy = compass[c]
            cells = ((0, 0), (fx, fy), (fx + cx, fy + cy))
            numbers, angles = rotation_plan(cells)
            assert numbers == (f, c)
            assert angles[1] == (c - f) * 45
    # The actor starts facing east: a first step north is +90.
    assert rotation_plan(((0, 0), (0, 1))) == ((3,), (90.0,))


def test_plan_returns_the_rotation_plan() -> None:
    p = plan(EMPTY, (2, 3), (7, 8), planner="line", corner_cutting=True)
    assert isinstance(p, LinePath)
    assert p.next_cells == (2, 2, 2, 2, 2)
    assert p.rotations_deg == (45.0, 0.0, 0.0, 0.0, 0.0)
