"""Ch. 6: the three-neuron model, its fallbacks and its assumptions."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from planners import Grid, Moves, PlannerFailedError, astar, plan
from planners._conventions import from_number, to_number
from planners._neural import network, neural, weights

CUT = Moves(corner_cutting=True)


def empty(w: int, h: int | None = None) -> Grid:
    return Grid.from_occupancy(np.zeros((h or w, w), dtype=bool))


def test_weights_are_one_hot_on_a_square_grid() -> None:
    n = 20
    for s, g in itertools.combinations(range(1, n * n + 1), 2):
        if (g - s) % 97:  # a thinned sample keeps this fast
            continue
        assert sum(weights(s, g, n)) == 1


def test_network_output_is_one_of_the_three_moves() -> None:
    n = 10
    for s in range(1, 90):
        for g in range(s + 1, 101):
            assert network(s, g, n) in (s + n + 1, s + n, s + 1)


def test_fig_6_5_1_from_cell_1_reaches_every_goal_of_an_empty_grid() -> None:
    # From the top-left corner the actor reaches all 99 goals of an empty 10 x 10 grid, never
    # in fewer hops than A*, and sometimes in more: for cell 22, |1 - 22| = 21 is a multiple of
    # neither 11 nor 10, so the first move is s + 1 and the route takes 3 hops instead of 2.
    n = 10
    grid = empty(n)
    start = from_number(1, n, n)
    longer = []
    for g in range(2, n * n + 1):
        goal = from_number(g, n, n)
        hops = neural(grid, start, goal, metric="hops").hops
        best = astar(grid, start, goal, metric="hops").hops
        assert hops >= best
        if hops > best:
            longer.append(g)
    assert 22 in longer
    assert len(longer) == 36


def test_fig_6_5_2_obstacle_on_the_diagonal_takes_the_up_move() -> None:
    # 6.4.1: diagonal s+n+1 blocked, both others free -> s+n.
    grid = empty(5).with_blocked([from_number(7, 5, 5)])
    p = neural(grid, from_number(1, 5, 5), from_number(13, 5, 5), moves=CUT)
    assert [to_number(c, 5, 5) for c in p.cells] == [1, 6, 12, 13]


def test_actor_not_at_cell_1_breaks_assumption_4() -> None:
    with pytest.raises(PlannerFailedError) as err:
        plan(empty(5), (2, 2), (4, 0), planner="neural")
    assert err.value.kind == "assumption"


def test_l_shaped_obstacles_break_assumption_7() -> None:
    grid = empty(5).with_blocked([(2, 2), (3, 2), (2, 1)])
    with pytest.raises(PlannerFailedError) as err:
        neural(grid, (0, 4), (4, 0))
    assert err.value.kind == "assumption"


def test_the_numbering_wraps_across_the_east_edge() -> None:
    # On a 3 x 5 grid, goal 13 is 12 = 3 x 4 cells on: the diagonal test fires, and from cell 9
    # (the east column) the "diagonal" 13 is the first cell of the next row.
    with pytest.raises(PlannerFailedError) as err:
        neural(empty(3, 5), (0, 4), (0, 0))
    assert err.value.kind == "left-grid"
    assert "9 -> 13" in err.value.detail
