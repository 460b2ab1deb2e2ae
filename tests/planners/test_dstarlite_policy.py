"""D* Lite's three ways to a new path after a change: reusing the last fresh search's
cost-to-goal (cells made dearer), repairing, or searching afresh. Each gives the optimum."""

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
    _dstarlite,
    astar,
    validate_cells,
)


def _cut_along_the_way(
    seed: int, *, weighted: bool, burn_only: bool = False, moves: Moves | None = None
) -> int:
    """A vehicle drives its path; cells on and beside the rest of it become dearer or burn
    (only burn: the grid stays uniform, and the reusing search is JPS). Returns how many new
    paths were checked."""
    rng = np.random.default_rng(seed)
    occupied = rng.random((40, 40)) < 0.15
    occupied[0, 0] = occupied[39, 39] = False
    cost = rng.choice([1.0, 1.0, 2.0, 3.0], size=(40, 40)) if weighted else np.ones((40, 40))
    d = DStarLite(Grid.from_occupancy(occupied, cost=cost), (0, 0), (39, 39), moves=moves)
    checked = 0
    for _step in range(10):
        if math.isinf(d.cost):
            break
        cells = d.path().cells
        if len(cells) < 6:
            break
        d.move_to(cells[2])
        changes: dict[tuple[int, int], float] = {}
        for i in rng.choice(range(3, len(cells) - 1), 3, replace=False):
            x, y = cells[int(i)]
            for cx, cy in ((x, y), (x + 1, y), (x, y - 1)):
                inside = 0 <= cx < 40 and 0 <= cy < 40
                if inside and not occupied[cy, cx] and (cx, cy) not in (d.start, d.goal):
                    burn = burn_only or rng.random() < 0.6
                    changes[(cx, cy)] = math.inf if burn else cost[cy, cx] + 2.0
        for (x, y), c in changes.items():
            occupied[y, x] = math.isinf(c)
            cost[y, x] = 1.0 if math.isinf(c) else c
        d.update_cells(changes)
        grid = Grid.from_occupancy(occupied, cost=cost)
        try:
            fresh = astar(grid, d.start, d.goal, moves=d.moves)
        except NoPathError:
            assert math.isinf(d.cost)
            with pytest.raises(NoPathError):
                d.path()
            break
        assert d.cost == pytest.approx(fresh.cost, abs=1e-9)
        path = d.path()
        assert path.cost == pytest.approx(fresh.cost, abs=1e-9)
        validate_cells(grid, path.cells, d.start, d.goal, d.moves, "dstarlite")
        checked += 1
    assert checked == 0 or d.reused > 0  # cells only made dearer: no D* Lite repair
    return checked


@pytest.mark.parametrize("weighted", [False, True])
def test_cells_made_dearer_reuse_the_fresh_search_and_stay_exact(weighted: bool) -> None:
    assert sum(_cut_along_the_way(seed, weighted=weighted) for seed in range(8)) > 30


@pytest.mark.parametrize("corner_cutting", [False, True])
def test_burning_cells_on_a_uniform_grid_reuse_by_jump_point_search_and_stay_exact(
    corner_cutting: bool,
) -> None:
    moves = Moves(corner_cutting=corner_cutting)
    checked = sum(
        _cut_along_the_way(seed, weighted=False, burn_only=True, moves=moves) for seed in range(8)
    )
    assert checked > 30


def test_cuts_anywhere_on_the_path_reuse_without_a_repair_or_a_new_search() -> None:
    grid = Grid.from_occupancy(np.zeros((30, 60), dtype=bool))
    d = DStarLite(grid, (0, 15), (59, 15))
    d.block([(2, 15)])  # next to the vehicle
    d.block([(57, 14), (57, 15), (57, 16)])  # beside the goal: D* Lite would search afresh
    cut = grid.with_blocked([(2, 15), (57, 14), (57, 15), (57, 16)])
    assert d.path().cost == pytest.approx(astar(cut, (0, 15), (59, 15)).cost)
    assert (d.fresh_searches, d.reused) == (1, 1)
    d.move_to((5, 15))
    assert d.cost == pytest.approx(astar(cut, (5, 15), (59, 15)).cost)
    assert (d.fresh_searches, d.reused) == (1, 2)


