"""A* and Dijkstra on the grid: the exact reference every other planner is measured against.

Hart, Nilsson and Raphael, "A Formal Basis for the Heuristic Determination of Minimum Cost
Paths", IEEE Trans. SSC 4(2), 1968. The heuristic is the octile distance (Manhattan when
4-connected; Chebyshev for the hop metric), which never overestimates because every cell costs
at least 1, so the first time the goal leaves the open list its cost is optimal. Dijkstra is the
same search with ``h = 0``.

The search runs on a copy of the grid padded with one ring of blocked cells, so a neighbour
never needs a bounds check, and on flat indices, so the open list holds plain ints. Heap entries
are ``(f, h, count, index)``: among equal ``f`` the entry nearer the goal wins (ties toward larger
``g``), then insertion order, so the same input always gives the same path.
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Callable

import numpy as np

from planners._errors import NoPathError
from planners._grid import Cell, Grid
from planners._moves import SQRT2, Metric, Moves
from planners._path import Path, make_path


def _heuristic(moves: Moves, metric: Metric) -> Callable[[int, int], float]:
    if metric == "hops":
        if moves.connectivity == 4:
            return lambda dx, dy: float(dx + dy)
        return lambda dx, dy: float(max(dx, dy))
    if moves.connectivity == 4:
        return lambda dx, dy: float(dx + dy)
    return lambda dx, dy: max(dx, dy) + (SQRT2 - 1.0) * min(dx, dy)


def _search(
    grid: Grid,
    start: Cell,
    goal: Cell,
    moves: Moves,
    metric: Metric,
    planner: str,
    *,
    informed: bool,
) -> Path:
    grid.check_endpoint("start", start)
    grid.check_endpoint("goal", goal)
    W = grid.width + 2
    blocked = np.pad(grid.blocked, 1, constant_values=True).ravel().tolist()
    enter: list[float] | None = None
    if grid.cost is not None and metric != "hops":
        padded = np.pad(np.where(grid.blocked, np.inf, grid.cost), 1, constant_values=np.inf)
        enter = padded.ravel().tolist()
    straight = [(dx + dy * W, 1.0, 0, 0) for dx, dy in moves.offsets if dx == 0 or dy == 0]
    diagonal_cost = 1.0 if metric == "hops" else SQRT2
    # A diagonal carries the two orthogonal cells it passes between, for the corner rule.
    diagonal = [(dx + dy * W, diagonal_cost, dx, dy * W) for dx, dy in moves.offsets if dx and dy]
    neighbours = straight + diagonal
    cut = moves.corner_cutting

    s = (start[1] + 1) * W + start[0] + 1
    t = (goal[1] + 1) * W + goal[0] + 1
    gx, gy = goal[0] + 1, goal[1] + 1
    h = _heuristic(moves, metric) if informed else (lambda dx, dy: 0.0)

    g: dict[int, float] = {s: 0.0}
    parent: dict[int, int] = {s: s}
    closed: set[int] = set()
    counter = itertools.count()
    h0 = h(abs(start[0] + 1 - gx), abs(start[1] + 1 - gy))
    heap: list[tuple[float, float, int, int]] = [(h0, h0, next(counter), s)]
    expanded = 0
    while heap:
        _, _, _, u = heapq.heappop(heap)
        if u in closed:
            continue
        closed.add(u)
        expanded += 1
        if u == t:
            break
        gu = g[u]
        for step, base, ox, oy in neighbours:
            v = u + step
            if blocked[v] or v in closed:
                continue
            if ox and not cut and (blocked[u + ox] or blocked[u + oy]):
                continue
            gv = gu + (base if enter is None else base * enter[v])
            if gv < g.get(v, math.inf):
                g[v] = gv
                parent[v] = u
                hv = h(abs(v % W - gx), abs(v // W - gy))
                heapq.heappush(heap, (gv + hv, hv, next(counter), v))
    if t not in closed:
        raise NoPathError(start=start, goal=goal, planner=planner, expanded=expanded)
    cells = [t]
    while cells[-1] != s:
        cells.append(parent[cells[-1]])
    cells.reverse()
    return make_path(
        grid,
        [(i % W - 1, i // W - 1) for i in cells],
        start=start,
        goal=goal,
        moves=moves,
        metric=metric,
        planner=planner,
        expanded=expanded,
    )


def astar(
    grid: Grid, start: Cell, goal: Cell, *, moves: Moves | None = None, metric: Metric = "octile"
) -> Path:
    """The optimal path by A* search.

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
    >>> p = astar(grid, (0, 0), (2, 2))
    >>> p.hops, round(p.cost, 3)
    (4, 4.0)
    """
    return _search(grid, start, goal, moves or Moves(), metric, "astar", informed=True)


def dijkstra(
    grid: Grid, start: Cell, goal: Cell, *, moves: Moves | None = None, metric: Metric = "octile"
) -> Path:
    """The optimal path by Dijkstra's algorithm (A* without a heuristic).

    Parameters and errors are those of :func:`astar`.

    Examples
    --------
    >>> grid = Grid.from_ascii('''
    ... ....
    ... ....
    ... ''')
    >>> dijkstra(grid, (0, 0), (3, 1)).cells
    ((0, 0), (1, 0), (2, 0), (3, 1))
    """
    return _search(grid, start, goal, moves or Moves(), metric, "dijkstra", informed=False)
