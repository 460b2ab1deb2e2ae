"""plan(): the move rules, metrics, errors and determinism every planner shares."""

import math

import numpy as np
import pytest

from planners import (
    BlockedCellError,
    Grid,
    InvalidPathError,
    Moves,
    NoPathError,
    OutOfGridError,
    UnknownPlannerError,
    make_path,
    plan,
)

# Two blocked cells touching at a corner: the diagonal between them is the corner rule's case.
CORNER = Grid.from_ascii(
    """
    #.
    .#
    """.replace(" ", "")
)


@pytest.mark.parametrize("planner", ["astar", "dijkstra"])
def test_corner_cutting_is_explicit(planner):
    with pytest.raises(NoPathError):
        plan(CORNER, (0, 0), (1, 1), planner=planner)
    path = plan(CORNER, (0, 0), (1, 1), planner=planner, corner_cutting=True)
    assert path.cells == ((0, 0), (1, 1))
    assert path.cost == pytest.approx(math.sqrt(2))


@pytest.mark.parametrize("planner", ["astar", "dijkstra"])
def test_metrics_and_connectivity(planner):
    grid = Grid.from_occupancy(np.zeros((5, 5), dtype=bool))
    octile = plan(grid, (0, 0), (4, 2), planner=planner)
    assert octile.cost == pytest.approx(2 + 2 * math.sqrt(2))
    assert octile.hops == 4
    hops = plan(grid, (0, 0), (4, 2), planner=planner, metric="hops")
    assert hops.cost == 4
    assert hops.metric == "hops"
    four = plan(grid, (0, 0), (4, 2), planner=planner, connectivity=4)
    assert four.cost == 6
    assert four.hops == 6
    assert all(
        abs(a[0] - b[0]) + abs(a[1] - b[1]) == 1
        for a, b in zip(four.cells, four.cells[1:], strict=False)
    )


def test_traversal_cost_steers_the_path():
    cost = np.ones((3, 5))
    cost[1, 1:4] = 10.0  # an expensive band across the middle row
    grid = Grid.from_occupancy(np.zeros((3, 5)), cost=cost)
    path = plan(grid, (0, 1), (4, 1))
    assert all(cell[1] != 1 for cell in path.cells[1:-1])
    assert path.cost == pytest.approx(2 + 2 * math.sqrt(2))
    # Under the hop metric, cell costs do not count: straight through.
    assert plan(grid, (0, 1), (4, 1), metric="hops").cells == tuple((x, 1) for x in range(5))


def test_the_walled_in_actor_has_no_path():
    grid = Grid.from_ascii(
        """
        .....
        .###.
        .#.#.
        .###.
        .....
        """.replace(" ", "")
    )
    with pytest.raises(NoPathError, match="no path from 2,2 to 0,0") as info:
        plan(grid, (2, 2), (0, 0), corner_cutting=True)
    assert info.value.expanded == 1


@pytest.mark.parametrize(
    ("start", "goal", "error", "text"),
    [
        ((-1, 0), (1, 1), OutOfGridError, "start -1,0 is outside"),
        ((0, 0), (2, 9), OutOfGridError, "goal 2,9"),
        ((1, 0), (0, 0), BlockedCellError, "start 1,0 is on a blocked cell"),
    ],
)
def test_bad_endpoints(start, goal, error, text):
    grid = Grid.from_ascii("...\n.#.\n.#.\n")
    with pytest.raises(error, match=text):
        plan(grid, start, goal)


def test_unknown_planner_lists_the_known_ones():
    with pytest.raises(UnknownPlannerError, match=r"known planners: .*astar"):
        plan(CORNER, (0, 0), (0, 0), planner="teleport")


def test_start_equal_goal_is_a_one_cell_path():
    path = plan(Grid.from_ascii(".\n"), (0, 0), (0, 0))
    assert path.cells == ((0, 0),)
    assert path.cost == 0
    assert path.hops == 0


def test_same_input_same_path():
    rng = np.random.default_rng(11)
    grid = Grid.from_occupancy(rng.random((40, 40)) < 0.25)
    free = np.argwhere(~grid.blocked)
    (sy, sx), (gy, gx) = free[0], free[-1]
    runs = {plan(grid, (sx, sy), (gx, gy)).cells for _ in range(3)}
    assert len(runs) == 1


def test_make_path_refuses_broken_paths():
    grid = Grid.from_ascii("...\n.#.\n...\n")
    moves = Moves()
    with pytest.raises(InvalidPathError, match="blocked"):
        make_path(
            grid,
            [(0, 0), (1, 1), (2, 2)],
            start=(0, 0),
            goal=(2, 2),
            moves=moves,
            metric="octile",
            planner="t",
            expanded=0,
        )
    with pytest.raises(InvalidPathError, match="not one legal move"):
        make_path(
            grid,
            [(0, 0), (2, 0)],
            start=(0, 0),
            goal=(2, 0),
            moves=moves,
            metric="octile",
            planner="t",
            expanded=0,
        )
    with pytest.raises(InvalidPathError, match="ends at"):
        make_path(
            grid,
            [(0, 0), (1, 0)],
            start=(0, 0),
            goal=(2, 0),
            moves=moves,
            metric="octile",
            planner="t",
            expanded=0,
        )
    with pytest.raises(InvalidPathError, match="empty"):
        make_path(
            grid,
            [],
            start=(0, 0),
            goal=(2, 0),
            moves=moves,
            metric="octile",
            planner="t",
            expanded=0,
        )
