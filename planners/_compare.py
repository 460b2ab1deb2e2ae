"""Every planner side by side on one scenario set: the thesis's protocol, or any map and scenarios.

The default scenario set follows the thesis's testing protocol (ch. 3.2, pp. 46-47): 5 x 5,
10 x 10 and 20 x 20 grids run 50, 75 and 100 times "without replication of the input"; the
ending point within the grid, "generating and varying the number of obstacles along the path",
and "generating obstacles around the robot so that it cannot find a path"; goals "in all the
quadrant regions, horizontal lines and vertical lines" (5.4, 6.5, 8.4, 9.5). The actor stands
where the chapters put it, in turn: the domain centre (ch. 4-5), the top-left cell 1 (ch. 6) and
the bottom-left origin (ch. 7-9), so that each planner meets the queries its own chapter
assumes and the others. Ch. 10's two obstacle sequences (Tables 10.4.1 and 10.4.2) are two
more groups.

Each query runs every planner through :func:`plan`; the reference optimum is A*'s, in hops (the
thesis's path cost) and in octile cells. Optimal planners are run once per metric, since the
path that minimises one need not minimise the other; the others give one path, costed both
ways. Time is the wall time of the ``plan`` call (best of ``repeats``), measured with the clock
passed in. Nothing here prints or plots: the command line does that.
"""

from __future__ import annotations

import itertools
import math
import statistics
import time
from collections import Counter, defaultdict
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from planners._astar import astar
from planners._errors import NoPathError, PlannerFailedError, PlanningError, UnknownPlannerError
from planners._grid import Cell, Grid
from planners._mapfiles import Scenario
from planners._moves import Metric, Moves
from planners._path import path_cost
from planners._plan import PLANNERS, plan
from planners._thesis import line_cells

# Ch. 3.2: the grid sizes and the number of runs on each.
THESIS_SIZES: tuple[tuple[int, int], ...] = ((5, 50), (10, 75), (20, 100))
# Ch. 10.4: the 10 x 10 grid, start and goal of Tables 10.4.1 and 10.4.2.
CH10_START: Cell = (2, 3)
CH10_GOAL: Cell = (7, 8)
# Every tenth run walls the actor in (ch. 3.2, test case 4).
WALLED_EVERY = 10
# The largest share of a grid's cells the protocol fills with obstacles.
MAX_DENSITY = 0.3


@dataclass(frozen=True, slots=True, kw_only=True)
class Query:
    """One planning problem of a comparison, with what kind of query it is."""

    group: str
    grid: Grid
    start: Cell
    goal: Cell
    obstacles: int
    kind: str


@dataclass(frozen=True, slots=True, kw_only=True)
class Run:
    """One planner on one query. ``outcome`` is ``"path"`` or the failure's kind."""

    group: str
    query: int
    planner: str
    obstacles: int
    outcome: str
    solvable: bool
    time_s: float
    hops: int | None
    octile: float | None
    optimal_hops: float | None
    optimal_octile: float | None

    @property
    def found(self) -> bool:
        return self.outcome == "path"


@dataclass(frozen=True, slots=True, kw_only=True)
class Summary:
    """One planner over one group of queries.

    ``success_rate`` is over the solvable queries, ``in_scope_rate`` over the solvable queries
    whose assumptions the planner accepted (an ``assumption`` failure is out of its chapter's
    scope, every other failure is in it); ``failures`` counts every outcome that is
    not a path, by kind (``no-path`` for :class:`NoPathError`), over all queries. Cost ratios
    are path cost over A*'s optimum, over the planner's successes; ``time_vs_astar`` is the
    median over queries of this planner's time over A*'s.
    """

    group: str
    planner: str
    optimal: bool
    queries: int
    solvable: int
    successes: int
    success_rate: float
    in_scope_rate: float
    failures: dict[str, int]
    mean_hops_ratio: float | None
    worst_hops_ratio: float | None
    mean_octile_ratio: float | None
    worst_octile_ratio: float | None
    median_time_ms: float
    time_vs_astar: float | None


