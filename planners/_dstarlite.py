"""D* Lite: incremental replanning when cells change under a moving vehicle.

Koenig and Likhachev, "D* Lite", AAAI 2002 (figure 3, the optimised version). The search runs
backwards from the goal, so when a fire or a fallen tree changes some cells only the part of
the search those changes touch is repaired, and a vehicle that has moved keeps its search by
adding ``h(s_last, s_start)`` to ``km`` instead of starting over. Names follow the paper:
``g``, ``rhs``, ``km``, ``calculate_key``, ``update_vertex``, ``compute_shortest_path``.

The state lives in arrays over the padded grid and the inner loops are compiled
(``_kernels.py``); the open list is an indexed binary heap, since D* Lite removes and re-keys
vertices in place. A cell change re-evaluates ``rhs`` of the cell and its eight neighbours:
those are the vertices whose outgoing moves (entering the cell, or passing its corner under
the no-corner-cutting rule) can change cost.

Cells made dearer after a fresh search are not repaired at all: the search's cost-to-goal is
still a lower bound, so the next path is a search from the vehicle guided by it that stops
where the old path to the goal is intact (``_kernels.reuse_jps`` on a uniform 8-connected
grid, ``_kernels.reuse_search``, A*, elsewhere). That is what makes a cut far from the vehicle
cheap, where D* Lite's repair re-raises and lowers everything behind the cut (as costly as a
new search). A cell made cheaper hands the whole change to D* Lite.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping

import numpy as np

from planners import _kernels as kn
from planners._errors import BlockedCellError, NoPathError, OutOfGridError
from planners._fast import IntArray, Scratch, Workspace, build_path, heuristic_mode, scratch
from planners._grid import Cell, Grid
from planners._moves import Metric, Moves
from planners._path import Path

# When D* Lite repairs (a change that made a cell cheaper), it searches afresh instead when the
# cells the change makes dearer weigh more than this in all (each weighs how far back toward
# the goal it lies: see update_cells). Measured on the 512 x 512 replanning benchmark: one cut
# anywhere on the path, or 20 within 30 cells ahead of the vehicle, repair 10-25x faster than
# a fresh search; 5 or 20 cuts spread over the whole path repair no faster than a fresh
# search, or slower (0.7x).
FRESH_SEARCH_WEIGHT = 1.5


class DStarLite:
    """An incremental planner from a (moving) start to a fixed goal over changing cells.

    Parameters
    ----------
    grid : Grid
        The initial map; its blocked cells and traversal costs are copied, the Grid itself is
        never changed.
    start, goal : (x, y)
        Canonical cells.
    moves : Moves, optional
        The move rule (8-connected, no corner cutting by default).
    metric : {"octile", "hops"}
        What the path minimises (``"hops"`` ignores traversal costs, as A* does).

    Raises
    ------
    OutOfGridError, BlockedCellError
        When the start or goal cannot be used.

    Examples
    --------
    >>> grid = Grid.from_ascii('''
    ... .....
    ... .....
    ... .....
    ... ''')
    >>> d = DStarLite(grid, (0, 1), (4, 1))
    >>> d.path().hops
    4
    >>> d.update_cells({(2, 0): math.inf, (2, 1): math.inf})
    >>> d.path().cells
    ((0, 1), (1, 2), (2, 2), (3, 2), (4, 1))
    """

    def __init__(
        self,
        grid: Grid,
        start: Cell,
        goal: Cell,
        *,
        moves: Moves | None = None,
        metric: Metric = "octile",
    ) -> None:
        grid.check_endpoint("start", start)
        grid.check_endpoint("goal", goal)
        self.moves = moves or Moves()
        self.metric: Metric = metric
        self._grid = grid
        # A private workspace: the replanner's cells change, a shared one's never do.
        ws = Workspace(grid)
        # While every free cell costs 1 the reusing search need not read ``enter``.
        self._uniform = metric == "hops" or not ws.weighted
        # JPS prunes only where every move costs its length: free cells all 1, 8 moves.
        self._octile8 = metric == "octile" and self.moves.connectivity == 8
        if self._uniform:
            ws.enter = np.ones(ws.blocked.shape[0], dtype=np.float64)
        # Costs may change from here on, so every move is charged from ``enter``.
        ws.weighted = True
        self._ws = ws
        self._off, self._ox, self._oy = ws.moves_table(self.moves)
        self._base = ws.base(self.moves, metric)
        self._hmode = heuristic_mode(self.moves, metric)
        n = ws.blocked.shape[0]
        self.g = np.full(n, math.inf)
        self.rhs = np.full(n, math.inf)
        self._k1 = np.zeros(n)
        self._k2 = np.zeros(n)
        self._pos = np.full(n, -1, dtype=np.int32)
        self._heap = np.empty(n, dtype=np.int32)
        self._size = np.zeros(1, dtype=np.int64)
        self.km = 0.0
        self.s_start = ws.index(start)
        self.s_last = self.s_start
        self.s_goal = ws.index(goal)
        self.expanded = 0
        self.fresh_searches = 0
        self.reused = 0
        # The start and cost of the last fresh search while its g still bounds the cost-to-goal
        # from below (no repair since); the cells made dearer since, not yet told to D* Lite;
        # the reusing search's last answer.
        self._field: tuple[int, float] | None = None
        self._fresh_expanded = 0
        self._loose = False
        self._pending: list[int] = []
        self._answer: tuple[int, float, IntArray] | None = None
        self._last_path: IntArray = np.empty(0, dtype=np.int64)  # the last one given, flat
        self._initialize()

    def _initialize(self) -> None:
        """The paper's Initialize() and first ComputeShortestPath(), from the current start."""
        self.g[:] = math.inf
        self.rhs[:] = math.inf
        self._pos[:] = -1
        self._size[0] = 0
        self.km = 0.0
        self.s_last = self.s_start
        self.rhs[self.s_goal] = 0.0
        kn._kset(self._heap, self._pos, self._k1, self._k2, self._size, self.s_goal,
                *self.calculate_key(self.s_goal))  # fmt: skip
        self.fresh_searches += 1
        self._fresh_expanded = self.compute_shortest_path()
        self._field = (self.s_start, float(self.rhs[self.s_start]))
        self._loose = False
        self._pending.clear()
        self._answer = None

    # -- the paper's procedures ------------------------------------------------------------

    def _h(self, a: int, b: int) -> float:
        W = self._ws.W
        return kn.H_SCALE * float(kn._h(self._hmode, a % W, a // W, b % W, b // W))

    def calculate_key(self, s: int) -> tuple[float, float]:
        m = min(self.g[s], self.rhs[s])
        return (m + self._h(self.s_start, s) + self.km, m)

    def compute_shortest_path(self) -> int:
        """Repair the search until the start is consistent; returns the vertices expanded."""
        ws = self._ws
        n = kn.dstar_compute_shortest_path(
            ws.blocked, ws.enter, ws.W, self._off, self._ox, self._oy, self._base,
            len(self._off), self.moves.corner_cutting, self._hmode, self.g, self.rhs,
            self._heap, self._pos, self._k1, self._k2, self._size, self.s_start, self.s_goal,
            self.km,
        )  # fmt: skip
        self.expanded += int(n)
        return int(n)

    # -- what a vehicle calls --------------------------------------------------------------

    @property
    def start(self) -> Cell:
        return self._cell(self.s_start)

    @property
    def goal(self) -> Cell:
        return self._cell(self.s_goal)

    def _cell(self, i: int) -> Cell:
        return (i % self._ws.W - 1, i // self._ws.W - 1)

    def move_to(self, cell: Cell) -> None:
        """The vehicle is now at ``cell``: later changes are keyed from there.

        Raises
        ------
        OutOfGridError, BlockedCellError
            When the vehicle cannot be there.
        """
        self._check(cell, "start")
        s = self._ws.index(cell)
        if self._ws.blocked[s]:
            raise BlockedCellError(role="start", cell=cell)
        self.s_start = s

    def _check(self, cell: Cell, role: str) -> None:
        g = self._grid
        if not g.in_bounds(cell):
            raise OutOfGridError(role=role, cell=cell, width=g.width, height=g.height)

    def update_cells(self, changes: Mapping[Cell, float]) -> None:
        """Give cells new traversal costs (``inf`` blocks, 1 frees a cell).

        Cells made dearer since the last fresh search are only recorded: the next
        :attr:`cost` or :meth:`path` searches from the vehicle with that search's
        cost-to-goal, which still bounds the new one from below, and stops where the old path
        to the goal is intact (``reused`` counts these searches). When one expands more than
        the fresh search did, the bound has grown loose: the next change searches afresh.

        A change that makes a cell cheaper is handed to D* Lite with the recorded ones. Its
        search is rooted at the goal, so a cell made dearer near the goal invalidates the
        costs of everything behind it, and D* Lite's repair of a large invalidated region
        costs more than searching it afresh. Each cell made dearer whose cost-to-goal ``g``
        is below the start's weighs ``1 - g(cell) / g(start)`` (near the vehicle: about 0;
        beside the goal: about 1); when the weights sum to more than
        ``FRESH_SEARCH_WEIGHT`` the search starts over from the current start instead of
        repairing (``fresh_searches`` counts the searches from scratch, the first included).
        Either way the result is the optimum.

        Parameters
        ----------
        changes : mapping of (x, y) to cost
            Each cost is at least 1 or ``inf``.

        Raises
        ------
        OutOfGridError
            When a cell is not on the grid.
        ValueError
            When a cost is below 1 or not a number.
        """
        ws = self._ws
        hops = self.metric == "hops"
        for cell, cost in changes.items():
            self._check(cell, "changed cell")
            c = float(cost)
            if math.isnan(c) or c < 1.0:
                raise ValueError(f"cost {cost} of cell {cell} must be >= 1 or inf")
        changed: list[int] = []
        dearer: list[int] = []
        cheaper = False
        for cell, cost in changes.items():
            i = ws.index(cell)
            c = float(cost)
            old = math.inf if ws.blocked[i] else 1.0 if hops else float(ws.enter[i])
            new = math.inf if math.isinf(c) else 1.0 if hops else c
            if new > old:
                dearer.append(i)
            cheaper = cheaper or new < old
            ws.blocked[i] = math.isinf(c)
            if not hops:
                ws.enter[i] = c
                self._uniform = self._uniform and (c == 1.0 or math.isinf(c))
            changed.append(i)
        self._answer = None
        if self._field is not None and not cheaper:
            if self._loose:
                self._initialize()
                return
            self._pending += dearer
            return
        dearer = list(dict.fromkeys(self._pending + dearer))  # a cell made dearer twice weighs once
        self._pending.clear()
        self._repair(changed + dearer, dearer)

    def _repair(self, changed: list[int], dearer: list[int]) -> None:
        """D* Lite's own update of the vertices around the ``changed`` cells, or a fresh
        search."""
        ws = self._ws
        g_start = float(self.g[self.s_start])
        if math.isfinite(g_start):
            weight = sum(1.0 - float(self.g[i]) / g_start for i in dearer if self.g[i] < g_start)
            if weight > FRESH_SEARCH_WEIGHT:
                self._initialize()
                return
        self._field = None
        self.km += self._h(self.s_last, self.s_start)
        self.s_last = self.s_start
        touched = {i + int(o) for i in changed for o in self._off} | set(changed)
        for u in sorted(touched):
            if u != self.s_goal:
                self.rhs[u] = kn.dstar_rhs(
                    ws.blocked, ws.enter, ws.W, u, self._off, self._ox, self._oy, self._base,
                    len(self._off), self.moves.corner_cutting, self.g,
                )  # fmt: skip
            kn.dstar_update_vertex(
                u, self.g, self.rhs, self._heap, self._pos, self._k1, self._k2, self._size,
                self.s_start, self.km, self._hmode, ws.W,
            )  # fmt: skip
        self.compute_shortest_path()

    def _reuse(self) -> tuple[float, IntArray] | None:
        """The cost and flat path from the current start while cells made dearer since the
        last fresh search are pending (None when there are none)."""
        if not self._pending or self._field is None:
            return None
        answer = self._answer
        if answer is not None and answer[0] == self.s_start:
            return answer[1], answer[2]
        s0, cstar = self._field
        if self._ws.blocked[self.s_start] or self._ws.blocked[self.s_goal]:
            return math.inf, np.empty(0, dtype=np.int64)  # as D* Lite's rhs says then
        with scratch(self._ws) as sc:
            gen = sc.next_gen()
            if self._uniform and self._octile8:  # JPS prunes where every move costs its length
                cost, flat, n = self._reuse_jps(sc, gen, s0, cstar)
            else:
                cost, flat, n = self._reuse_astar(sc, gen, s0, cstar)
        self.expanded += n
        self._loose = self._loose or n > self._fresh_expanded
        self.reused += 1
        self._answer = (self.s_start, cost, flat)
        return cost, flat

    def _reuse_astar(
        self, sc: Scratch, gen: int, s0: int, cstar: float
    ) -> tuple[float, IntArray, int]:
        ws = self._ws
        v, n, tail = kn.reuse_search(
            ws.blocked, ws.enter, not self._uniform, ws.W, self._off, self._ox, self._oy,
            self._base, len(self._off), self.moves.corner_cutting, self._hmode, self.g, s0,
            cstar, self.s_start, self.s_goal, self._last_path, sc.g, sc.seen, sc.closed,
            sc.parent, sc.stamp, gen,
        )  # fmt: skip
        if v < 0 or tail.shape[0] == 0:
            return math.inf, np.empty(0, dtype=np.int64), int(n)
        head = kn.trace(sc.parent, self.s_start, v)
        return float(sc.g[v] + self.g[v]), np.concatenate((head, tail[1:])), int(n)

    def _reuse_jps(
        self, sc: Scratch, gen: int, s0: int, cstar: float
    ) -> tuple[float, IntArray, int]:
        ws = self._ws
        points, n, rest = kn.reuse_jps(
            ws.blocked, ws.enter, ws.W, self._off, self._ox, self._oy, self._base,
            len(self._off), self.moves.corner_cutting, self.g, s0, cstar, self.s_start,
            self.s_goal, self._last_path, sc.g, sc.seen, sc.closed, sc.parent, sc.goalmark, gen,
        )  # fmt: skip
        if points.shape[0] == 0:
            return math.inf, points, int(n)
        end = int(points[-1])
        flat = np.concatenate((kn.fill_segments(points, ws.W), rest))
        return float(sc.g[end] + self.g[end]), flat, int(n)

    def block(self, cells: Iterable[Cell]) -> None:
        """Make ``cells`` obstacles (a fire, a fallen tree): :meth:`update_cells` with ``inf``."""
        self.update_cells(dict.fromkeys(cells, math.inf))

    @property
    def cost(self) -> float:
        """The optimal cost from the current start to the goal (``inf`` when cut off)."""
        reused = self._reuse()
        return float(self.rhs[self.s_start]) if reused is None else reused[0]

    def path(self) -> Path:
        """The optimal path from the current start to the goal on the current cells.

        Raises
        ------
        BlockedCellError
            When the start or the goal has been blocked.
        NoPathError
            When the goal cannot be reached.
        """
        ws = self._ws
        start, goal = self.start, self.goal
        if ws.blocked[self.s_start]:
            raise BlockedCellError(role="start", cell=start)
        if ws.blocked[self.s_goal]:
            raise BlockedCellError(role="goal", cell=goal)
        reused = self._reuse()
        cost, flat = (float(self.rhs[self.s_start]), None) if reused is None else reused
        if not math.isinf(cost) and flat is None:
            flat = kn.dstar_path(
                ws.blocked, ws.enter, ws.W, self.s_start, self.s_goal, self._off, self._ox,
                self._oy, self._base, len(self._off), self.moves.corner_cutting, self.g,
            )  # fmt: skip
        if flat is None or flat.shape[0] == 0:
            raise NoPathError(start=start, goal=goal, planner="dstarlite", expanded=self.expanded)
        self._last_path = flat
        return build_path(
            ws, flat, start=start, goal=goal, moves=self.moves, metric=self.metric,
            planner="dstarlite", expanded=self.expanded,
        )  # fmt: skip


def dstarlite(
    grid: Grid, start: Cell, goal: Cell, *, moves: Moves | None = None, metric: Metric = "octile"
) -> Path:
    """The optimal path from a fresh :class:`DStarLite` search (its first plan).

    Examples
    --------
    >>> grid = Grid.from_ascii('''
    ... ...
    ... .#.
    ... ...
    ... ''')
    >>> round(dstarlite(grid, (0, 0), (2, 2)).cost, 3)
    4.0
    """
    return DStarLite(grid, start, goal, moves=moves, metric=metric).path()
