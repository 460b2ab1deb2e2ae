"""Every optimal planner against an independent optimum: scipy's csgraph and the .scen files.

Seeded random grids (0-45 % obstacles, both corner rules, both metrics, 4- and 8-connected,
traversal costs where the planner takes them) are solved by scipy.sparse.csgraph's Dijkstra on
the explicit move graph; the Moving AI scenarios carry their own optimal lengths. A planner
that cannot run on a case must say so with UnsupportedGridError, and only where its rule says.
"""

from __future__ import annotations

import functools
import math
from pathlib import Path as FsPath

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra as csgraph_dijkstra

from planners import (
    PLANNERS,
    Grid,
    Moves,
    NoPathError,
    UnsupportedGridError,
    plan,
    read_map,
    read_scenarios,
    validate_cells,
)

OPTIMAL = sorted(name for name, spec in PLANNERS.items() if spec.optimal)
# Scenarios per map in the unit tests (spread over every bucket); the benchmark runs them all.
# Compiled planners take a few hundred queries in seconds; D* Lite builds its search state per
# query, and pure-Python planners get the first (short) scenarios of each map.
PER_MAP = {"auto": 40, "astar-numba": 40, "jps": 40, "jps+": 40, "dstarlite": 12}
# What each of these refuses; any other optimal planner must run every case.
REFUSES = {
    "jps": lambda grid, moves, metric: (
        not grid.uniform or moves.connectivity != 8 or metric != "octile"
    ),
    "jps+": lambda grid, moves, metric: (
        not grid.uniform or moves.connectivity != 8 or metric != "octile" or moves.corner_cutting
    ),
}
MOVINGAI = FsPath(__file__).parents[1] / "data" / "movingai"
OFFSETS = ((1, 0), (0, 1), (-1, 0), (0, -1), (1, 1), (-1, 1), (-1, -1), (1, -1))


def edge_graph(grid: Grid, moves: Moves, metric: str) -> csr_matrix:
    """The move graph of ``grid``: node ``y * width + x``, weight = the move's cost."""
    h, w = grid.height, grid.width
    free = ~grid.blocked
    cost = np.ones((h, w)) if grid.cost is None or metric == "hops" else grid.cost
    rows, cols, vals = [], [], []
    ys, xs = np.nonzero(free)
    for dx, dy in OFFSETS[: moves.connectivity]:
        nx, ny = xs + dx, ys + dy
        ok = (nx >= 0) & (nx < w) & (ny >= 0) & (ny < h)
        ok[ok] &= free[ny[ok], nx[ok]]
        if dx and dy and not moves.corner_cutting:
            ok[ok] &= free[ys[ok], nx[ok]] & free[ny[ok], xs[ok]]
        base = 1.0 if (metric == "hops" or not (dx and dy)) else math.sqrt(2.0)
        rows.append(ys[ok] * w + xs[ok])
        cols.append(ny[ok] * w + nx[ok])
        vals.append(base * cost[ny[ok], nx[ok]])
    r, c, v = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
    return csr_matrix((v, (r, c)), shape=(h * w, h * w))


def random_case(seed: int) -> tuple[Grid, tuple[int, int], tuple[int, int], Moves, str]:
    """A seeded random grid, two free cells, a move rule and a metric."""
    rng = np.random.default_rng(seed)
    w, h = (int(v) for v in rng.integers(4, 34, size=2))
    occupied = rng.random((h, w)) < rng.uniform(0.0, 0.45)
    weighted = seed % 3 == 0
    cost = rng.choice([1.0, 1.0, 1.5, 2.0, 5.0], size=(h, w)) if weighted else None
    occupied[0, 0] = occupied[h - 1, w - 1] = False
    free = np.argwhere(~occupied)
    a, b = rng.choice(len(free), size=2)
    moves = Moves(connectivity=8 if seed % 5 else 4, corner_cutting=bool(seed % 2))
    metric = "hops" if seed % 7 == 3 else "octile"
    start, goal = (int(free[a][1]), int(free[a][0])), (int(free[b][1]), int(free[b][0]))
    return Grid.from_occupancy(occupied, cost=cost), start, goal, moves, metric


@functools.cache
def reference(seed: int) -> float:
    grid, start, goal, moves, metric = random_case(seed)
    d = csgraph_dijkstra(
        edge_graph(grid, moves, metric), directed=True, indices=start[1] * grid.width + start[0]
    )
    return float(d[goal[1] * grid.width + goal[0]])


SEEDS = range(150)


@pytest.mark.parametrize("planner", OPTIMAL)
def test_random_grids_match_csgraph(planner: str) -> None:
    ran = 0
    for seed in SEEDS:
        grid, start, goal, moves, metric = random_case(seed)
        kwargs = dict(
            planner=planner,
            metric=metric,
            corner_cutting=moves.corner_cutting,
            connectivity=moves.connectivity,
        )
        refuses = REFUSES.get(planner, lambda *_: False)(grid, moves, metric)
        if refuses:
            with pytest.raises(UnsupportedGridError):
                plan(grid, start, goal, **kwargs)
            continue
        expected = reference(seed)
        if math.isinf(expected):
            with pytest.raises(NoPathError):
                plan(grid, start, goal, **kwargs)
            continue
        path = plan(grid, start, goal, **kwargs)
        assert path.cost == pytest.approx(expected, abs=1e-9), (seed, planner)
        validate_cells(grid, path.cells, start, goal, moves, planner)
        ran += 1
    assert ran >= 25, f"{planner} solved only {ran} cases"


def _scenario_subset(per_map: int, short: bool) -> list[tuple[str, int]]:
    out = []
    for scen in sorted(MOVINGAI.glob("*.scen")):
        n = len(read_scenarios(scen))
        picks = range(per_map) if short else range(0, n, max(1, n // per_map))
        out.extend((scen.name, i) for i in picks)
    return out


@functools.cache
def _load(scen_name: str) -> tuple[Grid, list]:
    scen = MOVINGAI / scen_name
    return read_map(scen.with_suffix("")), read_scenarios(scen)


@pytest.mark.parametrize("planner", OPTIMAL)
def test_movingai_scenarios_reproduce_the_optimum(planner: str) -> None:
    per_map = PER_MAP.get(planner)
    picks = _scenario_subset(per_map, short=False) if per_map else _scenario_subset(4, short=True)
    for scen_name, i in picks:
        grid, scenarios = _load(scen_name)
        s = scenarios[i]
        path = plan(grid, s.start, s.goal, planner=planner)
        assert abs(path.cost - s.optimal_length) <= 1e-6, (scen_name, i, path.cost)
    assert len(picks) >= 8 * (per_map or 4)


def test_the_default_is_auto_and_exact() -> None:
    grid, scenarios = _load("den312d.map.scen")
    ran = []
    for s in scenarios[::10]:
        path = plan(grid, s.start, s.goal)
        ran.append(path.planner)
        assert abs(path.cost - s.optimal_length) <= 1e-6
    # JPS on the grid's first query at most, JPS+ once the grid is queried again.
    assert set(ran[:1]) <= {"auto:jps", "auto:jps+"} and set(ran[1:]) == {"auto:jps+"}
    weighted = grid.with_cost(np.where(grid.blocked, 1.0, 2.0))
    s = scenarios[-1]
    path = plan(weighted, s.start, s.goal)
    assert path.planner == "auto:astar"
    assert path.cost == pytest.approx(2 * s.optimal_length)
