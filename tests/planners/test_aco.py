"""Ch. 9: three ants, the worked examples 9.5.1 and 9.5.2."""

from __future__ import annotations

import numpy as np
import pytest

from planners import Grid, Moves, PlannerFailedError, plan
from planners._aco import aco, ant_walk, turns
from planners._conventions import from_transposed_quadrant as cell
from planners._conventions import to_transposed_quadrant as thesis

CUT = Moves(corner_cutting=True)
EMPTY5 = Grid.from_occupancy(np.zeros((5, 5), dtype=bool))


def test_9_5_1_without_obstacles_the_diagonal() -> None:
    """9.5.1: start (1, 1), goal (4, 4), no obstacle; published path the diagonal.

    With the ants on all three moves (the first iteration) the diagonal ant wins. After that
    the ants start on random moves, and step 9 judges only the last iteration's ants: when none
    of the three starts on the diagonal (probability 8/27) the answer is a 4-move path.
    """
    published = [(1, 1), (2, 2), (3, 3), (4, 4)]
    p = aco(EMPTY5, cell(1, 1), cell(4, 4), moves=CUT, iterations=1)
    assert [thesis(c) for c in p.cells] == published
    got = []
    for seed in range(30):
        p = aco(EMPTY5, cell(1, 1), cell(4, 4), moves=CUT, rng=np.random.default_rng(seed))
        got.append(p.hops)
    assert set(got) == {3, 4}
    assert got.count(3) > got.count(4)


def test_9_5_2_the_published_path_is_the_diagonal_ants_walk() -> None:
    """9.5.2: start (1, 1), goal (4, 4), obstacle (3, 3); published path
    (1,1) (2,2) (2,3) (3,4) (4,4).

    The ant placed on the diagonal walks exactly that path (the tie between UP (3, 2) and
    RIGHT (2, 3) goes to RIGHT, the lower move number). But the ants placed RIGHT or UP walk
    4-move paths with 2 turns, against the diagonal ant's 3, so step 10 picks one of those
    whenever the last iteration has one: the published path is the planner's answer only when
    all three ants of iteration 50 start on the diagonal (probability 1/27).
    """
    grid = EMPTY5.with_blocked([cell(3, 3)])
    tau = np.where(grid.blocked, 0.0, 1.0)
    diagonal = ant_walk(grid, tau, (1, 1), (2, 2), (4, 4))
    assert diagonal == [(1, 1), (2, 2), (2, 3), (3, 4), (4, 4)]
    right = ant_walk(grid, tau, (1, 1), (1, 2), (4, 4))
    up = ant_walk(grid, tau, (1, 1), (2, 1), (4, 4))
    assert right == [(1, 1), (1, 2), (2, 3), (3, 4), (4, 4)]
    assert up == [(1, 1), (2, 1), (3, 2), (4, 3), (4, 4)]
    assert (turns(diagonal), turns(right), turns(up)) == (3, 2, 2)
    first = aco(grid, cell(1, 1), cell(4, 4), moves=CUT, iterations=1)
    assert [thesis(c) for c in first.cells] in (right, up)
    answers = set()
    for seed in range(40):
        p = aco(grid, cell(1, 1), cell(4, 4), moves=CUT, rng=np.random.default_rng(seed))
        assert p.hops == 4
        answers.add(tuple(thesis(c) for c in p.cells))
    assert answers <= {tuple(right), tuple(up), tuple(diagonal)}
    assert {tuple(right), tuple(up)} <= answers


def test_same_seed_same_path_and_iterations_are_settable() -> None:
    grid = Grid.from_occupancy(np.zeros((10, 10), dtype=bool)).with_blocked([(3, 4), (6, 6)])
    a = plan(grid, (0, 0), (9, 9), planner="aco", seed=3, corner_cutting=True)
    b = plan(grid, (0, 0), (9, 9), planner="aco", seed=3, corner_cutting=True)
    assert a == b
    # One iteration: the ants on RIGHT, DIAGONAL and UP; (6, 6) blocks the straight diagonal,
    # so the best of their walks is one move longer than it.
    assert aco(grid, (0, 0), (9, 9), moves=CUT, iterations=1).hops == 10


def test_goal_below_or_left_of_the_actor_breaks_assumption_4() -> None:
    with pytest.raises(PlannerFailedError) as err:
        aco(EMPTY5, (2, 2), (0, 4))
    assert err.value.kind == "assumption"


def test_ants_that_pass_the_goal_row_dead_end() -> None:
    # A wall across the row below the goal's column leaves every ant at the grid's east edge.
    grid = EMPTY5.with_blocked([cell(3, 1), cell(3, 2), cell(3, 0)])
    with pytest.raises(PlannerFailedError) as err:
        aco(grid, cell(0, 0), cell(4, 1), moves=CUT)
    assert err.value.kind == "dead-end"


def test_iterations_must_be_positive() -> None:
    with pytest.raises(ValueError, match="iterations"):
        aco(EMPTY5, (0, 0), (4, 4), iterations=0)
