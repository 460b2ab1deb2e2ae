"""D* Lite: after every change of a random sequence, the same optimum as a fresh A*."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planners import (
    BlockedCellError,
    DStarLite,
    Grid,
    Moves,
    NoPathError,
    OutOfGridError,
    astar,
    validate_cells,
)


def _grid_now(occupied: np.ndarray, cost: np.ndarray) -> Grid:
    return Grid.from_occupancy(occupied | np.isinf(cost), cost=np.where(np.isinf(cost), 1, cost))


@pytest.mark.parametrize(
    ("corner_cutting", "metric", "connectivity"),
    [(False, "octile", 8), (True, "octile", 8), (False, "hops", 8), (False, "octile", 4)],
)
def test_random_change_sequences_match_fresh_astar(corner_cutting, metric, connectivity) -> None:
    moves = Moves(corner_cutting=corner_cutting, connectivity=connectivity)
    checked = 0
    for seed in range(12):
        rng = np.random.default_rng(seed)
        h, w = (int(v) for v in rng.integers(8, 30, size=2))
        occupied = rng.random((h, w)) < rng.uniform(0.0, 0.3)
        cost = rng.choice([1.0, 1.0, 2.0, 3.5], size=(h, w))
        start, goal = (0, 0), (w - 1, h - 1)
        occupied[0, 0] = occupied[h - 1, w - 1] = False
        d = DStarLite(_grid_now(occupied, cost), start, goal, moves=moves, metric=metric)
        for _step in range(8):
            grid = _grid_now(occupied, cost)
            try:
                expected = astar(grid, start, goal, moves=moves, metric=metric)
            except NoPathError:
                assert math.isinf(d.cost)
                with pytest.raises(NoPathError):
                    d.path()
            else:
                path = d.path()
                assert path.cost == pytest.approx(expected.cost, abs=1e-9), (seed, _step)
                assert d.cost == pytest.approx(expected.cost, abs=1e-9)
                validate_cells(grid, path.cells, start, goal, moves, "dstarlite")
                checked += 1
                # The vehicle drives a few cells along its path before the world changes.
                start = path.cells[min(len(path.cells) - 1, int(rng.integers(0, 4)))]
                if start != goal:
                    d.move_to(start)
            changes = {}
            for _ in range(int(rng.integers(1, 12))):
                x, y = int(rng.integers(0, w)), int(rng.integers(0, h))
                if (x, y) in (start, goal):
                    continue
                new = float(rng.choice([math.inf, math.inf, 1.0, 2.5]))
                changes[(x, y)] = new
                cost[y, x] = new
                occupied[y, x] = False
            d.update_cells(changes)
            if start == goal:
                break
    assert checked > 40


def test_blocking_the_path_reroutes_and_unblocking_restores() -> None:
    grid = Grid.from_occupancy(np.zeros((9, 9), dtype=bool))
    d = DStarLite(grid, (0, 4), (8, 4))
    first = d.path()
    assert first.cost == pytest.approx(8.0)
    wall = [(4, y) for y in range(0, 8)]
    d.block(wall)
    detour = d.path()
    assert all(c not in wall for c in detour.cells)
    assert detour.cost == pytest.approx(astar(grid.with_blocked(wall), (0, 4), (8, 4)).cost)
    d.update_cells(dict.fromkeys(wall, 1.0))
    assert d.path().cost == pytest.approx(8.0)


def test_bad_input_is_refused() -> None:
    grid = Grid.from_occupancy(np.zeros((4, 4), dtype=bool))
    d = DStarLite(grid, (0, 0), (3, 3))
    with pytest.raises(OutOfGridError):
        d.update_cells({(9, 9): math.inf})
    with pytest.raises(ValueError, match=">= 1"):
        d.update_cells({(1, 1): 0.5})
    with pytest.raises(OutOfGridError):
        d.move_to((-1, 0))
    d.block([(3, 3)])
    with pytest.raises(BlockedCellError, match="goal"):
        d.path()
    d.update_cells({(3, 3): 1.0})
    d.block([(2, 2), (2, 3), (3, 2)])
    with pytest.raises(NoPathError):
        d.path()
    with pytest.raises(BlockedCellError):
        DStarLite(grid.with_blocked([(0, 0)]), (0, 0), (3, 3))
