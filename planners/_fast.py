"""The compiled planners: A* (``astar-numba``), jump point search (``jps``, ``jps+``),
``auto`` and one-to-many search, all over the kernels in ``_kernels.py``.

JPS (Harabor and Grastien, AAAI 2011 for corner cutting; SoCS 2012 for the no-corner-cutting
rule of the Moving AI benchmarks) prunes the symmetric paths of a uniform-cost 8-connected grid
and so answers the same optimal cost as A* with a fraction of the open-list work. It is only
exact when every free cell costs the same and the metric is octile, so it refuses anything else
with :class:`UnsupportedGridError`; ``auto`` picks JPS where it is exact and the compiled A*
(which honours traversal costs) everywhere else.

A grid is padded and flattened once and kept for the next query on the same grid (the two
most recent grids are kept; a Grid is frozen, so the copy cannot go stale). The per-query
search arrays (a :class:`Scratch`: g, parent, the generation stamps, the open list) are not
the grid's: each query takes one from a pool of its size and gives it back, so two threads
planning on the same grid never share one, and a new grid of the same size (ground control's
planning grid, rebuilt as a fire grows) reuses arrays whose pages are faulted in and whose open
list has grown already. The searches release the GIL (``_kernels``). The first call in a
process compiles the kernels, or loads them from numba's disk cache when an earlier process
compiled them.
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from planners import _kernels as kn
from planners._errors import InvalidPathError, NoPathError, PlanningError, UnsupportedGridError
from planners._grid import Cell, Grid
from planners._moves import SQRT2, Metric, Moves
from planners._path import Path

IntArray = npt.NDArray[np.int64]


@dataclass(frozen=True, slots=True, kw_only=True)
class ManyPaths:
    """The result of one search from ``source`` to several ``targets``.

    ``costs[i]`` is the optimal cost between the source and ``targets[i]`` (``inf`` when it
    cannot be reached) and ``paths[i]`` the path (None when unreachable). With
    ``toward_source=True`` each path runs from its target to the source (a vehicle driving to
    the fire) and costs what that vehicle pays.
    """

    source: Cell
    targets: tuple[Cell, ...]
    costs: tuple[float, ...]
    paths: tuple[Path | None, ...]
    expanded: int

    def nearest(self) -> int:
        """The index of the cheapest reachable target (the first one among equal costs).

        Raises
        ------
        NoPathError
            When no target can be reached.
        """
        best = min(range(len(self.costs)), key=lambda i: (self.costs[i], i))
        if math.isinf(self.costs[best]):
            raise NoPathError(
                start=self.source, goal=self.targets[best], planner="one-to-many",
                expanded=self.expanded,
            )  # fmt: skip
        return best


class Workspace:
    """A padded, flattened grid and what is derived from it once (move tables, JPS+ jumps).

    Shared by every thread planning on the grid: after construction only ``lock`` and
    ``jump_lock`` guard the parts built on first use. A query's own arrays are a
    :class:`Scratch` (:func:`scratch`).
    """

    def __init__(self, grid: Grid) -> None:
        self.grid = grid
        self.W = grid.width + 2
        self.blocked = np.pad(grid.blocked, 1, constant_values=True).astype(np.uint8).ravel()
        self.weighted = not grid.uniform
        # The kernels read ``enter`` only on a weighted grid: a uniform one (a 4096 x 4096
        # map: 128 MiB) gets a single cell of it.
        if grid.cost is not None and self.weighted:
            self.enter = np.pad(
                np.where(grid.blocked, np.inf, grid.cost), 1, constant_values=np.inf
            ).ravel()
        else:
            self.enter = np.ones(1, dtype=np.float64)
        self.lock = threading.Lock()
        # The JPS+ table's own: a thread building it (tens of ms at a million cells) does not
        # hold up another's move tables.
        self.jump_lock = threading.Lock()
        self.tables: dict[tuple[int, bool], tuple[IntArray, IntArray, IntArray]] = {}
        self.jump_table: npt.NDArray[np.int32] | None = None
        self.auto_queries = 0

    def index(self, cell: Cell) -> int:
        return (cell[1] + 1) * self.W + cell[0] + 1

    def moves_table(self, moves: Moves) -> tuple[IntArray, IntArray, IntArray]:
        """Flat offsets of the moves, and of the two orthogonal cells beside each diagonal."""
        key = (moves.connectivity, moves.corner_cutting)
        with self.lock:
            table = self.tables.get(key)
            if table is None:
                offsets = moves.offsets
                W = self.W
                off = np.array([dx + dy * W for dx, dy in offsets], dtype=np.int64)
                ox = np.array([dx if dx and dy else 0 for dx, dy in offsets], dtype=np.int64)
                oy = np.array([dy * W if dx and dy else 0 for dx, dy in offsets], dtype=np.int64)
                table = (off, ox, oy)
                self.tables[key] = table
            return table

    def jumps(self) -> npt.NDArray[np.int32]:
        """The JPS+ jump distances, built on first use (the build releases the GIL; a second
        thread that wants them meanwhile waits for this one's)."""
        with self.jump_lock:
            if self.jump_table is None:
                self.jump_table = kn.jps_plus_table(self.blocked, self.W, self.grid.height + 2)
            return self.jump_table

    def base(self, moves: Moves, metric: Metric) -> npt.NDArray[np.float64]:
        diagonal = 1.0 if metric == "hops" else SQRT2
        return np.array(
            [diagonal if dx and dy else 1.0 for dx, dy in moves.offsets], dtype=np.float64
        )

    def cells(self, flat: IntArray) -> tuple[Cell, ...]:
        xs = (flat % self.W - 1).tolist()
        ys = (flat // self.W - 1).tolist()
        return tuple(zip(xs, ys, strict=True))


class Scratch:
    """One query's search arrays over ``n`` padded cells, reused query after query.

    Nothing is cleared between queries: each takes a new generation (:meth:`next_gen`) and
    the kernels read ``g`` and ``parent`` only where a stamp holds it (``_kernels``); the
    callers set ``goalmark`` and clear it again. The open list and the path buffer keep the
    size they grew to. Any grid with ``n`` padded cells can use it, one query at a time.
    """

    def __init__(self, n: int) -> None:
        self.n = n
        self.g = np.empty(n, dtype=np.float64)
        self.seen = np.zeros(n, dtype=np.int32)
        self.closed = np.zeros(n, dtype=np.int32)
        self.parent = np.empty(n, dtype=np.int32)
        self.goalmark = np.zeros(n, dtype=np.uint8)
        # The JPS kernels' open/closed marks (2 gen, 2 gen + 1): one array, not seen and
        # closed, since every page of it is faulted in on a big grid's first query. The other
        # kernels' seen and closed are zeros, never touched by JPS.
        self.stamp = np.zeros(n, dtype=np.int32)
        self.gen = 0
        # The open list and buffers of kn.jps_kernel, which allocates nothing itself.
        self.heap_f = np.empty(1024, dtype=np.float64)
        self.heap_g = np.empty(1024, dtype=np.float64)
        self.heap_n = np.empty(1024, dtype=np.int64)
        self.dirs = np.empty(16, dtype=np.int64)
        self.path_buf = np.empty(1024, dtype=np.int64)

    def grow_heap(self, n: int) -> None:
        """Twice the room in the open list, its first ``n`` entries kept."""
        size = 2 * self.heap_f.shape[0]
        for name in ("heap_f", "heap_g", "heap_n"):
            old = getattr(self, name)
            new = np.empty(size, dtype=old.dtype)
            new[:n] = old[:n]
            setattr(self, name, new)

    def next_gen(self) -> int:
        self.gen += 1
        if self.gen >= 2**30 - 1:  # stamp holds 2 gen + 1
            self.seen[:] = 0
            self.closed[:] = 0
            self.stamp[:] = 0
            self.gen = 1
        return self.gen


# Free scratches by cell count, for the two sizes used last (as the workspace cache), at most
# two of a size: one per planning thread on this 2-core machine; a query beyond that gets a
# new one, dropped afterwards.
_POOL: OrderedDict[int, list[Scratch]] = OrderedDict()
_POOL_LOCK = threading.Lock()
_POOL_SIZES = 2
_POOL_PER_SIZE = 2


class scratch:  # noqa: N801 (used as a function: ``with scratch(ws) as sc``)
    """A scratch for one query on ``ws``'s grid, this thread's alone until the block ends.

    A class rather than a generator-based context manager: it is entered on every query, and
    this costs a third of the time.
    """

    __slots__ = ("_n", "_sc")

    def __init__(self, ws: Workspace) -> None:
        self._n = ws.blocked.shape[0]
        self._sc: Scratch | None = None

    def __enter__(self) -> Scratch:
        with _POOL_LOCK:
            free = _POOL.get(self._n)
            sc = free.pop() if free else None
        self._sc = sc = sc if sc is not None else Scratch(self._n)
        return sc

    def __exit__(self, kind: type[BaseException] | None, *_: object) -> None:
        # A planner's own error is raised once its search is over (no path): the scratch is
        # sound. Anything else (an interrupt while a buffer grew, say) drops it: the kernels
        # do not check bounds, so a half-grown open list must not be used again.
        sc = self._sc
        if sc is None or (kind is not None and not issubclass(kind, PlanningError)):
            return
        with _POOL_LOCK:
            free = _POOL.setdefault(self._n, [])
            _POOL.move_to_end(self._n)
            if len(free) < _POOL_PER_SIZE:
                free.append(sc)
            while len(_POOL) > _POOL_SIZES:
                _POOL.popitem(last=False)


_CACHE: OrderedDict[int, Workspace] = OrderedDict()
_CACHE_LOCK = threading.Lock()
_CACHE_SIZE = 2


def workspace(grid: Grid) -> Workspace:
    """The workspace of ``grid``, built on first use and kept for the next queries."""
    with _CACHE_LOCK:
        ws = _CACHE.get(id(grid))
        # The workspace holds the grid itself, so an id in the cache is never reused.
        if ws is not None and ws.grid is grid:
            _CACHE.move_to_end(id(grid))
            return ws
        ws = Workspace(grid)
        _CACHE[id(grid)] = ws
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
        return ws


def heuristic_mode(moves: Moves, metric: Metric) -> int:
    if moves.connectivity == 4:
        return kn.H_MANHATTAN
    return kn.H_CHEBYSHEV if metric == "hops" else kn.H_OCTILE


def build_path(
    ws: Workspace,
    flat: IntArray,
    *,
    start: Cell,
    goal: Cell,
    moves: Moves,
    metric: Metric,
    planner: str,
    expanded: int,
) -> Path:
    """Validate a move-by-move path in compiled code and wrap it in a :class:`Path`.

    The same checks as :func:`planners.validate_cells` (right ends, every move legal under the
    rule, every cell free), at compiled speed, since a Python loop over a 700-cell path would
    cost more than the search.
    """
    weighted = ws.weighted and metric != "hops"
    bad, cost = kn.check_path(
        ws.blocked, ws.enter, weighted, ws.W, flat, moves.connectivity == 8,
        moves.corner_cutting, 1.0 if metric == "hops" else SQRT2,
    )  # fmt: skip
    cells = ws.cells(flat)
    if cells[0] != start or cells[-1] != goal:
        raise InvalidPathError(
            planner=planner, reason=f"runs {cells[0]} -> {cells[-1]}, not {start} -> {goal}"
        )
    if bad >= 0:
        raise InvalidPathError(
            planner=planner, reason=f"{cells[max(bad - 1, 0)]} -> {cells[bad]} is not legal",
            index=int(bad),
        )  # fmt: skip
    d = np.diff(flat)
    diagonal = int(np.count_nonzero((d != 1) & (d != -1) & (d != ws.W) & (d != -ws.W)))
    straight = len(d) - diagonal
    return Path(
        cells=cells,
        cost=float(cost),
        length_m=(straight + SQRT2 * diagonal) * ws.grid.resolution_m,
        hops=len(cells) - 1,
        expanded=int(expanded),
        planner=planner,
        metric=metric,
    )


def fast_astar(
    grid: Grid, start: Cell, goal: Cell, *, moves: Moves | None = None, metric: Metric = "octile"
) -> Path:
    """The optimal path by compiled A* (the same answer as :func:`planners.astar`).

    Parameters
    ----------
    grid : Grid
        The map; blocked cells and traversal costs are honoured.
    start, goal : (x, y)
        Canonical cells.
    moves : Moves, optional
        The move rule (8-connected, no corner cutting by default).
    metric : {"octile", "hops"}
        What the path minimises.

    Returns
    -------
    Path
        An optimal path, start and goal included.

    Raises
    ------
    OutOfGridError, BlockedCellError
        When the start or goal cannot be used.
    NoPathError
        When the goal cannot be reached.

    Examples
    --------
    >>> grid = Grid.from_ascii('''
    ... ...
    ... .#.
    ... ...
    ... ''')
    >>> p = fast_astar(grid, (0, 0), (2, 2))
    >>> p.hops, round(p.cost, 3)
    (4, 4.0)
    """
    return _astar(grid, start, goal, moves or Moves(), metric, "astar-numba")


def _astar(grid: Grid, start: Cell, goal: Cell, moves: Moves, metric: Metric, name: str) -> Path:
    grid.check_endpoint("start", start)
    grid.check_endpoint("goal", goal)
    ws = workspace(grid)
    off, ox, oy = ws.moves_table(moves)
    base = ws.base(moves, metric)
    s, t = ws.index(start), ws.index(goal)
    targets = np.array([t], dtype=np.int64)
    with scratch(ws) as sc:
        sc.goalmark[t] = 1
        try:
            found, expanded = kn.astar_kernel(
                ws.blocked, ws.enter, ws.weighted and metric != "hops", False, ws.W, s, targets,
                sc.goalmark, off, ox, oy, base, len(off), moves.corner_cutting,
                heuristic_mode(moves, metric), sc.g, sc.seen, sc.closed, sc.parent, sc.next_gen(),
            )  # fmt: skip
        finally:
            sc.goalmark[t] = 0
        if not found:
            raise NoPathError(start=start, goal=goal, planner=name, expanded=int(expanded))
        flat = kn.trace(sc.parent, s, t)
    return build_path(
        ws, flat, start=start, goal=goal, moves=moves, metric=metric, planner=name,
        expanded=expanded,
    )  # fmt: skip


# JPS+ tables (8 int32 per cell) are kept only for grids up to this size: 4 M cells, 128 MiB.
JPS_PLUS_MAX_CELLS = 4 * 1024 * 1024
# auto builds a grid's JPS+ table on its second query: a grid queried once (a new fire map, a
# 4096 x 4096 grid planned once) never pays for it. JPS and JPS+ expand the same jump points
# in the same order, so the path does not depend on which ran.
JPS_PLUS_FROM_QUERY = 2


def jps_plus(
    grid: Grid, start: Cell, goal: Cell, *, moves: Moves | None = None, metric: Metric = "octile"
) -> Path:
    """The optimal path by JPS+: jump point search over precomputed jump distances.

    The distance table (8 per cell; Rabin 2015) is built on the first query of a grid and kept
    with its workspace, so later queries on the same grid read jumps instead of scanning.
    No corner cutting only; otherwise as :func:`jps`.

    Raises
    ------
    UnsupportedGridError
        As :func:`jps`, and for ``corner_cutting=True`` or a grid over
        ``JPS_PLUS_MAX_CELLS``.

    Examples
    --------
    >>> grid = Grid.from_ascii('''
    ... .....
    ... .###.
    ... .....
    ... ''')
    >>> round(jps_plus(grid, (0, 0), (4, 2)).cost, 3)
    6.0
    """
    moves = moves or Moves()
    why = jps_refusal(grid, moves, metric) or _jps_plus_refusal(grid, moves)
    if why is not None:
        raise UnsupportedGridError(planner="jps+", reason=why)
    return _jps_plus(grid, start, goal, moves, "jps+")


def _jps_plus_refusal(grid: Grid, moves: Moves) -> str | None:
    if moves.corner_cutting:
        return "JPS+ tables follow the no-corner-cutting rule"
    if (grid.width + 2) * (grid.height + 2) > JPS_PLUS_MAX_CELLS:
        return f"more than {JPS_PLUS_MAX_CELLS} cells: the jump table would be too large"
    return None


def _jps_plus(grid: Grid, start: Cell, goal: Cell, moves: Moves, name: str) -> Path:
    grid.check_endpoint("start", start)
    grid.check_endpoint("goal", goal)
    ws = workspace(grid)
    s, t = ws.index(start), ws.index(goal)
    table = ws.jumps()
    with scratch(ws) as sc:

        def run(gen: int, n: int, expanded: int) -> tuple[int, int, int, int]:
            return kn.jps_plus_kernel(  # type: ignore[no-any-return]
                ws.blocked, table, ws.W, s, t, sc.g, sc.stamp, sc.parent, gen, sc.heap_f,
                sc.heap_g, sc.heap_n, n, expanded, sc.dirs, sc.path_buf,
            )  # fmt: skip

        flat, expanded = _resumed(sc, run, s, start, goal)
    if flat is None:
        raise NoPathError(start=start, goal=goal, planner=name, expanded=expanded)
    return build_path(
        ws, flat, start=start, goal=goal, moves=moves, metric="octile", planner=name,
        expanded=expanded,
    )  # fmt: skip


def _resumed(
    sc: Scratch,
    run: Callable[[int, int, int], tuple[int, int, int, int]],
    s: int,
    start: Cell,
    goal: Cell,
) -> tuple[IntArray | None, int]:
    """Run a JPS kernel (``run(gen, n, expanded)``) from ``s``, growing its buffers when it
    asks and resuming it; the path's cells (None when there is none) and the count expanded.
    ``run`` reads the buffers from ``sc`` at each call, so a grown one is passed on."""
    gen = sc.next_gen()
    sc.stamp[s] = 2 * gen
    sc.g[s] = 0.0
    sc.parent[s] = s
    sc.heap_f[0] = octile_cells(start, goal)
    sc.heap_g[0] = 0.0
    sc.heap_n[0] = s
    n, expanded = 1, 0
    while True:
        status, n, expanded, m = run(gen, n, expanded)
        if status == kn.JPS_HEAP_FULL:
            sc.grow_heap(n)
        elif status == kn.JPS_PATH_FULL:
            sc.path_buf = np.empty(max(m, 2 * sc.path_buf.shape[0]), dtype=np.int64)
        elif status == kn.JPS_FOUND:
            return sc.path_buf[:m].copy(), int(expanded)
        else:
            return None, int(expanded)


def octile_cells(a: Cell, b: Cell) -> float:
    """The octile distance in cells, computed as the kernels compute it (bit for bit)."""
    dx, dy = abs(a[0] - b[0]), abs(a[1] - b[1])
    return dx + (SQRT2 - 1.0) * dy if dx > dy else dy + (SQRT2 - 1.0) * dx


def jps_refusal(grid: Grid, moves: Moves, metric: Metric) -> str | None:
    """Why JPS would not be exact here, or None when it is."""
    if not grid.uniform:
        return "the grid has traversal costs (JPS needs every free cell to cost the same)"
    if moves.connectivity != 8:
        return "jump point search prunes 8-connected grids only"
    if metric != "octile":
        return "jump point search is exact for the octile metric only"
    return None


def jps(
    grid: Grid, start: Cell, goal: Cell, *, moves: Moves | None = None, metric: Metric = "octile"
) -> Path:
    """The optimal path by jump point search (uniform-cost 8-connected grids).

    Parameters
    ----------
    grid : Grid
        A grid whose free cells all cost the same.
    start, goal : (x, y)
        Canonical cells.
    moves : Moves, optional
        8-connected; ``corner_cutting`` picks the 2011 rules (True) or the 2012 rules (False).
    metric : {"octile"}
        The only metric JPS is exact for.

    Returns
    -------
    Path
        An optimal path, every cell on it (the jumps are filled in); ``expanded`` counts the
        jump points taken off the open list.

    Raises
    ------
    UnsupportedGridError
        On a weighted grid, 4-connectivity or the hop metric.
    OutOfGridError, BlockedCellError, NoPathError
        As :func:`planners.astar`.

    Examples
    --------
    >>> grid = Grid.from_ascii('''
    ... .....
    ... .###.
    ... .....
    ... ''')
    >>> p = jps(grid, (0, 0), (4, 2))
    >>> round(p.cost, 3), p.expanded < 6
    (6.0, True)
    """
    moves = moves or Moves()
    why = jps_refusal(grid, moves, metric)
    if why is not None:
        raise UnsupportedGridError(planner="jps", reason=why)
    return _jps(grid, start, goal, moves, "jps")


def _jps(grid: Grid, start: Cell, goal: Cell, moves: Moves, name: str) -> Path:
    grid.check_endpoint("start", start)
    grid.check_endpoint("goal", goal)
    ws = workspace(grid)
    s, t = ws.index(start), ws.index(goal)
    cut = moves.corner_cutting
    with scratch(ws) as sc:

        def run(gen: int, n: int, expanded: int) -> tuple[int, int, int, int]:
            return kn.jps_kernel(  # type: ignore[no-any-return]
                ws.blocked, ws.W, s, t, cut, sc.g, sc.stamp, sc.parent, gen, sc.heap_f,
                sc.heap_g, sc.heap_n, n, expanded, sc.dirs, sc.path_buf,
            )  # fmt: skip

        flat, expanded = _resumed(sc, run, s, start, goal)
    if flat is None:
        raise NoPathError(start=start, goal=goal, planner=name, expanded=expanded)
    return build_path(
        ws, flat, start=start, goal=goal, moves=moves, metric="octile", planner=name,
        expanded=expanded,
    )  # fmt: skip


def auto(
    grid: Grid, start: Cell, goal: Cell, *, moves: Moves | None = None, metric: Metric = "octile"
) -> Path:
    """The optimal path by the fastest exact planner for this grid and rule.

    On a uniform 8-connected grid under the octile metric: JPS, and from the grid's second
    query on (``JPS_PLUS_FROM_QUERY``) JPS+ when corners may not be cut and the grid has at
    most ``JPS_PLUS_MAX_CELLS`` cells (its jump table is built then and kept with the grid's
    workspace). Compiled A* otherwise (weighted cells, 4-connectivity, the hop metric). The
    path's ``planner`` says which ran (``"auto:jps+"``, ``"auto:jps"`` or ``"auto:astar"``).
    JPS and JPS+ expand the same jump points in the same order, so the same query always gets
    the same path, whichever of the two ran.

    Examples
    --------
    >>> import numpy as np
    >>> grid = Grid.from_ascii('''
    ... ....
    ... ....
    ... ''')
    >>> auto(grid, (0, 0), (3, 1)).planner, auto(grid, (0, 0), (3, 1)).planner
    ('auto:jps', 'auto:jps+')
    >>> auto(grid.with_cost(np.full((2, 4), 2.0)), (0, 0), (3, 1)).planner
    'auto:astar'
    """
    moves = moves or Moves()
    if jps_refusal(grid, moves, metric) is None:
        if _jps_plus_refusal(grid, moves) is None:
            ws = workspace(grid)
            with ws.lock:
                ws.auto_queries += 1
                repeated = ws.jump_table is not None or ws.auto_queries >= JPS_PLUS_FROM_QUERY
            if repeated:
                return _jps_plus(grid, start, goal, moves, "auto:jps+")
        return _jps(grid, start, goal, moves, "auto:jps")
    return _astar(grid, start, goal, moves, metric, "auto:astar")


def one_to_many(
    grid: Grid,
    source: Cell,
    targets: Sequence[Cell],
    *,
    moves: Moves | None = None,
    metric: Metric = "octile",
    toward_source: bool = False,
) -> ManyPaths:
    """Optimal costs and paths from one cell to many with a single search.

    For dispatch: search once from the fire and rank every vehicle by the cost of its path.
    The search is A* toward the nearest target not yet reached, re-aimed each time one is
    reached, so it stops as soon as the last reachable target is settled.

    Parameters
    ----------
    grid : Grid
        The map; traversal costs are honoured.
    source : (x, y)
        The cell searched from (a fire).
    targets : sequence of (x, y)
        The cells to reach (vehicles); repeats are allowed.
    moves, metric
        As :func:`planners.astar`.
    toward_source : bool
        Paths and costs from each target to the source (what a vehicle driving to the fire
        pays; on a weighted grid this differs from the reverse direction).

    Returns
    -------
    ManyPaths
        A cost and a path per target (``inf`` and None for an unreachable one).

    Raises
    ------
    OutOfGridError, BlockedCellError
        When the source or any target cannot be used.
    ValueError
        When ``targets`` is empty.

    Examples
    --------
    >>> grid = Grid.from_ascii('''
    ... .#...
    ... .#.#.
    ... ...#.
    ... ''')
    >>> r = one_to_many(grid, (0, 2), [(2, 2), (4, 0), (0, 0)])
    >>> [round(c, 3) for c in r.costs], r.nearest()
    ([6.0, 10.0, 2.0], 2)
    """
    if not targets:
        raise ValueError("one_to_many needs at least one target")
    moves = moves or Moves()
    grid.check_endpoint("source", source)
    cells = tuple((int(x), int(y)) for x, y in targets)
    for cell in cells:
        grid.check_endpoint("target", cell)
    ws = workspace(grid)
    off, ox, oy = ws.moves_table(moves)
    base = ws.base(moves, metric)
    s = ws.index(source)
    flat_targets = np.array([ws.index(c) for c in cells], dtype=np.int64)
    use_jps = not toward_source and jps_refusal(grid, moves, metric) is None
    with scratch(ws) as sc:
        gen = sc.next_gen()
        sc.goalmark[flat_targets] = 1
        try:
            if use_jps:
                _settled, expanded = kn.jps_many_kernel(
                    ws.blocked, ws.W, s, flat_targets, sc.goalmark, moves.corner_cutting,
                    sc.g, sc.seen, sc.closed, sc.parent, gen,
                )  # fmt: skip
            else:
                _settled, expanded = kn.astar_kernel(
                    ws.blocked, ws.enter, ws.weighted and metric != "hops", toward_source, ws.W,
                    s, flat_targets, sc.goalmark, off, ox, oy, base, len(off),
                    moves.corner_cutting, heuristic_mode(moves, metric), sc.g, sc.seen,
                    sc.closed, sc.parent, gen,
                )  # fmt: skip
        finally:
            sc.goalmark[flat_targets] = 0
        costs: list[float] = []
        flats: list[IntArray | None] = []
        for t in flat_targets.tolist():
            if sc.closed[t] == gen:
                costs.append(float(sc.g[t]))
                flat = kn.trace(sc.parent, s, t)
                flats.append(kn.fill_segments(flat, ws.W) if use_jps else flat)
            else:
                costs.append(math.inf)
                flats.append(None)
    paths: list[Path | None] = []
    for cell, flat in zip(cells, flats, strict=True):
        if flat is None:
            paths.append(None)
            continue
        if toward_source:
            flat = flat[::-1].copy()
            a, b = cell, source
        else:
            a, b = source, cell
        paths.append(
            build_path(
                ws,
                flat,
                start=a,
                goal=b,
                moves=moves,
                metric=metric,
                planner="one-to-many",
                expanded=expanded,
            )
        )
    return ManyPaths(
        source=source, targets=cells, costs=tuple(costs), paths=tuple(paths),
        expanded=int(expanded),
    )  # fmt: skip