def test_a_reuse_expanding_more_than_the_fresh_search_makes_the_next_change_search_afresh() -> None:
    # An open field: the fresh search walks straight to the goal. A wall across it with one
    # gap at the far end leaves nearly every cell's old cost-to-goal far too low. (One cell
    # dearer in a corner: the reusing search is A*, which has to show it; JPS jumps it.)
    cost = np.ones((40, 40))
    cost[0, 0] = 2.0
    grid = Grid.from_occupancy(np.zeros((40, 40), dtype=bool), cost=cost)
    d = DStarLite(grid, (20, 0), (20, 39))
    wall = [(x, 30) for x in range(39)]
    d.block(wall)
    assert d.path().cost == pytest.approx(astar(grid.with_blocked(wall), (20, 0), (20, 39)).cost)
    assert (d.fresh_searches, d.reused) == (1, 1)
    d.block([(10, 10)])
    assert d.fresh_searches == 2
    cut = grid.with_blocked([*wall, (10, 10)])
    assert d.path().cost == pytest.approx(astar(cut, (20, 0), (20, 39)).cost)


def test_a_cell_made_cheaper_hands_everything_recorded_to_d_star_lite() -> None:
    grid = Grid.from_occupancy(np.zeros((30, 60), dtype=bool)).with_blocked([(30, 20)])
    d = DStarLite(grid, (0, 15), (59, 15))
    d.block([(20, 15), (40, 15)])  # recorded, not repaired
    d.update_cells({(30, 20): 1.0, (2, 15): math.inf})  # freed, and a cut beside the vehicle
    assert (d.fresh_searches, d.reused) == (1, 0)  # repaired: weight of (2, 15) about 0
    expected = astar(Grid.from_occupancy(np.zeros((30, 60), dtype=bool)).with_blocked(
        [(20, 15), (40, 15), (2, 15)]), (0, 15), (59, 15)).cost  # fmt: skip
    assert d.cost == pytest.approx(expected)
    d.block([(50, 15)])  # repaired since the fresh search: D* Lite's own rule from here
    assert d.reused == 0


@pytest.mark.parametrize("weight", [0.0, 1.5, float("inf")])
def test_repair_or_fresh_search_gives_the_fresh_optimum(
    weight: float, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(_dstarlite, "FRESH_SEARCH_WEIGHT", weight)
    rng = np.random.default_rng(11)
    occupied = rng.random((40, 40)) < 0.15
    occupied[0, 0] = occupied[39, 39] = False
    occupied[20, 20] = True
    d = DStarLite(Grid.from_occupancy(occupied), (0, 0), (39, 39))
    # A cell made cheaper leaves the fresh search's state: D* Lite repairs from there, until
    # its rule searches afresh.
    d.update_cells({(20, 20): 1.0})
    occupied[20, 20] = False
    for _step in range(8):
        cells = d.path().cells
        if len(cells) < 6:
            break
        d.move_to(cells[2])
        picks = [cells[int(i)] for i in rng.choice(range(3, len(cells) - 1), 3, replace=False)]
        for x, y in picks:
            occupied[y, x] = True
        d.block(picks)
        fresh = astar(Grid.from_occupancy(occupied), d.start, d.goal)
        assert d.cost == pytest.approx(fresh.cost, abs=1e-9)
        assert d.path().cost == pytest.approx(fresh.cost, abs=1e-9)
    if weight == 0.0:
        assert d.fresh_searches > 1  # a cut on the path searched afresh
        assert d.reused > 0  # and the next cuts reused that search
    if weight == float("inf"):
        assert d.fresh_searches == 1  # only the first search
        assert d.reused == 0


def test_cuts_beside_the_vehicle_are_repaired_and_cuts_by_the_goal_search_afresh() -> None:
    grid = Grid.from_occupancy(np.zeros((30, 60), dtype=bool))
    d = DStarLite(grid.with_blocked([(30, 0)]), (0, 15), (59, 15))
    d.update_cells({(30, 0): 1.0})  # cheaper: repaired, D* Lite's rule from here
    d.block([(2, 15)])  # next to the vehicle: weight about 0
    assert (d.fresh_searches, d.reused) == (1, 0)
    d.block([(57, 14), (57, 15), (57, 16)])  # beside the goal: weight about 3
    assert d.fresh_searches == 2
    assert d.cost == pytest.approx(
        astar(grid.with_blocked([(2, 15), (57, 14), (57, 15), (57, 16)]), (0, 15), (59, 15)).cost
    )


def test_a_burning_start_or_goal_costs_inf_and_path_names_it() -> None:
    grid = Grid.from_occupancy(np.zeros((20, 20), dtype=bool))
    for cell, role in (((0, 0), "start"), ((19, 19), "goal")):
        d = DStarLite(grid, (0, 0), (19, 19))
        d.block([cell])
        assert math.isinf(d.cost)
        with pytest.raises(BlockedCellError, match=role):
            d.path()