@dataclass(frozen=True, slots=True, kw_only=True)
class CurvePoint:
    """One planner's means at one obstacle count: what Figs. 10.4.1-10.4.6 plot."""

    group: str
    planner: str
    obstacles: int
    queries: int
    successes: int
    median_time_ms: float
    mean_hops: float | None
    mean_hops_ratio: float | None


@dataclass(frozen=True, slots=True, kw_only=True)
class Report:
    planners: tuple[str, ...]
    corner_cutting: bool
    metric: Metric
    runs: tuple[Run, ...]
    summaries: tuple[Summary, ...] = field(default=())
    points: tuple[CurvePoint, ...] = field(default=())
    # Groups whose queries all share one start and goal (ch. 10's tables): their path costs
    # compare directly, as Figs. 10.4.4 and 10.4.6 plot them.
    fixed_ends: tuple[str, ...] = field(default=())

    def groups(self) -> list[str]:
        return list(dict.fromkeys(s.group for s in self.summaries))


# -- scenario sets ----------------------------------------------------------------------------


def actor_cells(n: int) -> dict[str, Cell]:
    """The chapters' actors on an n x n grid: centre (ch. 4-5), cell 1 (ch. 6), origin (7-9)."""
    return {"centre": (n // 2, n // 2), "cell-1": (0, n - 1), "origin": (0, 0)}


def goal_category(actor: Cell, goal: Cell) -> str:
    """``q1``-``q4`` by the signs of the goal about the actor, or the axis it lies on."""
    dx, dy = goal[0] - actor[0], goal[1] - actor[1]
    if dx and dy:
        return {(True, True): "q1", (False, True): "q2", (False, False): "q3", (True, False): "q4"}[
            (dx > 0, dy > 0)
        ]
    if dx == 0:
        return "axis-north" if dy > 0 else "axis-south"
    return "axis-east" if dx > 0 else "axis-west"


CATEGORIES = ("q1", "q2", "q3", "q4", "axis-north", "axis-south", "axis-east", "axis-west")


def thesis_protocol(
    seed: int = 0, sizes: Sequence[tuple[int, int]] = THESIS_SIZES, *, tables: bool = True
) -> list[Query]:
    """The ch. 3.2 scenario set, seeded: per ``(n, runs)`` that many distinct queries.

    Run ``i`` puts the actor at the centre, cell 1 or the origin in turn, draws a goal in the
    next of the eight categories (four quadrants, four half-axes) that exists for that actor,
    and places ``k`` obstacles, ``k`` stepping from 0 to 30 % of the cells across the runs: a
    third of them on the straight line's intermediate cells ("obstacles along the path"), the
    rest anywhere else. Every tenth run walls the actor in.

    >>> qs = thesis_protocol(1, ((5, 8),), tables=False)
    >>> len(qs), len({(q.start, q.goal, q.grid.blocked.tobytes()) for q in qs})
    (8, 8)
    """
    rng = np.random.default_rng(seed)
    out: list[Query] = []
    for n, runs in sizes:
        group = f"{n}x{n}"
        actors = list(actor_cells(n).items())
        seen: set[tuple[Cell, Cell, bytes]] = set()
        max_obstacles = int(MAX_DENSITY * n * n)
        i = 0
        attempts = 0
        while sum(q.group == group for q in out) < runs:
            attempts += 1
            if attempts > 100 * runs:
                raise ValueError(f"cannot draw {runs} distinct queries on a {n} x {n} grid")
            name, actor = actors[i % len(actors)]
            k = round(max_obstacles * (i % runs) / max(runs - 1, 1))
            walled = i % WALLED_EVERY == WALLED_EVERY - 1
            cells = [c for c in itertools.product(range(n), range(n)) if c != actor]
            ring = {
                (actor[0] + dx, actor[1] + dy) for dx, dy in itertools.product((-1, 0, 1), repeat=2)
            }
            by_category: dict[str, list[Cell]] = defaultdict(list)
            for c in cells:
                if not (walled and c in ring):
                    by_category[goal_category(actor, c)].append(c)
            available = [c for c in CATEGORIES if by_category[c]]
            category = available[(i // len(actors)) % len(available)]
            goal = by_category[category][int(rng.integers(len(by_category[category])))]
            blocked: set[Cell] = (ring - {actor}) if walled else set()
            on_line = [c for c in line_cells(actor, goal)[1:-1] if c not in blocked]
            on_line = [on_line[int(j)] for j in rng.permutation(len(on_line))]
            blocked |= set(on_line[: k // 3])
            rest = [c for c in cells if c != goal and c not in blocked]
            picks = rng.choice(
                len(rest), size=min(max(k - len(blocked), 0), len(rest)), replace=False
            )
            blocked |= {rest[int(j)] for j in picks}
            occupied = np.zeros((n, n), dtype=np.bool_)
            for x, y in blocked:
                if 0 <= x < n and 0 <= y < n:
                    occupied[y, x] = True
            grid = Grid.from_occupancy(occupied)
            key = (actor, goal, occupied.tobytes())
            i += 1
            if key in seen:
                continue
            seen.add(key)
            kind = f"{name}/{'walled' if walled else category}"
            out.append(
                Query(
                    group=group,
                    grid=grid,
                    start=actor,
                    goal=goal,
                    obstacles=int(occupied.sum()),
                    kind=kind,
                )
            )
    if tables:
        out.extend(ch10_queries())
    return out


def ch10_phase_i() -> list[list[Cell]]:
    """Table 10.4.1's obstacle sets: 0-4 obstacles on the obstacle-free path's intermediate
    cells, placed from the start's end."""
    empty = Grid.from_occupancy(np.zeros((10, 10), dtype=np.bool_))
    free_path = astar(empty, CH10_START, CH10_GOAL, moves=Moves(corner_cutting=True), metric="hops")
    inner = list(free_path.cells[1:-1])
    return [inner[:k] for k in range(len(inner) + 1)]


def ch10_phase_ii() -> list[list[Cell]]:
    """Table 10.4.2's obstacle sets: from phase I's first obstacle, each new one on the middle
    intermediate cell of A*'s path of the step before (two to five obstacles)."""
    empty = Grid.from_occupancy(np.zeros((10, 10), dtype=np.bool_))
    placed = ch10_phase_i()[1]
    sets = []
    for _ in range(4):
        p = astar(
            empty.with_blocked(placed),
            CH10_START,
            CH10_GOAL,
            moves=Moves(corner_cutting=True),
            metric="hops",
        )
        placed = [*placed, p.cells[len(p.cells) // 2]]
        sets.append(placed)
    return sets


def ch10_queries() -> list[Query]:
    empty = Grid.from_occupancy(np.zeros((10, 10), dtype=np.bool_))
    out = []
    for group, sets in (("table-10.4.1", ch10_phase_i()), ("table-10.4.2", ch10_phase_ii())):
        for obstacles in sets:
            out.append(
                Query(
                    group=group,
                    grid=empty.with_blocked(obstacles),
                    start=CH10_START,
                    goal=CH10_GOAL,
                    obstacles=len(obstacles),
                    kind="ch10",
                )
            )
    return out


def scenario_queries(
    grid: Grid, scenarios: Iterable[Scenario], *, group: str, limit: int | None = None
) -> list[Query]:
    """Queries from a map and its Moving AI scenarios (the first ``limit`` of them)."""
    out = []
    obstacles = int(grid.blocked.sum())
    for sc in itertools.islice(scenarios, limit):
        out.append(
            Query(
                group=group,
                grid=grid,
                start=sc.start,
                goal=sc.goal,
                obstacles=obstacles,
                kind=f"bucket-{sc.bucket}",
            )
        )
    return out


# -- running ----------------------------------------------------------------------------------


def outcome_of(exc: PlanningError) -> str:
    if isinstance(exc, PlannerFailedError):
        return exc.kind
    if isinstance(exc, NoPathError):
        return "no-path"
    return type(exc).__name__


def run_compare(
    queries: Sequence[Query],
    planners: Sequence[str] | None = None,
    *,
    metric: Metric = "hops",
    corner_cutting: bool = True,
    seed: int = 0,
    repeats: int = 1,
    clock: Callable[[], float] = time.perf_counter,
    progress: Callable[[int, int], None] | None = None,
) -> Report:
    """Run every planner on every query and summarise, per group.

    Parameters
    ----------
    queries : sequence of Query
        The scenario set (:func:`thesis_protocol`, :func:`scenario_queries`).
    planners : sequence of str, optional
        Names from :data:`PLANNERS`; all of them when not given.
    metric : {"hops", "octile"}
        The metric the optimal planners minimise in the timed run.
    corner_cutting : bool
        The move rule for every planner (the thesis cuts corners).
    seed : int
        Seeds the stochastic planners; query ``i`` uses ``seed + i``.
    repeats : int
        Each call is timed this many times and the fastest kept.
    clock : callable
        Seconds, monotonic (``time.perf_counter``).

    Returns
    -------
    Report
        The runs, a :class:`Summary` per group and planner, and a :class:`CurvePoint` per group,
        planner and obstacle count.
    """
    names = tuple(planners) if planners is not None else tuple(PLANNERS)
    for name in names:
        if name not in PLANNERS:
            raise UnknownPlannerError(name=name, known=tuple(PLANNERS))
    if repeats < 1:
        raise ValueError(f"repeats must be at least 1, got {repeats}")
    moves = Moves(corner_cutting=corner_cutting)
    other: Metric = "octile" if metric == "hops" else "hops"
    runs: list[Run] = []
    for qi, q in enumerate(queries):
        try:
            best_hops: float | None = astar(
                q.grid, q.start, q.goal, moves=moves, metric="hops"
            ).cost
            best_octile: float | None = astar(
                q.grid, q.start, q.goal, moves=moves, metric="octile"
            ).cost
            solvable = True
        except PlanningError:
            best_hops = best_octile = None
            solvable = False
        for name in names:
            spec = PLANNERS[name]
            elapsed = math.inf
            path = None
            outcome = "path"
            for _ in range(repeats):
                began = clock()
                try:
                    path = plan(
                        q.grid,
                        q.start,
                        q.goal,
                        planner=name,
                        metric=metric,
                        corner_cutting=corner_cutting,
                        seed=seed + qi,
                    )
                    outcome = "path"
                except PlanningError as exc:
                    path = None
                    outcome = outcome_of(exc)
                elapsed = min(elapsed, clock() - began)
            hops: int | None = None
            octile: float | None = None
            if path is not None:
                hops = path.hops if (metric == "hops" or not spec.optimal) else None
                octile = (
                    path_cost(q.grid, path.cells, "octile")
                    if (metric == "octile" or not spec.optimal)
                    else None
                )
                if spec.optimal:
                    # The optimum in the other metric needs its own run of the optimal planner.
                    twin = plan(
                        q.grid,
                        q.start,
                        q.goal,
                        planner=name,
                        metric=other,
                        corner_cutting=corner_cutting,
                    )
                    if metric == "hops":
                        octile = path_cost(q.grid, twin.cells, "octile")
                    else:
                        hops = twin.hops
            runs.append(
                Run(
                    group=q.group,
                    query=qi,
                    planner=name,
                    obstacles=q.obstacles,
                    outcome=outcome,
                    solvable=solvable,
                    time_s=elapsed,
                    hops=hops,
                    octile=octile,
                    optimal_hops=best_hops,
                    optimal_octile=best_octile,
                )
            )
        if progress is not None:
            progress(qi + 1, len(queries))
    return Report(
        planners=names,
        corner_cutting=corner_cutting,
        metric=metric,
        runs=tuple(runs),
        summaries=tuple(summarise(runs, names)),
        points=tuple(points(runs, names)),
        fixed_ends=tuple(
            group
            for group in dict.fromkeys(q.group for q in queries)
            if len({(q.start, q.goal) for q in queries if q.group == group}) == 1
        ),
    )


def _ratio(cost: float | None, best: float | None) -> float | None:
    if cost is None or best is None:
        return None
    return 1.0 if best == 0 else cost / best


def summarise(runs: Sequence[Run], names: Sequence[str]) -> list[Summary]:
    groups = list(dict.fromkeys(r.group for r in runs))
    astar_time = {(r.group, r.query): r.time_s for r in runs if r.planner == "astar"}
    out = []
    for group in groups:
        for name in names:
            rs = [r for r in runs if r.group == group and r.planner == name]
            if not rs:
                continue
            solvable = [r for r in rs if r.solvable]
            good = [r for r in solvable if r.found]
            in_scope = [r for r in solvable if r.outcome != "assumption"]
            hops_r = [x for r in good if (x := _ratio(r.hops, r.optimal_hops)) is not None]
            oct_r = [x for r in good if (x := _ratio(r.octile, r.optimal_octile)) is not None]
            vs = [
                r.time_s / astar_time[(r.group, r.query)]
                for r in rs
                if astar_time.get((r.group, r.query), 0.0) > 0
            ]
            out.append(
                Summary(
                    group=group,
                    planner=name,
                    optimal=PLANNERS[name].optimal,
                    queries=len(rs),
                    solvable=len(solvable),
                    successes=len(good),
                    success_rate=len(good) / len(solvable) if solvable else math.nan,
                    in_scope_rate=len(good) / len(in_scope) if in_scope else math.nan,
                    failures=dict(sorted(Counter(r.outcome for r in rs if not r.found).items())),
                    mean_hops_ratio=statistics.fmean(hops_r) if hops_r else None,
                    worst_hops_ratio=max(hops_r) if hops_r else None,
                    mean_octile_ratio=statistics.fmean(oct_r) if oct_r else None,
                    worst_octile_ratio=max(oct_r) if oct_r else None,
                    median_time_ms=statistics.median(r.time_s for r in rs) * 1e3,
                    time_vs_astar=statistics.median(vs) if vs else None,
                )
            )
    return out


# A group with more distinct obstacle counts than this is binned into about this many bins.
BINS = 12


def points(runs: Sequence[Run], names: Sequence[str]) -> list[CurvePoint]:
    """Means per group, planner and obstacle count; ``obstacles`` is a bin's lower edge when a
    group has many distinct counts (each protocol run has its own)."""
    width: dict[str, int] = {}
    for group in dict.fromkeys(r.group for r in runs):
        counts = {r.obstacles for r in runs if r.group == group}
        width[group] = 1 if len(counts) <= BINS else math.ceil((max(counts) + 1) / BINS)
    table: dict[tuple[str, str, int], list[Run]] = defaultdict(list)
    for r in runs:
        w = width[r.group]
        table[(r.group, r.planner, r.obstacles // w * w)].append(r)
    out = []
    order = {name: i for i, name in enumerate(names)}
    for (group, name, k), rs in sorted(
        table.items(), key=lambda kv: (kv[0][0], order[kv[0][1]], kv[0][2])
    ):
        good = [r for r in rs if r.found and r.solvable]
        ratios = [x for r in good if (x := _ratio(r.hops, r.optimal_hops)) is not None]
        hops = [r.hops for r in good if r.hops is not None]
        out.append(
            CurvePoint(
                group=group,
                planner=name,
                obstacles=k,
                queries=len(rs),
                successes=len(good),
                median_time_ms=statistics.median(r.time_s for r in rs) * 1e3,
                mean_hops=statistics.fmean(hops) if hops else None,
                mean_hops_ratio=statistics.fmean(ratios) if ratios else None,
            )
        )
    return out
