"""The compiled planners' contract: JPS's refusals, auto's choice, one-to-many dispatch."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planners import (
    PLANNERS,
    BlockedCellError,
    Grid,
    Moves,
    NoPathError,
    OutOfGridError,
    UnsupportedGridError,
    astar,
    auto,
    fast_astar,
    jps,
    jps_plus,
    one_to_many,
    plan,
)


def _open(h: int = 6, w: int = 7) -> Grid:
    return Grid.from_occupancy(np.zeros((h, w), dtype=bool))


def test_jps_refuses_what_it_cannot_solve_exactly() -> None:
    grid = _open()
    with pytest.raises(UnsupportedGridError, match="traversal costs"):
        jps(grid.with_cost(np.full((6, 7), 3.0)), (0, 0), (6, 5))
    with pytest.raises(UnsupportedGridError, match="8-connected"):
        jps(grid, (0, 0), (6, 5), moves=Moves(connectivity=4))
    with pytest.raises(UnsupportedGridError, match="octile"):
        jps(grid, (0, 0), (6, 5), metric="hops")
    with pytest.raises(UnsupportedGridError, match="no-corner-cutting"):
        jps_plus(grid, (0, 0), (6, 5), moves=Moves(corner_cutting=True))
    with pytest.raises(UnsupportedGridError, match="traversal costs"):
        jps_plus(grid.with_cost(np.full((6, 7), 3.0)), (0, 0), (6, 5))
    # A cost array of ones is a uniform grid: JPS runs.
    assert jps(grid.with_cost(np.ones((6, 7))), (0, 0), (6, 5)).cost == pytest.approx(
        5 * math.sqrt(2) + 1
    )


def test_auto_picks_jps_on_uniform_grids_and_astar_otherwise() -> None:
    grid = _open()
    # A grid's first query scans (no jump table for a grid planned once); later ones use JPS+.
    assert auto(grid, (0, 0), (6, 5)).planner == "auto:jps"
    assert plan(grid, (0, 0), (6, 5)).planner == "auto:jps+"
    assert plan(grid, (0, 0), (6, 5), corner_cutting=True).planner == "auto:jps"
    weighted = grid.with_cost(np.full((6, 7), 2.0))
    assert plan(weighted, (0, 0), (6, 5)).planner == "auto:astar"
    assert plan(grid, (0, 0), (6, 5), metric="hops").planner == "auto:astar"
    assert plan(grid, (0, 0), (6, 5), connectivity=4).cost == pytest.approx(11.0)


@pytest.mark.parametrize(
    "planner", ["auto", "astar-numba", "jps", "jps+", "dstarlite", "thetastar"]
)
def test_errors_are_the_foundation_errors(planner: str) -> None:
    grid = Grid.from_ascii("..#..\n..#..\n..#..\n")
    with pytest.raises(OutOfGridError):
        plan(grid, (0, 0), (5, 0), planner=planner)
    with pytest.raises(BlockedCellError):
        plan(grid, (2, 0), (4, 0), planner=planner)
    with pytest.raises(NoPathError):
        plan(grid, (0, 0), (4, 0), planner=planner)
    assert plan(grid, (1, 1), (1, 1), planner=planner).cells == ((1, 1),)


def test_compiled_planners_are_deterministic_and_registered() -> None:
    rng = np.random.default_rng(3)
    grid = Grid.from_occupancy(rng.random((40, 40)) < 0.3)
    free = [(int(x), int(y)) for y, x in np.argwhere(~grid.blocked)]
    start = free[0]
    goal = next(c for c in reversed(free) if math.isfinite(_reach(grid, start, c)))
    for name in ("auto", "astar-numba", "jps", "jps+", "dstarlite", "thetastar"):
        assert name in PLANNERS
        a = plan(grid, start, goal, planner=name)
        b = plan(grid, start, goal, planner=name)
        # auto names what ran (JPS on a grid's first query, JPS+ after): the path is the same.
        assert (a.cells, a.cost, a.expanded) == (b.cells, b.cost, b.expanded)
        assert a == b or name == "auto"


def _reach(grid: Grid, a: tuple[int, int], b: tuple[int, int]) -> float:
    try:
        return astar(grid, a, b).cost
    except NoPathError:
        return math.inf


def test_weighted_astar_matches_the_reference_with_either_direction() -> None:
    rng = np.random.default_rng(8)
    grid = Grid.from_occupancy(rng.random((30, 30)) < 0.2, cost=rng.uniform(1, 4, (30, 30)))
    free = [(int(x), int(y)) for y, x in np.argwhere(~grid.blocked)]
    for i in range(0, 200, 17):
        a, b = free[i], free[-1 - i]
        try:
            ref = astar(grid, a, b).cost
        except NoPathError:
            continue
        assert fast_astar(grid, a, b).cost == pytest.approx(ref, abs=1e-9)


@pytest.mark.parametrize("weighted", [False, True])
@pytest.mark.parametrize("toward_source", [False, True])
def test_one_to_many_matches_one_search_per_target(weighted: bool, toward_source: bool) -> None:
    rng = np.random.default_rng(21)
    h, w = 40, 50
    occupied = rng.random((h, w)) < 0.25
    cost = rng.uniform(1, 5, (h, w)) if weighted else None
    grid = Grid.from_occupancy(occupied, cost=cost)
    free = [(int(x), int(y)) for y, x in np.argwhere(~grid.blocked)]
    for trial in range(5):
        picks = rng.choice(len(free), size=9, replace=False)
        source, targets = free[picks[0]], [free[i] for i in picks[1:]]
        targets.append(targets[0])  # a repeated target is answered twice
        result = one_to_many(grid, source, targets, toward_source=toward_source)
        assert result.targets == tuple(targets)
        for target, cost_i, path in zip(targets, result.costs, result.paths, strict=True):
            a, b = (target, source) if toward_source else (source, target)
            try:
                ref = astar(grid, a, b).cost
            except NoPathError:
                assert math.isinf(cost_i), trial
                assert path is None
                continue
            assert cost_i == pytest.approx(ref, abs=1e-9), trial
            assert path is not None
            assert path.cells[0] == a
            assert path.cells[-1] == b
            assert path.cost == pytest.approx(ref, abs=1e-9)
        best = result.nearest()
        assert result.costs[best] == min(result.costs)


def test_one_to_many_errors() -> None:
    grid = Grid.from_ascii("..#..\n..#..\n..#..\n")
    with pytest.raises(ValueError, match="at least one target"):
        one_to_many(grid, (0, 0), [])
    with pytest.raises(OutOfGridError, match="target"):
        one_to_many(grid, (0, 0), [(1, 1), (9, 9)])
    with pytest.raises(BlockedCellError, match="source"):
        one_to_many(grid, (2, 0), [(1, 1)])
    result = one_to_many(grid, (0, 0), [(4, 0), (1, 2)])
    assert math.isinf(result.costs[0])
    assert result.paths[0] is None
    assert result.nearest() == 1
    with pytest.raises(NoPathError):
        one_to_many(grid, (0, 0), [(4, 0)]).nearest()
