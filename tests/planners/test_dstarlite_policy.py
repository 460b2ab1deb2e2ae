"""D* Lite's choice between repairing and searching afresh: either way the optimum."""

from __future__ import annotations

import numpy as np
import pytest

from planners import DStarLite, Grid, _dstarlite, astar


@pytest.mark.parametrize("weight", [0.0, 1.5, float("inf")])
def test_repair_or_fresh_search_gives_the_fresh_optimum(
    weight: float, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(_dstarlite, "FRESH_SEARCH_WEIGHT", weight)
    rng = np.random.default_rng(11)
    occupied = rng.random((40, 40)) < 0.15
    occupied[0, 0] = occupied[39, 39] = False
    d = DStarLite(Grid.from_occupancy(occupied), (0, 0), (39, 39))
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
        assert d.fresh_searches > 1  # every cut on the path searched afresh
    if weight == float("inf"):
        assert d.fresh_searches == 1  # only the first search


def test_cuts_beside_the_vehicle_are_repaired_and_cuts_by_the_goal_search_afresh() -> None:
    grid = Grid.from_occupancy(np.zeros((30, 60), dtype=bool))
    d = DStarLite(grid, (0, 15), (59, 15))
    d.block([(2, 15)])  # next to the vehicle: weight about 0
    assert d.fresh_searches == 1
    d.block([(57, 14), (57, 15), (57, 16)])  # beside the goal: weight about 3
    assert d.fresh_searches == 2
    assert d.cost == pytest.approx(
        astar(grid.with_blocked([(2, 15), (57, 14), (57, 15), (57, 16)]), (0, 15), (59, 15)).cost
    )
