"""Every thesis planner, on seeded random grids: a valid path or a typed planning error."""

from __future__ import annotations

import numpy as np
import pytest

from planners import (
    PLANNERS,
    Grid,
    NoPathError,
    PlannerFailedError,
    PlanningError,
    astar,
    plan,
    validate_cells,
)
from planners._moves import Moves

THESIS = ("trigonometry", "direction", "neural", "genetic", "line", "aco")
KINDS = {
    "obstacle",
    "collision",
    "left-grid",
    "jump",
    "move-rule",
    "loop",
    "dead-end",
    "assumption",
    "no-convergence",
}


def test_all_six_are_registered_as_heuristic() -> None:
    for name in THESIS:
        assert PLANNERS[name].optimal is False


def random_grid(rng: np.random.Generator, n: int, density: float) -> Grid:
    return Grid.from_occupancy(rng.random((n, n)) < density)


@pytest.mark.parametrize("name", THESIS)
@pytest.mark.parametrize("corner_cutting", [True, False])
def test_valid_path_or_planning_error(name: str, corner_cutting: bool) -> None:
    rng = np.random.default_rng(1234)
    moves = Moves(corner_cutting=corner_cutting)
    outcomes = {"path": 0, "error": 0}
    failures: list[tuple[str, str]] = []
    for trial in range(60):
        n = int(rng.choice([5, 10, 20]))
        grid = random_grid(rng, n, float(rng.choice([0.0, 0.1, 0.25])))
        free = np.argwhere(~grid.blocked)
        if len(free) < 2:
            continue
        (sy, sx), (gy, gx) = free[rng.choice(len(free), size=2, replace=False)]
        start, goal = (int(sx), int(sy)), (int(gx), int(gy))
        if trial % 3 == 0:  # the chapters' own actors: cell 1 (ch. 6) and the origin (ch. 7-9)
            start = (0, n - 1) if name == "neural" else (0, 0)
            occupied = grid.occupied.copy()
            occupied[start[1], start[0]] = False
            grid = Grid.from_occupancy(occupied)
        try:
            p = plan(grid, start, goal, planner=name, seed=trial, corner_cutting=corner_cutting)
        except PlannerFailedError as exc:
            failures.append((exc.planner, exc.kind))
            outcomes["error"] += 1
            continue
        except NoPathError:
            with pytest.raises(NoPathError):
                astar(grid, start, goal, moves=moves)
            outcomes["error"] += 1
            continue
        validate_cells(grid, p.cells, start, goal, moves, name)
        assert p.hops >= astar(grid, start, goal, moves=moves, metric="hops").hops
        outcomes["path"] += 1
    assert all(planner == name and kind in KINDS for planner, kind in failures)
    # Each planner both succeeds and fails on this set: neither count is vacuous.
    assert outcomes["path"] > 0
    assert outcomes["error"] > 0


@pytest.mark.parametrize("name", THESIS)
def test_walled_in_actor_never_gets_a_path(name: str) -> None:
    grid = Grid.from_occupancy(np.zeros((5, 5), dtype=bool))
    for start in ((2, 2), (0, 4), (0, 0)):
        walls = [
            (start[0] + dx, start[1] + dy)
            for dx in (-1, 0, 1)
            for dy in (-1, 0, 1)
            if (dx, dy) != (0, 0)
        ]
        with pytest.raises(PlanningError):
            plan(grid.with_blocked(walls), start, (4, 4), planner=name)


@pytest.mark.parametrize("name", THESIS)
def test_endpoints_are_checked_first(name: str) -> None:
    from planners import BlockedCellError, OutOfGridError

    grid = Grid.from_occupancy(np.zeros((5, 5), dtype=bool)).with_blocked([(4, 4)])
    with pytest.raises(OutOfGridError):
        plan(grid, (0, 0), (7, 7), planner=name)
    with pytest.raises(BlockedCellError):
        plan(grid, (0, 0), (4, 4), planner=name)
