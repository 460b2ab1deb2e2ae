"""Ch. 5: the direction table, freespacesearch, and the figure cases."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from planners import Grid, Moves, NoPathError, PlannerFailedError, astar, plan
from planners._conventions import to_matrix
from planners._direction import MOVES, direction, direction_planner

CUT = Moves(corner_cutting=True)


def empty(n: int) -> Grid:
    return Grid.from_occupancy(np.zeros((n, n), dtype=bool))


def test_direction_moves_toward_the_goal_in_every_sign_case() -> None:
    # The arithmetic of the cases (not the labels of Fig. 5.2.3) brings each coordinate closer.
    for ds in ((-3, 2), (-3, 0), (-3, -2), (0, -2), (3, -2), (3, 0), (3, 2), (0, 2)):
        xs, ys = 5, 5
        xg, yg = xs + ds[0], ys + ds[1]
        dr, dc = MOVES[direction(xs, xg, ys, yg)]
        assert abs(xs + dr - xg) < abs(xs - xg) or xs == xg
        assert abs(ys + dc - yg) < abs(ys - yg) or ys == yg


def test_moves_are_numbered_anticlockwise() -> None:
    import math

    angles = [math.atan2(-dr, dc) for _, (dr, dc) in sorted(MOVES.items())]
    steps = [(b - a) % (2 * math.pi) for a, b in itertools.pairwise(angles)]
    assert steps == pytest.approx([math.pi / 4] * 7)


@pytest.mark.parametrize("goal", [(9, 9), (0, 9), (0, 0), (9, 0), (5, 9), (5, 0), (0, 5), (9, 5)])
def test_fig_5_4_1_without_obstacles_every_quadrant_and_axis_is_optimal(
    goal: tuple[int, int],
) -> None:
    # Without obstacles the moves are Chebyshev-greedy: as short in hops as A*.
    grid = empty(10)
    p = direction_planner(grid, (5, 5), goal, metric="hops")
    assert p.hops == astar(grid, (5, 5), goal, metric="hops").hops


def test_the_printed_loop_condition_would_stop_early() -> None:
    # while (xs-xg != 0) and (ys-yg != 0) stops when one coordinate matches; the module runs on
    # to the goal.
    p = direction_planner(empty(10), (5, 5), (9, 7))
    xs, ys = to_matrix(p.cells[2], 10, 10)
    xg, yg = to_matrix((9, 7), 10, 10)
    assert ys - yg == 0 or xs - xg == 0  # where the printed loop would have stopped
    assert p.cells[-1] == (9, 7)


def test_fig_5_4_2_with_an_obstacle_freespacesearch_turns_anticlockwise() -> None:
    grid = empty(5).with_blocked([(2, 2)])
    p = direction_planner(grid, (0, 0), (4, 4), moves=CUT)
    # Up-right (1) is blocked at (2, 2); the next anticlockwise, up (2), is taken.
    assert p.cells == ((0, 0), (1, 1), (1, 2), (2, 3), (3, 4), (4, 4))


def test_freespacesearch_wraps_past_direction_8() -> None:
    # Goal due east (8) is blocked and so is up-right (1): the search wraps 8 -> 1 -> 2 (up).
    grid = empty(5).with_blocked([(3, 2), (3, 3)])
    p = direction_planner(grid, (2, 2), (4, 2), moves=CUT)
    assert p.cells[1] == (2, 3)


def test_walled_in_actor_has_no_path() -> None:
    walls = [(x, y) for x in (1, 2, 3) for y in (1, 2, 3) if (x, y) != (2, 2)]
    with pytest.raises(NoPathError):
        direction_planner(empty(5).with_blocked(walls), (2, 2), (4, 4))


def test_a_wall_in_front_of_the_goal_makes_it_loop() -> None:
    # A U-shaped wall: the actor walks into the pocket and circles; the planner says "loop".
    grid = Grid.from_ascii(
        """
        .......
        .#####.
        .#...#.
        .#...#.
        .......
        .......
        .......
        """.replace(" ", "")
    )
    with pytest.raises(PlannerFailedError) as err:
        direction_planner(grid, (3, 3), (3, 6), moves=CUT)
    assert err.value.kind == "loop"


def test_without_corner_cutting_a_cut_corner_is_a_move_rule_failure() -> None:
    grid = empty(4).with_blocked([(1, 0), (0, 1)])
    assert plan(grid, (0, 0), (2, 2), planner="direction", corner_cutting=True).hops == 2
    with pytest.raises(PlannerFailedError) as err:
        plan(grid, (0, 0), (2, 2), planner="direction")
    assert err.value.kind == "move-rule"
