"""JPS and JPS+ return the same path, so auto may switch between them per grid.

auto scans with JPS on a grid's first query and builds the JPS+ table from its second on; a
caller must not see a different path for the same query because of what was asked before.
"""

from __future__ import annotations

from pathlib import Path as FsPath

import numpy as np
import pytest

from planners import Grid, NoPathError, auto, jps, jps_plus, read_map, read_scenarios
from planners._fast import workspace

DATA = FsPath(__file__).resolve().parents[1] / "data" / "movingai"


@pytest.mark.parametrize("name", sorted(p.name for p in DATA.glob("*.map")))
def test_jps_and_jps_plus_expand_alike_on_the_moving_ai_maps(name: str) -> None:
    grid = read_map(DATA / name)
    scenarios = read_scenarios(DATA / f"{name}.scen")
    for s in scenarios[:: max(1, len(scenarios) // 25)]:
        a = jps(grid, s.start, s.goal)
        b = jps_plus(grid, s.start, s.goal)
        assert a.cells == b.cells, (name, s.start, s.goal)
        assert a.expanded == b.expanded
        assert abs(a.cost - s.optimal_length) <= 1e-6


def test_jps_and_jps_plus_agree_on_seeded_random_grids() -> None:
    rng = np.random.default_rng(4)
    compared = 0
    for _ in range(150):
        w, h = (int(v) for v in rng.integers(2, 40, 2))
        occupied = rng.random((h, w)) < rng.uniform(0.0, 0.45)
        free = np.argwhere(~occupied)
        if len(free) < 2:
            continue
        grid = Grid.from_occupancy(occupied)
        i, j = rng.choice(len(free), 2, replace=False)
        start = (int(free[i][1]), int(free[i][0]))
        goal = (int(free[j][1]), int(free[j][0]))
        try:
            a = jps(grid, start, goal)
        except NoPathError:
            with pytest.raises(NoPathError):
                jps_plus(grid, start, goal)
            continue
        b = jps_plus(grid, start, goal)
        assert a.cells == b.cells and a.expanded == b.expanded
        compared += 1
    assert compared > 80


def test_auto_builds_no_jump_table_for_a_grid_queried_once() -> None:
    grid = read_map(DATA / "den312d.map")
    s = read_scenarios(DATA / "den312d.map.scen")[-1]
    first = auto(grid, s.start, s.goal)
    assert first.planner == "auto:jps"
    assert workspace(grid).jump_table is None
    again = auto(grid, s.start, s.goal)
    assert again.planner == "auto:jps+"
    assert workspace(grid).jump_table is not None
    assert again.cells == first.cells
