"""Planners on the Moving AI maps: Fireline's default against the libraries a user could pick.

Also a harness for benchmarks like it: :func:`machine`, :func:`timed`, :func:`median`,
:func:`hardest_decile` (and ``fireline bench``'s :func:`write_section`, which replaces one
``## heading`` section of BENCHMARKS.md). Run as ``fireline bench planners [--maps DIR]
[--per-map N] [--write]`` or ``python benchmarks/planning.py ...``. Everything is measured
in this run, on the same queries for every planner; peers are the ``bench`` extra
(pyastar2d, tcod, pathfinding, networkx, scipy) and are skipped, with a note, when not
installed.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import importlib.metadata
import itertools
import math
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
import warnings
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path as FsPath
from typing import Any, TypeVar

import numpy as np

from gcs.cli._bench import write_section

REPO = FsPath(__file__).resolve().parents[1]
DEFAULT_MAPS = REPO / "tests" / "data" / "movingai"
SECTION = "Planners on the Moving AI maps"
T = TypeVar("T")
FAMILIES = {
    "street": ("Berlin", "Boston", "Paris", "Denver", "London", "NewYork", "Shanghai"),
    "dao": ("arena", "den", "brc", "hrt", "lak", "orz", "ost"),
    "maze": ("maze",),
    "random": ("random",),
    "room": ("room",),
}

# -- the harness ------------------------------------------------------------------------------


def machine() -> str:
    """One line naming the machine: cores, CPU model, Python and the numeric libraries."""
    model = "unknown CPU"
    try:
        for line in FsPath("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    versions = []
    for dist in ("numpy", "numba"):
        with contextlib.suppress(importlib.metadata.PackageNotFoundError):
            versions.append(f"{dist} {importlib.metadata.version(dist)}")
    return f"`nproc` {os.cpu_count()}, {model}, Python {platform.python_version()}, " + ", ".join(
        versions
    )


def timed(fn: Callable[[], T]) -> tuple[float, T]:
    """``(milliseconds, result)`` of one call, by ``time.perf_counter``."""
    t0 = time.perf_counter()
    out = fn()
    return (time.perf_counter() - t0) * 1e3, out


def median(values: Iterable[float]) -> float:
    v = list(values)
    return statistics.median(v) if v else math.nan


def hardest_decile(times: Sequence[float], difficulty: Sequence[float]) -> float:
    """The median time over the tenth of the queries with the largest ``difficulty``."""
    if not times:
        return math.nan
    order = sorted(range(len(times)), key=lambda i: difficulty[i])
    top = order[len(order) - max(1, len(order) // 10) :]
    return median(times[i] for i in top)


def table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    def cell(v: Any) -> str:
        if isinstance(v, float):
            if math.isnan(v):
                return "-"
            return f"{v:.3g}" if abs(v) < 1000 else f"{v:.0f}"
        return str(v)

    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(cell(v) for v in row) + " |" for row in rows]
    return "\n".join(out)


# -- queries ---------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True, kw_only=True)
class Query:
    map_name: str
    family: str
    start: tuple[int, int]
    goal: tuple[int, int]
    optimal: float


def family(map_name: str) -> str:
    for name, prefixes in FAMILIES.items():
        if any(p in map_name for p in prefixes):
            return name
    return "other"


def load_queries(maps: FsPath) -> dict[str, tuple[Any, list[Query]]]:
    from planners import read_map, read_scenarios

    out = {}
    for scen in sorted(maps.glob("*.map.scen")):
        grid = read_map(scen.with_suffix(""))
        name = scen.name.removesuffix(".map.scen")
        qs = [
            Query(
                map_name=name,
                family=family(name),
                start=s.start,
                goal=s.goal,
                optimal=s.optimal_length,
            )
            for s in read_scenarios(scen)
        ]
        out[name] = (grid, qs)
    return out


def spread(qs: Sequence[Query], n: int) -> list[Query]:
    """``n`` queries spread evenly over the file (so over every length bucket)."""
    if n >= len(qs):
        return list(qs)
    step = len(qs) / n
    return [qs[int(i * step)] for i in range(n)]


# -- peers: each returns a function (start, goal) -> list of (x, y) cells or None -------------


def octile_length(cells: Sequence[tuple[int, int]]) -> float:
    total = 0.0
    for (ax, ay), (bx, by) in itertools.pairwise(cells):
        total += math.sqrt(2.0) if ax != bx and ay != by else 1.0
    return total


def legal_no_cut(grid: Any, cells: Sequence[tuple[int, int]]) -> bool:
    from planners import Moves

    moves = Moves()
    return all(moves.allowed(grid, a, b) for a, b in itertools.pairwise(cells))


def peer_pyastar2d(grid: Any) -> Callable[[Any, Any], Any]:
    import pyastar2d

    weights = np.where(grid.blocked, np.inf, 1.0).astype(np.float32)

    def run(start: tuple[int, int], goal: tuple[int, int]) -> Any:
        p = pyastar2d.astar_path(weights, (start[1], start[0]), (goal[1], goal[0]),
                                 allow_diagonal=True)  # fmt: skip
        return None if p is None else [(int(c), int(r)) for r, c in p]

    return run


def peer_tcod(grid: Any) -> Callable[[Any, Any], Any]:
    import tcod

    cost = (~grid.blocked).T.astype(np.int8)  # tcod's first index is its x
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        astar = tcod.path.AStar(cost, diagonal=math.sqrt(2.0))

    def run(start: tuple[int, int], goal: tuple[int, int]) -> Any:
        p = astar.get_path(start[0], start[1], goal[0], goal[1])
        return [start, *[(int(x), int(y)) for x, y in p]] if p or start == goal else None

    return run


def peer_pathfinding(grid: Any) -> Callable[[Any, Any], Any]:
    from pathfinding.core.diagonal_movement import DiagonalMovement
    from pathfinding.core.grid import Grid as PFGrid
    from pathfinding.finder.a_star import AStarFinder

    pf = PFGrid(matrix=(~grid.blocked).astype(int).tolist())
    finder = AStarFinder(diagonal_movement=DiagonalMovement.only_when_no_obstacle)

    def run(start: tuple[int, int], goal: tuple[int, int]) -> Any:
        # The library writes its search onto the nodes: a grid must be cleaned between queries.
        pf.cleanup()
        path, _runs = finder.find_path(pf.node(*start), pf.node(*goal), pf)
        return [(n.x, n.y) for n in path] or None

    return run


def _edges(grid: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    h, w = grid.height, grid.width
    free = ~grid.blocked
    ys, xs = np.nonzero(free)
    rows, cols, vals = [], [], []
    for dx, dy in ((1, 0), (0, 1), (-1, 0), (0, -1), (1, 1), (-1, 1), (-1, -1), (1, -1)):
        nx, ny = xs + dx, ys + dy
        ok = (nx >= 0) & (nx < w) & (ny >= 0) & (ny < h)
        ok[ok] &= free[ny[ok], nx[ok]]
        if dx and dy:
            ok[ok] &= free[ys[ok], nx[ok]] & free[ny[ok], xs[ok]]
        rows.append(ys[ok] * w + xs[ok])
        cols.append(ny[ok] * w + nx[ok])
        vals.append(np.full(int(ok.sum()), math.sqrt(2.0) if dx and dy else 1.0))
    return np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)


def peer_scipy(grid: Any) -> Callable[[Any, Any], Any]:
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra

    r, c, v = _edges(grid)
    n = grid.width * grid.height
    graph = csr_matrix((v, (r, c)), shape=(n, n))
    w = grid.width

    def run(start: tuple[int, int], goal: tuple[int, int]) -> Any:
        s, t = start[1] * w + start[0], goal[1] * w + goal[0]
        dist, pred = dijkstra(graph, indices=s, return_predecessors=True)
        if not math.isfinite(dist[t]):
            return None
        cells = [t]
        while cells[-1] != s:
            cells.append(int(pred[cells[-1]]))
        return [(i % w, i // w) for i in reversed(cells)]

    return run


def peer_networkx(grid: Any) -> Callable[[Any, Any], Any]:
    import networkx as nx

    r, c, v = _edges(grid)
    g = nx.DiGraph()
    g.add_weighted_edges_from(zip(r.tolist(), c.tolist(), v.tolist(), strict=True))
    w: int = grid.width

    def h(a: int, b: int) -> float:
        dx, dy = abs(a % w - b % w), abs(a // w - b // w)
        return max(dx, dy) + (math.sqrt(2.0) - 1) * min(dx, dy)

    def run(start: tuple[int, int], goal: tuple[int, int]) -> Any:
        s, t = start[1] * w + start[0], goal[1] * w + goal[0]
        try:
            p = nx.astar_path(g, s, t, heuristic=h, weight="weight")
        except nx.NetworkXNoPath:
            return None
        return [(i % w, i // w) for i in p]

    return run


PEERS: dict[str, tuple[str, Callable[[Any], Callable[[Any, Any], Any]]]] = {
    "pyastar2d": ("pyastar2d", peer_pyastar2d),
    "tcod": ("tcod", peer_tcod),
    "scipy csgraph": ("scipy", peer_scipy),
    "networkx": ("networkx", peer_networkx),
    "python-pathfinding": ("pathfinding", peer_pathfinding),
}


@dataclass
class Runs:
    times: list[float] = field(default_factory=list)
    optimal: list[float] = field(default_factory=list)
    family: list[str] = field(default_factory=list)
    matches: int = 0
    expanded: list[int] = field(default_factory=list)


# -- the benchmark ---------------------------------------------------------------------------


def bench_queries(
    maps: FsPath, per_map: int, peer_per_map: dict[str, int], log: Callable[[str], None]
) -> str:
    from planners import plan

    data = load_queries(maps)
    fire_all = Runs()
    fire_sample: dict[tuple[str, int], float] = {}
    theta_ratio: dict[str, list[float]] = {}
    theta_times: list[float] = []
    peers: dict[str, Runs] = {name: Runs() for name in PEERS}
    fire_on_peer: dict[str, list[float]] = {name: [] for name in PEERS}
    missing: list[str] = []
    first_query: dict[str, float] = {}
    ran: set[str] = set()
    for name, (grid, qs) in data.items():
        # The first query of a grid builds its workspace and runs JPS: timed apart. The JPS+
        # table is built on the second (qs[0] again, inside the every-scenario times).
        ms, first = timed(partial(plan, grid, qs[0].start, qs[0].goal))
        first_query[name] = ms
        ran.add(first.planner)
        for i, q in enumerate(qs):
            ms, path = timed(partial(plan, grid, q.start, q.goal))
            fire_all.times.append(ms)
            fire_all.optimal.append(q.optimal)
            fire_all.family.append(q.family)
            fire_all.expanded.append(path.expanded)
            ran.add(path.planner)
            fire_all.matches += abs(path.cost - q.optimal) <= 1e-6
            fire_sample[(name, i)] = ms
        sample = spread(qs, per_map)
        index = {id(q): i for i, q in enumerate(qs)}
        for q in sample:
            ms, path = timed(partial(plan, grid, q.start, q.goal, planner="thetastar"))
            theta_times.append(ms)
            theta_ratio.setdefault(q.family, []).append(path.cost / q.optimal if q.optimal else 1)
        for peer, (module, factory) in PEERS.items():
            n = peer_per_map.get(peer, per_map)
            if n <= 0:
                continue
            try:
                __import__(module)
            except ImportError:
                if peer not in missing:
                    missing.append(peer)
                continue
            run = factory(grid)
            runs = peers[peer]
            for q in spread(sample, n):
                ms, cells = timed(partial(run, q.start, q.goal))
                runs.times.append(ms)
                runs.optimal.append(q.optimal)
                runs.family.append(q.family)
                if cells is not None and cells[0] == q.start and cells[-1] == q.goal:
                    ok = legal_no_cut(grid, cells) and abs(octile_length(cells) - q.optimal) <= 1e-6
                    runs.matches += ok
                fire_on_peer[peer].append(fire_sample[(name, index[id(q)])])
            del run
            gc.collect()
        log(f"  {name}: {len(qs)} queries")

    fams = sorted(set(fire_all.family))
    rows = []
    for fam in [*fams, "all"]:
        idx = [i for i, f in enumerate(fire_all.family) if fam in ("all", f)]
        t = [fire_all.times[i] for i in idx]
        rows.append((
            fam, len(idx), median(t), hardest_decile(t, [fire_all.optimal[i] for i in idx]),
            median(fire_all.expanded[i] for i in idx),
        ))  # fmt: skip
    exact_line = (
        f"Fireline's default (`plan()` with no options: `auto`, which ran "
        f"{', '.join(sorted(ran))}: JPS on each map's first query, JPS+ from its second) "
        f"matched the `.scen` optimum within 1e-6 on "
        f"**{fire_all.matches} of {len(fire_all.times)}** scenarios. The first query on each "
        f"map, which builds the grid's search arrays and runs plain JPS, is timed apart (the "
        f"second builds the JPS+ jump table and is counted with the rest): "
        f"median {median(first_query.values()):.1f} ms, max {max(first_query.values()):.1f} ms "
        f"(the kernels were already loaded)."
    )
    t1 = table(
        ["family", "queries", "median ms", "hardest-decile ms", "median expanded"],
        rows,
    )
    peer_rows = []
    for peer, runs in peers.items():
        if not runs.times:
            continue
        f = fire_on_peer[peer]
        pm, fm = median(runs.times), median(f)
        ph, fh = hardest_decile(runs.times, runs.optimal), hardest_decile(f, runs.optimal)
        peer_rows.append((
            peer, len(runs.times), pm, ph, f"{runs.matches} / {len(runs.times)}", fm, fh,
            fm / pm, fh / ph, pm / fm,
        ))  # fmt: skip
    t2 = table(
        ["peer", "queries", "peer median ms", "peer hardest-decile ms", "paths = optimum",
         "Fireline median ms", "Fireline hardest-decile ms", "Fireline / peer (median)",
         "Fireline / peer (hardest decile)", "peer / Fireline (speed-up)"],
        peer_rows,
    )  # fmt: skip
    fam_rows = []
    for fam in fams:
        row: list[Any] = [fam]
        for peer, runs in peers.items():
            if not runs.times:
                continue
            idx = [i for i, f in enumerate(runs.family) if f == fam]
            pm = median(runs.times[i] for i in idx)
            fm = median(fire_on_peer[peer][i] for i in idx)
            row.append(fm / pm if idx else math.nan)
        fam_rows.append(row)
    t3 = table(["family", *[p for p, r in peers.items() if r.times]], fam_rows)
    theta = table(
        ["family", "queries", "median length / octile optimum", "min", "max"],
        [(fam, len(v), median(v), min(v), max(v)) for fam, v in sorted(theta_ratio.items())],
    )
    notes = ""
    if missing:
        notes = f"\nNot installed, so not measured: {', '.join(missing)}.\n"
    return (
        f"{exact_line}\n\nFireline's default, every scenario, per family (hardest decile: the "
        f"tenth of the queries with the longest optimal path):\n\n{t1}\n\n"
        f"Peers on the same queries in the same run ({per_map} scenarios per map spread over "
        f"every bucket, fewer for the slowest peers; the Fireline columns are its times on "
        f'exactly those queries). A path "= optimum" is legal under the no-corner-cutting '
        f"rule and has the `.scen` length within 1e-6.\n\n{t2}\n\n"
        f"Fireline / peer median time per family (below 1: Fireline is faster):\n\n{t3}\n{notes}\n"
        f'Any-angle (`planner="thetastar"`, {len(theta_times)} queries, median '
        f"{median(theta_times):.3g} ms): path length against the 8-connected optimum.\n\n"
        f"{theta}\n"
    )


def bench_replanning(maps: FsPath, trials: int, log: Callable[[str], None]) -> str:
    from planners import DStarLite, Grid, Path, plan, read_scenarios

    def _replan(d: DStarLite, picks: list[tuple[int, int]]) -> Path:
        d.block(picks)
        return d.path()

    def _fresh_dstarlite(grid: Grid, start: tuple[int, int], goal: tuple[int, int]) -> Path:
        return DStarLite(grid, start, goal).path()

    name = "random512-10-0"
    grid = Grid.from_file(str(maps / f"{name}.map"))
    scen = [s for s in read_scenarios(maps / f"{name}.map.scen") if s.optimal_length > 300]
    rng = np.random.default_rng(7)
    rows = []
    # Where the cut is matters to D* Lite's own repair, whose search is rooted at the goal: a
    # cell the vehicle sees ahead of it (within 30 cells) is its use case; anywhere on the path
    # is not. A run is k cells in a row of the path (a fire front across it), at a random
    # place; the others are k cells drawn apart. "Again" cuts a second time after the vehicle
    # drove 20 cells on the new path, so the second replan reuses a search two changes old.
    cases = (("within 30 cells ahead", 30, 1, False), ("a run anywhere on the path", None, 1, True),
             ("anywhere on the path", None, 1, False),
             ("anywhere, again after 20 cells", None, 2, False))  # fmt: skip
    for where, reach, rounds, run in cases:
        for k in (1, 5, 20):
            replan, fresh_d, fresh_auto, expanded = [], [], [], []
            for _trial in range(trials):
                s = scen[int(rng.integers(len(scen)))]
                d = DStarLite(grid, s.start, s.goal)
                changed = grid
                for r in range(rounds):
                    if r:
                        d.move_to(d.path().cells[20])
                    cells = d.path().cells[1:-1]
                    pool = cells[:reach] if reach else cells
                    if run:
                        first = int(rng.integers(len(pool) - k + 1))
                        picks = list(pool[first : first + k])
                    else:
                        drawn = rng.choice(len(pool), size=k, replace=False)
                        picks = [pool[int(i)] for i in drawn]
                    changed = changed.with_blocked(picks)
                    before = d.expanded
                    ms, _ = timed(partial(_replan, d, picks))
                replan.append(ms)
                expanded.append(d.expanded - before)
                ms, _ = timed(partial(_fresh_dstarlite, changed, d.start, d.goal))
                fresh_d.append(ms)
                # What a fresh plan() on a new grid costs: its search arrays and plain JPS (auto
                # builds a grid's JPS+ table only when it is queried again).
                ms, fresh = timed(partial(plan, changed, d.start, d.goal))
                fresh_auto.append(ms)
                assert abs(d.cost - fresh.cost) < 1e-6, "D* Lite drifted from a fresh plan"
            rows.append((
                where, k, trials, median(replan), median(expanded), median(fresh_d),
                median(fresh_d) / median(replan), median(fresh_auto),
                median(fresh_auto) / median(replan),
            ))  # fmt: skip
            log(f"  replanning {where} k={k}")
    return (
        f"D* Lite on `{name}` (512 x 512): k random cells of the current path blocked, then "
        f"`block()` + `path()` (cells made dearer after a fresh search: the search from the "
        f"vehicle that reuses its cost-to-goal), against a new search on the changed grid; "
        f"{trials} trials each (queries with optimal length > 300; every replanned cost is "
        f"checked against a fresh plan).\n\n"
        + table(
            [
                "cells blocked",
                "k",
                "trials",
                "D* Lite replan ms",
                "expanded (jump points here)",
                "fresh D* Lite ms",
                "speed-up",
                "fresh plan() ms (auto on the new grid: JPS)",
                "speed-up vs plan()",
            ],
            rows,
        )
        + "\n"
    )


def _big_grid(rng: np.random.Generator, n: int) -> Any:
    from planners import Grid

    occupied = rng.random((n, n)) < 0.2
    occupied[0, 0] = occupied[n - 1, n - 1] = False
    return Grid.from_occupancy(occupied)


def bench_scale(log: Callable[[str], None]) -> str:
    from planners import Grid, one_to_many, plan

    rng = np.random.default_rng(2026)
    n = 4096
    big = _big_grid(rng, n)
    gc.collect()
    tracemalloc.start()
    ms, path = timed(lambda: plan(big, (0, 0), (n - 1, n - 1)))
    _cur, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    ms2, _ = timed(lambda: plan(big, (0, 0), (n - 1, n - 1)))
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    log("  4096^2 done")
    big = None  # free the 4096^2 grid before the next test
    gc.collect()

    m = 1000
    occ = rng.random((m, m)) < 0.2
    g2 = Grid.from_occupancy(occ)
    free = np.argwhere(~occ)
    times, cold = [], math.nan
    for trial in range(11):
        picks = rng.choice(len(free), size=9, replace=False)
        fire = (int(free[picks[0]][1]), int(free[picks[0]][0]))
        vehicles = [(int(free[i][1]), int(free[i][0])) for i in picks[1:]]
        t, _r = timed(partial(one_to_many, g2, fire, vehicles))
        if trial == 0:
            cold = t
        else:
            times.append(t)
    wt = g2.with_cost(rng.uniform(1, 3, (m, m)))
    one_to_many(wt, fire, vehicles, toward_source=True)
    wtimes = [
        timed(lambda: one_to_many(wt, fire, vehicles, toward_source=True))[0] for _ in range(5)
    ]
    log("  one-to-many done")
    return (
        f"- 4096 x 4096, random 20 % obstacles (seed 2026), (0, 0) to (4095, 4095) with "
        f"`plan()`: **{ms:.0f} ms** on a new grid (building its search arrays included), "
        f"{ms2:.0f} ms again on the same grid; cost {path.cost:.1f}, {path.expanded} jump "
        f"points expanded. Peak memory traced during the first call **{peak / 2**20:.0f} MiB** "
        f"(process peak RSS {rss:.0f} MiB, the 16.8 M-cell grid and its copies included).\n"
        f"- 1000 x 1000, random 20 % obstacles: `one_to_many` from a fire to 8 vehicles "
        f"(random cells, 10 draws): median **{median(times):.1f} ms** (max {max(times):.1f}); "
        f"the first query on the grid {cold:.1f} ms (workspace built). On a weighted copy "
        f"(costs 1-3, compiled A* toward the vehicles, `toward_source=True`): median "
        f"{median(wtimes):.1f} ms.\n"
    )


_COLD = """
import time, sys
t0 = time.perf_counter()
from planners import Grid, plan
import numpy as np
t1 = time.perf_counter()
g = Grid.from_occupancy(np.zeros((64, 64), dtype=bool))
c1 = time.process_time()
plan(g, (0, 0), (63, 40))
c2 = time.process_time()
t2 = time.perf_counter()
plan(g, (0, 0), (63, 40))  # the grid's second query: auto takes JPS+ (its table and kernel)
t3 = time.perf_counter()
names = sys.argv[1:]
for name in names:
    plan(g, (0, 0), (63, 40), planner=name)
t4 = time.perf_counter()
print((t1 - t0) * 1e3, (t2 - t1) * 1e3, (c2 - c1) * 1e3, (t3 - t2) * 1e3, (t4 - t3) * 1e3)
"""


COLD_HEADER = (
    "process", "load", "import ms", "first plan() ms", "first plan() CPU ms",
    "second plan() ms (JPS+)", "other planners' first calls ms",
)  # fmt: skip


def bench_cold(log: Callable[[str], None], repeats: int = 3) -> str:
    rows = []
    others = ["jps", "astar-numba", "thetastar", "dstarlite"]
    # Each empty-cache process has a cache directory of its own; the cached process reuses
    # the last one. On a shared machine one run says little, so the first is repeated.
    with contextlib.ExitStack() as stack:
        for i in range(repeats + 1):
            if i < repeats:
                cache = stack.enter_context(tempfile.TemporaryDirectory())
                label = f"empty cache (compiles), run {i + 1}"
            else:
                label = "second process (cached)"
            env = {**os.environ, "NUMBA_CACHE_DIR": cache, "PYTHONPATH": str(REPO)}
            load = os.getloadavg()[0]
            out = subprocess.run(
                [sys.executable, "-c", _COLD, *others], env=env, capture_output=True, text=True,
                check=True,
            )  # fmt: skip
            imp, first, cpu, second, rest = (float(v) for v in out.stdout.split())
            rows.append((label, f"{load:.1f}", imp, first, cpu, second, rest))
    log("  cold start done")
    return (
        "Cold start, each in a fresh process with its own numba cache directory: import, the "
        "first `plan()` (the default: plain JPS on a grid's first query; wall and process CPU "
        "time), the grid's second `plan()` (JPS+: its jump table and kernel), then the first "
        "call of each other compiled planner "
        f"({', '.join(others)}). Load is the 1-minute load average as the process started.\n\n"
        + table(COLD_HEADER, rows)
        + "\n"
    )


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--maps", type=FsPath, default=DEFAULT_MAPS,
                   help="a directory of Moving AI .map + .map.scen files")  # fmt: skip
    p.add_argument("--per-map", type=int, default=60, help="peer queries per map")
    p.add_argument("--slow-per-map", type=int, default=8,
                   help="queries per map for networkx and python-pathfinding")  # fmt: skip
    p.add_argument("--trials", type=int, default=15, help="D* Lite trials per k")
    p.add_argument("--skip", action="append", default=[],
                   choices=("queries", "replanning", "scale", "cold"))  # fmt: skip
    p.add_argument(
        "--write",
        type=FsPath,
        nargs="?",
        const=REPO / "BENCHMARKS.md",
        help="replace this section of BENCHMARKS.md (default path: the repo's)",
    )


def main(args: argparse.Namespace) -> int:
    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    if not any(args.maps.glob("*.map.scen")):
        print(f"no .map.scen files in {args.maps}", file=sys.stderr)
        return 1
    parts = [f"Machine: {machine()}.\n", f"Maps: `{args.maps}`.\n"]
    if "queries" not in args.skip:
        log("queries")
        slow = {"networkx": args.slow_per_map, "python-pathfinding": args.slow_per_map}
        parts.append(bench_queries(args.maps, args.per_map, slow, log))
    if "replanning" not in args.skip:
        log("replanning")
        parts.append(bench_replanning(args.maps, args.trials, log))
    if "scale" not in args.skip:
        log("scale")
        parts.append(bench_scale(log))
    if "cold" not in args.skip:
        log("cold start")
        parts.append(bench_cold(log))
    command = (
        f"fireline bench planners --maps {args.maps} --per-map {args.per_map} "
        f"--slow-per-map {args.slow_per_map} --trials {args.trials}"
        + "".join(f" --skip {s}" for s in args.skip)
        + " --write"
    )
    parts.append(
        f"Reproduce: `{command}` (times vary run to run on a shared machine; compare the ratios).\n"
    )
    body = "\n".join(parts)
    print(body)
    if args.write:
        write_section(args.write, SECTION, body)
        log(f"wrote the '{SECTION}' section of {args.write}")
    return 0


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_arguments(parser)
    sys.exit(main(parser.parse_args()))
