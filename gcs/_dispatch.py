"""Which vehicle goes to which fire, and by which path.

Three steps, each a pure function over frozen values:

1. :func:`planning_grid` -- the map as a UGV must see it now: burning cells blocked, cells next
   to a fire and the rest of its sensors' alert area (about to burn: *warm*)
   ``near_fire_cost`` times as costly, obstacles learnt during the run blocked.
2. :func:`approach` -- the planned path from a vehicle to a fire. A UGV cannot drive into a
   burning cell, so it drives to an *approach cell*: a free cell next to the fire (its burning
   cells as estimated from the alerts, not the alert area), from which its pump reaches it.
   The approach cell tried first is the one of the fire's free neighbours nearest to the
   vehicle in octile distance; if the vehicle's region of the map does not hold it (a wall
   between), the nearest one it does hold; when it holds none the fire is unreachable from
   there.
3. The assignment rule, one replaceable function ``AssignmentRule(DispatchProblem) ->
   tuple[Assignment, ...]``. The default, :func:`nearest_by_path_cost`, is greedy on planned
   path cost: of all (idle vehicle, waiting fire) pairs it takes the cheapest, removes both,
   and repeats -- so several vehicles go to several fires at once (the thesis's multiple
   actors, ch. 4.6), each fire gets the vehicle that reaches it soonest by road rather than
   the one nearest as the crow flies, and ties go to the older fire, then the lower system id.
   It plans lazily (cheapest lower bound first), so a far vehicle is not planned for when a
   near one is already known to be cheaper. A fire left without a vehicle then (none idle, or
   none idle reaches it) takes one re-pointed from a fire that keeps another (initial attack,
   :class:`Busy`).

A large fire takes more than one vehicle. :func:`vehicles_wanted` is the rule: one vehicle for
every ``cells_per_vehicle`` burning cells (what one pump covers from the fire's edge), rounded
up; ground control counts the burning cells as :meth:`gcs._incidents.IncidentBook.size`, the
fire's alert area eroded by the reach of one burning cell's alerts (a one-cell fire raises some
21 nodes). The default rule fills those extra places only after every waiting fire has its first
vehicle (a fire nobody fights grows unchecked; one already fought is being held), and it fills
them the same greedy way: of the idle vehicles and the places still open, the cheapest by
planned path first. A vehicle that joins a fire plans to an approach cell at least
:func:`spacing_cells` (Chebyshev) from every approach cell already held on that fire, so each
vehicle works a different part of it and no two ever share a cell; when no free cell of the
fire's edge is that far from the others, there is no part left for another vehicle and none
joins.

:func:`dispatch` puts the three together for one decision round.
"""

from __future__ import annotations

import heapq
import math
import threading
import time
from collections import deque
from collections.abc import Callable, Collection, Iterable, Iterator, Mapping, Sequence
from collections.abc import Set as AbstractSet
from dataclasses import dataclass, field
from itertools import chain
from typing import Generic, TypeVar

import numpy as np
import numpy.typing as npt
from scipy import ndimage

from planners import (
    Grid,
    NoPathError,
    Path,
    PlanningError,
    UnknownPlannerError,
    UnsupportedGridError,
    plan,
)

Cell = tuple[int, int]
K = TypeVar("K")
V = TypeVar("V")

# Entering a cell next to a burning one costs this many times its normal cost: high enough
# that a path skirts a fire by a cell where it can, low enough that the approach cell (always
# next to the fire) stays reachable.
NEAR_FIRE_COST = 10.0

_NEIGHBOURS = tuple((dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if dx or dy)
_SQRT2 = math.sqrt(2.0)


def _ring(cells: Sequence[Cell]) -> set[Cell]:
    own = set(cells)
    return {
        (x + dx, y + dy)
        for x, y in cells
        for dx in (-1, 0, 1)
        for dy in (-1, 0, 1)
        if (dx or dy) and (x + dx, y + dy) not in own
    }


# Cells as one int64 each: x and y, offset to be positive (a ring reaches off the map), in
# 32 bits apiece.
_SHIFT = np.int64(1 << 32)
_OFFSET = np.int64(1 << 30)


def ring_array(cells: Sequence[Cell]) -> npt.NDArray[np.int64]:
    """The cells next to ``cells`` and not among them, as an ``(n, 2)`` array of x, y sorted
    by x then y (the same cells as the set :func:`planning_grid` raises the cost of, off-grid
    ones included). Read-only.

    A fire of 20,000 cells has a ring of thousands; built cell by cell in Python it took tens
    of milliseconds for every vehicle a decision bounded, here a few. The ring of a tuple is
    kept for the last few tuples asked (an incident's cells are a tuple that changes only when
    the fire does): a decision asks for each fire's ring once per vehicle it plans, and at
    forest scale that was 70 ms of a round of 120 (the decision-path benchmark).

    >>> ring_array([(0, 0)]).tolist()
    [[-1, -1], [-1, 0], [-1, 1], [0, -1], [0, 1], [1, -1], [1, 0], [1, 1]]
    """
    if isinstance(cells, tuple) and (ring := _RINGS.get(cells)) is not None:
        return ring
    fire = cell_array(cells) + _OFFSET
    own = fire[:, 0] * _SHIFT + fire[:, 1]
    around = np.concatenate([own + (dx * _SHIFT + dy) for dx, dy in _NEIGHBOURS])
    keys = np.setdiff1d(around, own)  # sorted and unique
    made = np.stack([keys // _SHIFT - _OFFSET, keys % _SHIFT - _OFFSET], axis=1)
    made.setflags(write=False)
    if isinstance(cells, tuple):
        _RINGS.put(cells, made)
    return made


def cell_array(cells: Collection[Cell]) -> npt.NDArray[np.int64]:
    """``cells`` as an ``(n, 2)`` array of x, y: read from one flat iterator, twice as fast as
    ``np.array`` of the tuples (a 20,000-cell alert area: about 1.5 ms against 3).

    >>> cell_array([(1, 2), (3, 4)]).tolist(), cell_array([]).shape
    ([[1, 2], [3, 4]], (0, 2))
    """
    flat = np.fromiter(chain.from_iterable(cells), dtype=np.int64, count=2 * len(cells))
    return flat.reshape(-1, 2)


class _Recent(Generic[K, V]):
    """The values of the last ``size`` keys asked, found by the key's identity (a frozen grid,
    a fire's cells tuple: equal ones may be different fires' or maps'), the one asked again
    moved to the front; shared by ground control's loop and its planning thread."""

    def __init__(self, size: int) -> None:
        self._kept: deque[tuple[K, V]] = deque(maxlen=size)
        self._lock = threading.Lock()

    def get(self, key: K) -> V | None:
        with self._lock:
            for i, (kept, value) in enumerate(self._kept):
                if kept is key:
                    if i:
                        del self._kept[i]
                        self._kept.appendleft((kept, value))
                    return value
        return None

    def put(self, key: K, value: V) -> None:
        with self._lock:
            self._kept.appendleft((key, value))


_RINGS: _Recent[tuple[Cell, ...], npt.NDArray[np.int64]] = _Recent(64)


def _octiles(start: Cell, xy: npt.NDArray[np.int64]) -> npt.NDArray[np.float64]:
    # The same operations as planners.octile, so ties break the same way.
    dx, dy = np.abs(xy[:, 0] - start[0]), np.abs(xy[:, 1] - start[1])
    return np.maximum(dx, dy) + (_SQRT2 - 1.0) * np.minimum(dx, dy)


def _free_ring(grid: Grid, fire: Sequence[Cell], start: Cell) -> list[Cell]:
    """The fire's free neighbours, nearest to ``start`` (octile) first, ties by x then y."""
    xy = ring_array(fire)
    x, y = xy[:, 0], xy[:, 1]
    inside = (x >= 0) & (x < grid.width) & (y >= 0) & (y < grid.height)
    xy = xy[inside]
    xy = xy[~grid.blocked[xy[:, 1], xy[:, 0]]]
    order = np.lexsort((xy[:, 1], xy[:, 0], _octiles(start, xy)))
    return [(int(a), int(b)) for a, b in xy[order].tolist()]


def region_labels(grid: Grid) -> npt.NDArray[np.int32]:
    """The 4-connected regions of ``grid``'s free cells (0 where blocked), kept for the grids
    asked last (the one asked again moves to the front: the escape map, asked by every
    decision, stays while each decision's short-lived grids come and go): one pass in C over a
    million cells (about 20 ms) where flooding the vehicle's region in Python took seconds."""
    if (labels := _LABELS.get(grid)) is not None:
        return labels
    found, _count = ndimage.label(~grid.blocked)  # scipy's default structure: 4-connected
    made: npt.NDArray[np.int32] = np.asarray(found, dtype=np.int32)
    _LABELS.put(grid, made)
    return made


_LABELS: _Recent[Grid, npt.NDArray[np.int32]] = _Recent(8)

# The planners a uniform grid with the fire's edge blocked is offered to (dispatch's first
# try), and the one that plans on it: JPS, not JPS+ (``auto`` takes JPS+ from a grid's second
# query and builds its jump table over the whole map, for a grid that lives one decision).
UNIFORM_FIRST = frozenset({"auto", "jps", "jps+"})
# The planners that find a path whenever one exists (an 8-connected path without corner cutting
# exists exactly when the cells are 4-connected): for them a fire in a vehicle's region is not
# unreachable, no plan needed.
COMPLETE = frozenset({"astar", "dijkstra", "astar-numba", "auto", "jps", "jps+"})
UNIFORM_PLANNER = "jps"


def open_around(uniform: Grid, grid: Grid, cells: Sequence[Cell]) -> Grid:
    """``uniform`` with every cell within ``ESCAPE_RADIUS`` of each of ``cells`` that ``grid``
    has free made passable (the cells themselves too); ``uniform`` itself when none was blocked.

    >>> fm = FireMap(Grid.from_ascii("......\\n......"))
    >>> _ = fm.update({(5, 0)}, set())
    >>> open_around(fm.uniform(), fm.grid(), [(2, 0)]).is_free((4, 0))
    True
    >>> open_around(fm.uniform(), fm.grid(), [(0, 0)]) is fm.uniform()
    True
    """
    r = ESCAPE_RADIUS
    occupied = None
    for cx, cy in cells:
        y0, y1 = max(0, cy - r), min(grid.height, cy + r + 1)
        x0, x1 = max(0, cx - r), min(grid.width, cx + r + 1)
        if y0 >= y1 or x0 >= x1:
            continue
        opening = uniform.blocked[y0:y1, x0:x1] & ~grid.blocked[y0:y1, x0:x1]
        if 0 <= cx < grid.width and 0 <= cy < grid.height:
            opening[cy - y0, cx - x0] = bool(uniform.blocked[cy, cx])
        if opening.any():
            if occupied is None:
                occupied = uniform.occupied.copy()
            occupied[y0:y1, x0:x1] &= ~opening
    return uniform if occupied is None else Grid(occupied=occupied, georef=uniform.georef)


def open_edge(uniform: Grid, grid: Grid, fire: Sequence[Cell], warm: Sequence[Cell] = ()) -> Grid:
    """``uniform`` (:meth:`FireMap.uniform`) with the edge of ``fire`` and its ``warm`` cells
    passable again where ``grid`` (the planning grid) has them free: the approach cells of the
    fire a vehicle is sent to and the way to them through its alert area, while the edges of
    every other fire stay blocked.

    >>> base = Grid.from_ascii(".....\\n.....\\n.....")
    >>> fm = FireMap(base)
    >>> _ = fm.update({(0, 1), (4, 1)}, set())
    >>> u = fm.uniform()
    >>> u.is_free((1, 1)), u.is_free((3, 1))
    (False, False)
    >>> g = open_edge(u, fm.grid(), [(4, 1)])
    >>> g.is_free((1, 1)), g.is_free((3, 1)), g.is_free((4, 1)), g.uniform
    (False, True, False, True)
    """
    xy = ring_array(fire)
    if len(warm):
        xy = np.concatenate([xy, cell_array(warm)])
    x, y = xy[:, 0], xy[:, 1]
    inside = (x >= 0) & (x < grid.width) & (y >= 0) & (y < grid.height)
    x, y = x[inside], y[inside]
    free = ~grid.blocked[y, x]
    occupied = uniform.occupied.copy()
    occupied[y[free], x[free]] = False
    return Grid(occupied=occupied, georef=uniform.georef)


def planning_grid(
    base: Grid,
    burning: set[Cell],
    obstacles: frozenset[Cell] | set[Cell] = frozenset(),
    *,
    near_fire_cost: float = NEAR_FIRE_COST,
    warm: set[Cell] | frozenset[Cell] = frozenset(),
) -> Grid:
    """The map a UGV plans on: ``burning`` and ``obstacles`` blocked, the fire's edge and the
    ``warm`` cells (about to burn: the alert area around a fire) costly.

    Examples
    --------
    >>> g = planning_grid(Grid.from_ascii('''
    ... ....
    ... ....
    ... '''), {(0, 0)}, warm={(3, 0)})
    >>> g.is_free((0, 0)), g.cell_cost((1, 1)), g.cell_cost((3, 1)), g.cell_cost((3, 0))
    (False, 10.0, 1.0, 10.0)
    """
    cost = np.ones(base.occupied.shape) if base.cost is None else np.array(base.cost)
    for x, y in _ring(sorted(burning)) | (set(warm) - set(burning)):
        if base.in_bounds((x, y)):
            cost[y, x] *= near_fire_cost
    blocked = base.blocked.copy()  # obstacles and cells a cost of inf blocks
    for x, y in burning | obstacles:
        if base.in_bounds((x, y)):
            blocked[y, x] = True
    return Grid(occupied=blocked, cost=cost, georef=base.georef)


class FireMap:
    """:func:`planning_grid` and the escape grid, kept up to date cell by cell.

    Two layers of fire: the cells that burn (blocked) and the *warm* ones, the alert area
    around them (costly, as the fire's edge is): ground control knows a fire from its sensors'
    alerts, and a node alerts to a fire a few cells away (:class:`gcs._incidents.BurningArea`).

    At forest scale (a million cells, tens of thousands burning) building the planning grid
    from every burning cell took 0.1-0.4 s a decision, and every decision changes the fire.
    The map keeps the burning cells, the obstacles and, for every cell, how many of its eight
    neighbours burn; :meth:`update` applies only what changed since the last call (a set
    difference and a scatter of the changed cells), and :meth:`grid` builds the frozen
    :class:`Grid` from those arrays with whole-array operations, once per change. The grid is
    the same as :func:`planning_grid` of the same cells (a test holds them equal).

    Not thread-safe: ground control updates and reads it on its event loop, and hands the
    frozen grids it returns to its planning thread.

    Examples
    --------
    >>> base = Grid.from_ascii("....\\n....")
    >>> fm = FireMap(base)
    >>> fm.update({(0, 0)}, set())
    True
    >>> fm.grid().is_free((0, 0)), fm.grid().cell_cost((1, 1)), fm.update({(0, 0)}, set())
    (False, 10.0, False)
    """

    def __init__(self, base: Grid, *, near_fire_cost: float = NEAR_FIRE_COST) -> None:
        self.base = base
        self.near_fire_cost = near_fire_cost
        shape = base.occupied.shape
        self._cost = np.ones(shape) if base.cost is None else np.array(base.cost)
        self._obstacle = np.zeros(shape, dtype=np.bool_)
        # One cell wider on every side: a cell just off the map (a sensor's report is
        # checked against the map, a test's need not be) still raises its neighbours' cost.
        padded = (shape[0] + 2, shape[1] + 2)
        self._burning = np.zeros(padded, dtype=np.bool_)
        self._near = np.zeros(padded, dtype=np.int8)  # burning neighbours, 0-8
        self._warm = np.zeros(padded, dtype=np.bool_)
        self._burning_set: set[Cell] = set()
        self._warm_set: set[Cell] = set()
        self._obstacle_set: set[Cell] = set()
        self._grid: Grid | None = None
        self._uniform: Grid | None = None
        self._passable: Grid | None = None
        self._escape: Grid | None = None

    def update(
        self,
        burning: set[Cell] | frozenset[Cell],
        obstacles: Iterable[Cell],
        *,
        warm: set[Cell] | frozenset[Cell] = frozenset(),
    ) -> bool:
        """Make the map hold exactly these burning cells, obstacles and warm cells; True when
        it changed."""
        # Only the difference is looked at cell by cell: the sets are tens of thousands.
        obstacles = set(obstacles)
        changed = False
        if obstacles != self._obstacle_set:
            inside = self.base.in_bounds
            self._scatter(self._obstacle, {c for c in obstacles - self._obstacle_set if inside(c)},
                          True)  # fmt: skip
            self._scatter(self._obstacle, {c for c in self._obstacle_set - obstacles if inside(c)},
                          False)  # fmt: skip
            self._obstacle_set = obstacles
            self._escape = None
            self._grid = self._uniform = self._passable = None
            changed = True
        lit, out = burning - self._burning_set, self._burning_set - burning
        hot, cold = warm - self._warm_set, self._warm_set - warm
        return self._change(lit, out, hot, cold) or changed

    def grow(self, burning: Iterable[Cell], warm: Iterable[Cell]) -> bool:
        """Add burning and warm cells (what :meth:`update` would do given the cells held plus
        these, without comparing whole sets); True when the map changed.

        >>> fm = FireMap(Grid.from_ascii("....\\n...."))
        >>> fm.grow({(0, 0)}, {(0, 0), (2, 0)}), fm.grow({(0, 0)}, set())
        (True, False)
        >>> fm.grid().cell_cost((2, 0)), fm.burning
        (10.0, {(0, 0)})
        """
        fresh = {c for c in burning if c not in self._burning_set}
        hot = {c for c in warm if c not in self._warm_set}
        return self._change(fresh, set(), hot, set())

    def _change(
        self, lit: AbstractSet[Cell], out: AbstractSet[Cell], hot: AbstractSet[Cell],
        cold: AbstractSet[Cell],
    ) -> bool:  # fmt: skip
        """Cells that start (``lit``) and stop (``out``) burning, that become (``hot``) and
        stop being (``cold``) warm, each a change to what the map holds; in place, so a sync is
        as cheap as its changes. True when there was any (the grids are then built again)."""
        if not (lit or out or hot or cold):
            return False
        near = self._near_map
        self._burn({c for c in lit if near(c)}, +1)
        self._burn({c for c in out if near(c)}, -1)
        self._burning_set -= out
        self._burning_set |= lit
        for cells, value in ((hot, True), (cold, False)):
            self._scatter(self._warm, {(x + 1, y + 1) for x, y in cells if near((x, y))}, value)
        self._warm_set -= cold
        self._warm_set |= hot
        self._grid = self._uniform = self._passable = None
        return True

    @property
    def burning(self) -> set[Cell]:
        """The burning cells last given to :meth:`update` (the map's own set: do not change it)."""
        return self._burning_set

    def near_fire(self, cell: Cell) -> bool:
        """Does ``cell`` burn, or a neighbour of it, or is it warm? False off the map."""
        x, y = cell
        if not self.base.in_bounds(cell):
            return False
        at = (y + 1, x + 1)
        return bool(self._burning[at] or self._near[at] or self._warm[at])

    def grid(self, also_burning: Iterable[Cell] = ()) -> Grid:
        """The planning grid of the cells last given to :meth:`update` (and ``also_burning``,
        not kept: a grid built for the one call)."""
        extra = {c for c in set(also_burning) - self._burning_set if self._near_map(c)}
        if not extra:
            if self._grid is None:
                self._grid = self._build(self._burning, self._near, self._warm, self._obstacle)
            return self._grid
        burning, near = self._burning.copy(), self._near.copy()
        xs, ys = _columns(extra)
        burning[ys + 1, xs + 1] = True
        _count_neighbours(near, xs + 1, ys + 1, +1)
        return self._build(burning, near, self._warm, self._obstacle)

    def grid_later(self) -> Callable[[], Grid]:
        """A function that builds :meth:`grid` as it is now, from copies of the map's arrays
        (a millisecond): safe to call on a planning thread while the map changes, and only if
        that thread needs the costs (see :func:`dispatch`)."""
        if self._grid is not None:
            ready = self._grid
            return lambda: ready
        burning, near, obstacle = self._burning.copy(), self._near.copy(), self._obstacle.copy()
        warm = self._warm.copy()
        return lambda: self._build(burning, near, warm, obstacle)

    def _near_map(self, cell: Cell) -> bool:
        return -1 <= cell[0] <= self.base.width and -1 <= cell[1] <= self.base.height

    def uniform(self) -> Grid | None:
        """The planning grid with the fire's edge and warm cells **blocked** instead of costly
        (every free cell costs 1), so that JPS runs on it; None when the map has terrain costs
        of its own (a uniform grid would lose them). See :func:`open_edge` and
        :func:`dispatch`."""
        if not self.base.uniform:
            return None
        if self._uniform is None:
            burning, near = self._burning[1:-1, 1:-1], self._near[1:-1, 1:-1]
            warm = self._warm[1:-1, 1:-1]
            blocked = self.base.blocked | burning | self._obstacle | (near > 0) | warm
            self._uniform = Grid(occupied=blocked, georef=self.base.georef)
        return self._uniform

    def passable(self) -> Grid:
        """The planning grid's blocked cells without its costs (cheap to build): for
        :func:`open_edge` and :func:`gcs._replan.path_cut`, which look only at what is blocked."""
        if self._passable is None:
            burning = self._burning[1:-1, 1:-1]
            blocked = self.base.blocked | burning | self._obstacle
            self._passable = Grid(occupied=blocked, georef=self.base.georef)
        return self._passable

    def escape(self) -> Grid:
        """The map without the fire (obstacles blocked, no fire costs): where a vehicle caught
        by the fire may still drive out."""
        if self._escape is None:
            self._escape = Grid(occupied=self.base.blocked | self._obstacle, cost=self._cost,
                                georef=self.base.georef)  # fmt: skip
        return self._escape

    def _build(
        self,
        burning: npt.NDArray[np.bool_],
        near: npt.NDArray[np.int8],
        warm: npt.NDArray[np.bool_],
        obstacle: npt.NDArray[np.bool_],
    ) -> Grid:
        burning, near, warm = burning[1:-1, 1:-1], near[1:-1, 1:-1], warm[1:-1, 1:-1]
        ring = ((near > 0) | warm) & ~burning
        cost = np.where(ring, self._cost * self.near_fire_cost, self._cost)
        blocked = self.base.blocked | burning | obstacle
        return Grid(occupied=blocked, cost=cost, georef=self.base.georef)

    def _burn(self, cells: set[Cell], delta: int) -> None:
        if not cells:
            return
        xs, ys = _columns(cells)
        self._burning[ys + 1, xs + 1] = delta > 0
        _count_neighbours(self._near, xs + 1, ys + 1, delta)

    @staticmethod
    def _scatter(array: npt.NDArray[np.bool_], cells: set[Cell], value: bool) -> None:
        if cells:
            xs, ys = _columns(cells)
            array[ys, xs] = value


def _columns(cells: Collection[Cell]) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]:
    flat = cell_array(cells)
    return flat[:, 0], flat[:, 1]


def _count_neighbours(
    near: npt.NDArray[np.int8], xs: npt.NDArray[np.int64], ys: npt.NDArray[np.int64], delta: int
) -> None:
    h, w = near.shape
    for dx, dy in _NEIGHBOURS:
        nx, ny = xs + dx, ys + dy
        inside = (nx >= 0) & (nx < w) & (ny >= 0) & (ny < h)
        np.add.at(near, (ny[inside], nx[inside]), delta)  # repeats add up


# A burning cell a vehicle drives through to get out of the fire costs this many cells: only
# when there is no other way out.
ESCAPE_COST = 1000.0
# How far around a vehicle burning cells are passable (at ESCAPE_COST): a vehicle the fire has
# closed in on, or that stands in it, must still be able to plan its way out.
ESCAPE_RADIUS = 2


def free_start(grid: Grid, cell: Cell, *, escape: Grid | None = None) -> Grid:
    """The grid with ``cell`` passable: a vehicle standing on a cell can always leave it.

    With ``escape`` (the same map without the fire), every cell within ``ESCAPE_RADIUS`` of
    ``cell`` that only the fire blocks is passable too, at ``ESCAPE_COST``: a vehicle next to
    or in a burning area is not walled in by it.

    >>> g = planning_grid(Grid.from_ascii("...\\n...\\n..."), {(0, 1), (1, 1), (2, 1)})
    >>> free_start(g, (1, 0), escape=Grid.from_ascii("...\\n...\\n...")).is_free((1, 1))
    True
    """
    if not grid.in_bounds(cell):
        return grid
    opened = [] if grid.is_free(cell) else [cell]
    if escape is not None:
        r = ESCAPE_RADIUS
        for y in range(max(0, cell[1] - r), min(grid.height, cell[1] + r + 1)):
            for x in range(max(0, cell[0] - r), min(grid.width, cell[0] + r + 1)):
                if (x, y) != cell and not grid.is_free((x, y)) and escape.is_free((x, y)):
                    opened.append((x, y))
    if not opened:
        return grid
    occupied = grid.occupied.copy()
    cost = np.ones(grid.occupied.shape) if grid.cost is None else np.array(grid.cost)
    for x, y in opened:
        occupied[y, x] = False
        if (x, y) == cell:
            if not np.isfinite(cost[y, x]):
                cost[y, x] = 1.0
        else:
            cost[y, x] = ESCAPE_COST
    return Grid(occupied=occupied, cost=cost, georef=grid.georef)


def region(grid: Grid, start: Cell, *, limit: int | None = None) -> set[Cell] | None:
    """The free cells a vehicle at ``start`` can reach; None when there are more than
    ``limit`` (the flood stops there, so a bounded call is cheap).

    Without corner cutting a diagonal move needs both orthogonal neighbours free, so an
    8-connected path exists exactly when a 4-connected one does: a 4-neighbour flood fill is
    the vehicle's region.

    >>> g = Grid.from_ascii(".#...\\n.#...")
    >>> sorted(region(g, (0, 0))), region(g, (3, 0), limit=4)
    ([(0, 0), (0, 1)], None)
    """
    if not grid.is_free(start):
        return set()
    if limit is not None:
        settled, found = _region_in_window(grid, start, limit)
        if settled:
            return found
    blocked = grid.blocked
    seen = {start}
    todo = deque([start])
    w, h = grid.width, grid.height
    while todo:
        x, y = todo.popleft()
        for nx, ny in ((x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)):
            if 0 <= nx < w and 0 <= ny < h and (nx, ny) not in seen and not blocked[ny, nx]:
                seen.add((nx, ny))
                if limit is not None and len(seen) > limit:
                    return None
                todo.append((nx, ny))
    return seen


# How far around the start a bounded :func:`region` labels the map first (cells).
_WINDOW = 32


def _region_in_window(grid: Grid, start: Cell, limit: int) -> tuple[bool, set[Cell] | None]:
    """:func:`region` with a ``limit``, settled by labelling the window of ``_WINDOW`` cells
    around ``start`` (a C pass over a few thousand cells; the Python flood of 513 cells took
    2 ms, three times per vehicle and fire at forest scale). Settled with None when the
    start's component in the window already has more than ``limit`` cells, with the component
    when it touches no side of the window inside the map (then it is the whole region); not
    settled when only the flood can tell (it leaves the window with ``limit`` cells or fewer in
    it)."""
    x, y = start
    x0, x1 = max(0, x - _WINDOW), min(grid.width, x + _WINDOW + 1)
    y0, y1 = max(0, y - _WINDOW), min(grid.height, y + _WINDOW + 1)
    labels, _count = ndimage.label(~grid.blocked[y0:y1, x0:x1])  # 4-connected
    mine = labels == labels[y - y0, x - x0]
    if int(mine.sum()) > limit:
        return True, None
    sides = []
    if x0 > 0:
        sides.append(mine[:, 0])
    if x1 < grid.width:
        sides.append(mine[:, -1])
    if y0 > 0:
        sides.append(mine[0, :])
    if y1 < grid.height:
        sides.append(mine[-1, :])
    if any(side.any() for side in sides):
        return False, None
    ys, xs = np.nonzero(mine)
    return True, set(zip((xs + x0).tolist(), (ys + y0).tolist(), strict=True))


# A region of at most this many cells is a pocket: flooding it costs a few milliseconds, far
# less than a search that fails only after exhausting a large map.
POCKET_CELLS = 512


def vehicles_wanted(burning_cells: int, cells_per_vehicle: int) -> int:
    """How many vehicles a fire of ``burning_cells`` cells takes: one per ``cells_per_vehicle``.

    >>> vehicles_wanted(1, 20), vehicles_wanted(20, 20), vehicles_wanted(21, 20)
    (1, 1, 2)
    """
    if cells_per_vehicle < 1:
        raise ValueError(f"cells_per_vehicle must be >= 1, got {cells_per_vehicle}")
    return max(1, math.ceil(burning_cells / cells_per_vehicle))


def cells_per_pump(reach_m: float, cell_size_m: float) -> int:
    """The burning cells one vehicle's pump covers from the fire's edge: half a disc of its
    reach (the other half is the unburnt side it stands on), at least one.

    >>> cells_per_pump(60.0, 10.0), cells_per_pump(3.5, 1.0), cells_per_pump(1.0, 10.0)
    (57, 19, 1)
    """
    if not (reach_m > 0 and cell_size_m > 0):
        raise ValueError(f"reach {reach_m} m and cell size {cell_size_m} m must be > 0")
    return max(1, round(math.pi * (reach_m / cell_size_m) ** 2 / 2))


def spacing_cells(cells_per_vehicle: int) -> int:
    """How far apart (Chebyshev cells) the approach cells of two vehicles on one fire are.

    A vehicle's share of the fire is about a disc of ``cells_per_vehicle`` cells; two such discs
    do not overlap when their centres are two radii apart, ``2 sqrt(c / pi)``.

    >>> spacing_cells(1), spacing_cells(20), spacing_cells(57)
    (2, 5, 9)
    """
    return max(2, round(2 * math.sqrt(cells_per_vehicle / math.pi)))


def _chebyshev(a: Cell, b: Cell) -> int:
    return max(abs(a[0] - b[0]), abs(a[1] - b[1]))


@dataclass(frozen=True, slots=True, kw_only=True)
class NoApproach:
    """Why a vehicle cannot reach a fire."""

    reason: str


def approach(
    grid: Grid,
    start: Cell,
    fire: Sequence[Cell],
    *,
    planner: str,
    escape: Grid | None = None,
    apart_from: Sequence[Cell] = (),
    spacing: int = 1,
) -> Path | NoApproach:
    """The planned path from ``start`` to the best approach cell of ``fire``.

    ``grid`` is a :func:`planning_grid` (the fire's cells blocked); ``escape``, the map
    without the fire, lets a vehicle caught near burning cells out (:func:`free_start`).
    ``apart_from`` are approach cells other vehicles hold on this fire: only cells at least
    ``spacing`` (Chebyshev, and never less than 1) from each of them are tried. Returns
    :class:`NoApproach` when the fire has no such free neighbour or none in the vehicle's
    region.

    Raises
    ------
    PlanningError
        From the planner for anything but a missing path (an unknown planner name, say).

    Examples
    --------
    >>> g = planning_grid(Grid.from_ascii('''
    ... .....
    ... .....
    ... '''), {(4, 1)})
    >>> approach(g, (0, 1), [(4, 1)], planner="astar").cells
    ((0, 1), (1, 1), (2, 1), (3, 1))
    """
    grid = free_start(grid, start, escape=escape)
    ring = _free_ring(grid, fire, start)
    if not ring:
        return NoApproach(reason="every cell around the fire is blocked or burning")
    if apart_from:
        apart = max(1, spacing)
        ring = [c for c in ring if all(_chebyshev(c, h) >= apart for h in apart_from)]
        if not ring:
            return NoApproach(
                reason=f"no free cell around the fire is {apart} cells from the vehicles on it"
            )
    if start in ring:
        return plan(grid, start, start, planner=planner)
    walled = NoApproach(
        reason=f"no path from {start[0]},{start[1]}: the fire is walled off from it"
    )
    # A search towards an unreachable cell fails only after searching everything the vehicle
    # can reach; flooding a small region first answers such cases at once.
    home = region(grid, start, limit=POCKET_CELLS)
    if home is not None:
        inside = [c for c in ring if c in home]
        return _plan_or_fail(grid, start, inside[0], planner) if inside else walled
    for cell in ring:
        if region(grid, cell, limit=POCKET_CELLS) is not None:
            continue  # a pocket, and the vehicle's own region is larger: not in it
        try:
            return plan(grid, start, cell, planner=planner)
        except NoPathError:
            break  # a second large region: settle it by flooding the vehicle's
    labels = region_labels(grid)
    home_label = labels[start[1], start[0]]
    inside = [c for c in ring if labels[c[1], c[0]] == home_label]
    return _plan_or_fail(grid, start, inside[0], planner) if inside else walled


def approach_or_reason(
    grid: Grid,
    start: Cell,
    fire: Sequence[Cell],
    *,
    planner: str,
    escape: Grid | None = None,
    apart_from: Sequence[Cell] = (),
    spacing: int = 1,
) -> Path | NoApproach:
    """:func:`approach`, with a planner's own failure (one that gave up) as the reason instead
    of an exception; an unknown planner name still raises.

    A planner that runs only on uniform grids (JPS) is given the same map without the costs
    near the fire: it then keeps out of burning cells but not away from their edge.
    """
    try:
        try:
            return approach(grid, start, fire, planner=planner, escape=escape,
                            apart_from=apart_from, spacing=spacing)  # fmt: skip
        except UnsupportedGridError:
            if grid.cost is None and escape is None:
                raise
            # Without costs the escape cells would be as cheap as any: not offered then.
            return approach(grid.with_cost(None), start, fire, planner=planner,
                            apart_from=apart_from, spacing=spacing)  # fmt: skip
    except UnknownPlannerError:
        raise
    except PlanningError as exc:
        return NoApproach(reason=str(exc))


def _plan_or_fail(grid: Grid, start: Cell, goal: Cell, planner: str) -> Path | NoApproach:
    try:
        return plan(grid, start, goal, planner=planner)
    except NoPathError as exc:  # a planner that is not complete can still fail here
        return NoApproach(reason=str(exc))


@dataclass(frozen=True, slots=True, kw_only=True)
class Assignment:
    """Vehicle ``sysid`` goes to ``incident``.

    ``apart_from`` holds the approach cells its path keeps clear of: those of the vehicles
    already on that fire or sent to it earlier in the same round (empty for a fire's first
    vehicle). ``repointed_from`` is the fire the vehicle leaves for this one (a re-pointing,
    see :func:`nearest_by_path_cost`), None for an idle vehicle.
    """

    sysid: int
    incident: str
    apart_from: tuple[Cell, ...] = ()
    repointed_from: str | None = None


@dataclass(frozen=True, slots=True, kw_only=True)
class Busy:
    """A vehicle on its way to a fire that ground control could send elsewhere instead: its
    mission is started, it has not arrived (a vehicle pumping is never offered: its pump
    finishes), its link is up and the operator does not hold it.

    ``repointed`` says it was re-pointed to ``incident`` and has not pumped since.
    """

    incident: str
    cell: Cell
    repointed: bool = False


ApproachTo = Callable[[int, str, tuple[Cell, ...]], tuple[float, Cell] | None]


@dataclass(frozen=True, slots=True, kw_only=True)
class DispatchProblem:
    """The input of an assignment rule.

    ``incidents`` is oldest first. ``cost(sysid, incident)`` is the planned path cost of that
    pair, or None when the vehicle cannot reach the fire; it plans on first call (and
    remembers), so a rule that needs only some pairs plans only those. ``lower_bound`` never
    exceeds ``cost`` (the octile distance to the nearest approach cell: every cell costs at
    least 1) and costs nothing. ``vehicle_cells`` and ``incident_cells`` give the geometry, for
    rules that want it.

    A fire can take several vehicles: ``slots`` says how many more each incident takes (a
    missing one takes one), and ``held`` the approach cells of the vehicles already on it (an
    incident with held cells is being fought: it only takes extra vehicles).
    ``approach_to(sysid, incident, apart_from)`` is the planned cost and approach cell of that
    vehicle to that fire keeping :func:`spacing_cells` clear of ``apart_from``, or None; ``cost``
    is its cost with ``apart_from`` the incident's ``held`` cells. A problem without
    ``approach_to`` has no geometry: one vehicle per fire.
    """

    vehicles: tuple[int, ...]
    incidents: tuple[str, ...]
    cost: Callable[[int, str], float | None]
    lower_bound: Callable[[int, str], float]
    vehicle_cells: Mapping[int, Cell] = field(default_factory=dict)
    incident_cells: Mapping[str, tuple[Cell, ...]] = field(default_factory=dict)
    slots: Mapping[str, int] = field(default_factory=dict)
    held: Mapping[str, tuple[Cell, ...]] = field(default_factory=dict)
    approach_to: ApproachTo | None = None
    busy: Mapping[int, Busy] = field(default_factory=dict)
    crews: Mapping[str, int] = field(default_factory=dict)

    @classmethod
    def from_costs(
        cls,
        vehicles: Sequence[int],
        incidents: Sequence[str],
        costs: Mapping[tuple[int, str], float],
        *,
        busy: Mapping[int, Busy] | None = None,
        crews: Mapping[str, int] | None = None,
    ) -> DispatchProblem:
        """A problem with known costs (a missing pair has no path); the bound is the cost."""

        def cost(sysid: int, incident: str) -> float | None:
            return costs.get((sysid, incident))

        def bound(sysid: int, incident: str) -> float:
            found = costs.get((sysid, incident))
            return math.inf if found is None else found

        return cls(vehicles=tuple(vehicles), incidents=tuple(incidents), cost=cost,
                   lower_bound=bound, busy=dict(busy or {}),
                   crews=dict(crews or {}))  # fmt: skip


AssignmentRule = Callable[[DispatchProblem], tuple[Assignment, ...]]


def nearest_by_path_cost(problem: DispatchProblem) -> tuple[Assignment, ...]:
    """Greedy on planned path cost: the cheapest (vehicle, fire) pair first, then the next.

    Every fire nobody fights gets its first vehicle before any fire gets a second: the
    cheapest pair of idle vehicle and unfought fire first, then the next. The vehicles left
    then fill the open ``slots`` of large fires the same way, cheapest (vehicle, place) first,
    each place planned clear of the approach cells already held on that fire. Ties go to the
    older fire, then the lower system id.

    Pairs are planned lazily, cheapest lower bound first: a pair is planned only while its
    bound could still beat the best pair already planned, so the result is exactly that of
    planning every pair (a pair's entry in the heap is its bound until planned, then its cost;
    an exact entry that comes off the heap is no worse than any other pair's bound, hence than
    its cost). A fire's exact entries planned before a vehicle joined it are stale once it has:
    they go back as bounds.

    Examples
    --------
    >>> p = DispatchProblem.from_costs((1, 2), ("F1", "F2"),
    ...     {(1, "F1"): 5.0, (2, "F1"): 3.0, (1, "F2"): 4.0, (2, "F2"): 9.0})
    >>> [(a.sysid, a.incident) for a in nearest_by_path_cost(p)]
    [(2, 'F1'), (1, 'F2')]

    **Initial attack.** A fire still without a vehicle once the idle ones are placed (none was
    left, or none reaches it) takes a :class:`Busy` vehicle from another fire -- never the last
    one there (``crews``), never one re-pointed since it last pumped, never one pumping (those
    are not offered) -- of those, the cheapest to it by planned path, and the same greedy way
    for several such fires. A new fire is small and cheap to put out now; the fire left keeps
    its other vehicles and takes another when one comes free. Vehicles do not oscillate: a
    vehicle only ever moves to a fire with no vehicle, where it is then the last; and it moves
    at most once between two pumps.

    >>> busy = {1: Busy(incident="F1", cell=(0, 0)), 2: Busy(incident="F1", cell=(9, 0))}
    >>> p = DispatchProblem.from_costs((), ("F1", "F2"), {(1, "F2"): 9.0, (2, "F2"): 1.0},
    ...     busy=busy, crews={"F1": 2})
    >>> [(a.sysid, a.incident, a.repointed_from) for a in nearest_by_path_cost(p)]
    [(2, 'F2', 'F1')]
    """
    age = {incident: i for i, incident in enumerate(problem.incidents)}
    unfought = [
        i for i in problem.incidents if not problem.held.get(i) and problem.slots.get(i, 1) >= 1
    ]
    pairs = [(sysid, incident) for incident in unfought for sysid in problem.vehicles]
    out = [Assignment(sysid=s, incident=i) for s, i in _cheapest_first(problem, pairs, age)]
    taken_i = {a.incident for a in out}
    if problem.busy:
        out += _repoint(problem, [i for i in unfought if i not in taken_i], age)
    if problem.approach_to is None:
        return tuple(out)
    return tuple(out) + _extra_vehicles(problem, out, age)


def _cheapest_first(
    problem: DispatchProblem,
    pairs: Iterable[tuple[int, str]],
    age: Mapping[str, int],
    may_take: Callable[[int], bool] = lambda sysid: True,
) -> Iterator[tuple[int, str]]:
    """The greedy passes' loop: of ``pairs`` (vehicle, fire), take the cheapest by planned
    cost, drop that vehicle's and that fire's other pairs, and repeat; lazily, as
    :func:`nearest_by_path_cost` says. ``may_take`` is asked again before each pair is taken:
    the caller may change its answer between two pairs."""
    # (key, age, sysid, exact, incident): an unplanned bound sorts before a planned cost of
    # the same key, so it is planned before that cost is trusted.
    heap = [(problem.lower_bound(s, i), age[i], s, False, i) for s, i in pairs]
    heapq.heapify(heap)
    taken_v: set[int] = set()
    taken_i: set[str] = set()
    while heap:
        key, a, sysid, exact, incident = heapq.heappop(heap)
        if sysid in taken_v or incident in taken_i or math.isinf(key) or not may_take(sysid):
            continue
        if not exact:
            cost = problem.cost(sysid, incident)
            if cost is not None:
                heapq.heappush(heap, (cost, a, sysid, True, incident))
            continue
        taken_v.add(sysid)
        taken_i.add(incident)
        yield sysid, incident


def _repoint(
    problem: DispatchProblem, left: Sequence[str], age: Mapping[str, int]
) -> list[Assignment]:
    """Initial attack, the re-pointing pass of :func:`nearest_by_path_cost`: each fire still
    without a vehicle takes a busy vehicle from a fire that keeps another, cheapest pair by
    planned path first (lazily, as the first pass)."""
    crews = dict(problem.crews)
    left = [i for i in left if not crews.get(i, 0)]

    def spare(sysid: int) -> bool:
        busy = problem.busy[sysid]
        return not busy.repointed and crews.get(busy.incident, 0) >= 2

    pairs = [(s, i) for i in left for s in sorted(problem.busy) if spare(s)]
    out: list[Assignment] = []
    for sysid, incident in _cheapest_first(problem, pairs, age, spare):
        source = problem.busy[sysid].incident
        crews[source] -= 1  # read by ``spare`` before the next pair is taken
        out.append(Assignment(sysid=sysid, incident=incident, repointed_from=source))
    return out


def _extra_vehicles(
    problem: DispatchProblem, first: list[Assignment], age: Mapping[str, int]
) -> tuple[Assignment, ...]:
    """The second greedy pass of :func:`nearest_by_path_cost`: the open places of large fires."""
    approach_to = problem.approach_to
    assert approach_to is not None
    apart = {i: tuple(problem.held.get(i, ())) for i in problem.incidents}
    open_ = {i: problem.slots.get(i, 1) for i in problem.incidents}
    taken_v = {a.sysid for a in first}
    for done in first:
        found = approach_to(done.sysid, done.incident, done.apart_from)
        if found is None:  # the rule's cost said there was a path: the memo disagrees
            continue
        apart[done.incident] += (found[1],)
        open_[done.incident] -= 1
    # (key, age, sysid, exact, incident, version, goal): ``version`` is how many approach
    # cells the entry's plan kept clear of; one planned before another vehicle joined is stale.
    no_goal = (-1, -1)
    heap = [
        (problem.lower_bound(s, i), age[i], s, False, i, len(apart[i]), no_goal)
        for i in problem.incidents
        if open_[i] > 0
        for s in problem.vehicles
        if s not in taken_v
    ]
    heapq.heapify(heap)
    out: list[Assignment] = []
    while heap:
        key, a, sysid, exact, incident, version, goal = heapq.heappop(heap)
        if sysid in taken_v or open_[incident] <= 0 or math.isinf(key):
            continue
        current = len(apart[incident])
        if not exact or version != current:
            if exact:  # stale: its cost no longer bounds the new plan, the octile bound does
                bound = problem.lower_bound(sysid, incident)
                heapq.heappush(heap, (bound, a, sysid, False, incident, current, no_goal))
                continue
            found = approach_to(sysid, incident, apart[incident])
            if found is not None:
                heapq.heappush(heap, (found[0], a, sysid, True, incident, current, found[1]))
            continue
        taken_v.add(sysid)
        open_[incident] -= 1
        out.append(Assignment(sysid=sysid, incident=incident, apart_from=apart[incident]))
        apart[incident] += (goal,)
    return tuple(out)


@dataclass(frozen=True, slots=True, kw_only=True)
class Decision:
    """One round's outcome: who goes where by which path, and which fires nobody can reach."""

    assignments: tuple[tuple[Assignment, Path], ...]
    unreachable: Mapping[str, str]
    plan_s: float = 0.0


def dispatch(
    grid: Grid | Callable[[], Grid],
    vehicles: Mapping[int, Cell],
    incidents: Mapping[str, tuple[Cell, ...]],
    *,
    planner: str = "astar",
    rule: AssignmentRule = nearest_by_path_cost,
    exclude: set[tuple[int, str]] | frozenset[tuple[int, str]] = frozenset(),
    later: set[tuple[int, str]] | frozenset[tuple[int, str]] = frozenset(),
    escape: Grid | None = None,
    slots: Mapping[str, int] | None = None,
    held: Mapping[str, tuple[Cell, ...]] | None = None,
    spacing: int = 1,
    uniform: Grid | None = None,
    passable: Grid | None = None,
    busy: Mapping[int, Busy] | None = None,
    crews: Mapping[str, int] | None = None,
    warm: Mapping[str, tuple[Cell, ...]] | None = None,
) -> Decision:
    """Plan (vehicle, fire) pairs on ``grid`` as ``rule`` asks, and apply it.

    ``incidents`` is ordered oldest first. ``exclude`` holds (vehicle, incident) pairs not to
    offer (a vehicle that already failed that mission). A fire is unreachable when no vehicle
    given has a path to it (the reason quotes each vehicle's); with no vehicle, nothing is
    decided. ``later`` holds pairs not to offer now but soon (a vehicle whose upload just
    failed): a fire that only such pairs could serve waits, it is not unreachable. ``escape``
    is passed to :func:`approach`. ``slots`` and ``held`` are the :class:`DispatchProblem`'s
    (a fire with ``held`` cells is being fought: it takes extra vehicles, and is never called
    unreachable here), ``spacing`` how far apart vehicles on one fire stand
    (:func:`spacing_cells`).

    ``uniform`` (:meth:`FireMap.uniform`: the same map with the edge of every fire blocked
    instead of costly) is tried first for each pair when ``planner`` is one of
    :data:`UNIFORM_FIRST`: on it the fire's own edge is opened (:func:`open_edge`) and JPS
    plans, several times faster than A* over costs on a large map. A pair it finds no path
    for (the way passes next to another fire, or the vehicle stands by one) is planned on
    ``grid`` as before, and its cost there (the fire's edge counted ``near_fire_cost`` times)
    is what the rule compares. ``grid`` may then be a function that builds it, called only
    when a pair needs it (at a million cells the costs take tens of milliseconds to build), and
    ``passable`` any grid with the same blocked cells (the costs not needed) for
    :func:`open_edge`.

    ``warm`` holds each fire's warm cells (:class:`FireMap`: its alert area), opened with its
    edge on ``uniform``: the way in to a fire ground control knows by its sensors' alerts.

    ``busy`` and ``crews`` are the :class:`DispatchProblem`'s: vehicles on a fire the rule may
    re-point, planned from their :attr:`Busy.cell`. Whether a fire is unreachable is said from
    the idle ``vehicles`` only (a busy vehicle goes where it was sent).

    Raises
    ------
    PlanningError
        When the planner itself is wrong (an unknown name), not for a missing path.
    """
    began = time.perf_counter()
    built: list[Grid] = [grid] if isinstance(grid, Grid) else []

    def weighted() -> Grid:
        if not built:
            assert not isinstance(grid, Grid)
            built.append(grid())
        return built[0]

    slots = {} if slots is None else slots
    held = {} if held is None else held
    busy = {} if busy is None else busy
    warm = {} if warm is None else warm
    starts = {**{s: b.cell for s, b in busy.items()}, **vehicles}  # where each one plans from
    paths: dict[tuple[int, str, tuple[Cell, ...]], Path] = {}
    reasons: dict[tuple[int, str, tuple[Cell, ...]], str] = {}

    def approach_to(
        sysid: int, incident: str, apart: tuple[Cell, ...]
    ) -> tuple[float, Cell] | None:
        entry = (sysid, incident, apart)
        if entry in paths:
            return paths[entry].cost, paths[entry].goal
        if entry in reasons:
            return None
        if (sysid, incident) in exclude:
            reasons[entry] = "failed it before"
            return None
        if (sysid, incident) in later:
            reasons[entry] = "failed it a moment ago"
            return None
        found: Path | NoApproach | None = None
        start = starts[sysid]
        if walled_off(start, incident):
            reasons[entry] = f"no path from {start[0]},{start[1]}: the fire is walled off from it"
            return None
        if uniform is not None and planner in UNIFORM_FIRST:
            if incident not in opened:
                opened[incident] = open_edge(around(), passable or weighted(), incidents[incident],
                                             warm.get(incident, ()))  # fmt: skip
            found = approach_or_reason(opened[incident], start, incidents[incident],
                                       planner=UNIFORM_PLANNER, apart_from=apart,
                                       spacing=spacing)  # fmt: skip
        if found is None or isinstance(found, NoApproach):
            if planner in ("jps", "jps+"):  # uniform only: approach_or_reason drops the escape
                found = approach_or_reason(weighted(), start, incidents[incident],
                                           planner=planner, escape=escape, apart_from=apart,
                                           spacing=spacing)  # fmt: skip
            else:
                # The way out of a fire, opened once per vehicle, not once per pair: each
                # opening copies the map (a million cells: 8 MB of costs and a new search
                # workspace).
                if start not in freed:
                    freed[start] = free_start(weighted(), start, escape=escape)
                found = approach_or_reason(freed[start], start, incidents[incident],
                                           planner=planner, apart_from=apart,
                                           spacing=spacing)  # fmt: skip
        if isinstance(found, NoApproach):
            reasons[entry] = found.reason
            return None
        paths[entry] = found
        return found.cost, found.goal

    def cost(sysid: int, incident: str) -> float | None:
        found = approach_to(sysid, incident, tuple(held.get(incident, ())))
        return None if found is None else found[0]

    rings: dict[str, npt.NDArray[np.int64]] = {}
    shores: dict[str, set[int]] = {}  # incident -> the escape map's regions its edge touches

    def edge_regions(incident: str, on: Grid, labels: npt.NDArray[np.int32]) -> set[int]:
        """The regions (``labels`` of ``on``) that the fire's free neighbours lie in."""
        if incident not in rings:
            rings[incident] = ring_array(incidents[incident])
        x, y = rings[incident][:, 0], rings[incident][:, 1]
        inside = (x >= 0) & (x < on.width) & (y >= 0) & (y < on.height)
        return set(labels[y[inside], x[inside]].tolist()) - {0}

    def walled_off(start: Cell, incident: str) -> bool:
        # A vehicle reaches a fire only through an edge cell in its own region of the map
        # without the fire (``escape``: obstacles only); every planning grid blocks at least
        # those cells, so the fire can only take cells away. Said here, from one labelling of
        # the escape map (kept until an obstacle is reported), before any grid is opened or
        # planned on: a vehicle walled into a pocket took a round 100 ms at forest scale, and
        # a fire in a pocket (a stand of trees) 30-90 ms a decision, every vehicle failing on
        # the uniform grid and then again on the costly one (the decision-path benchmark).
        if escape is None or planner not in COMPLETE or not escape.is_free(start):
            return False
        labels = region_labels(escape)
        if incident not in shores:
            shores[incident] = edge_regions(incident, escape, labels)
        return int(labels[start[1], start[0]]) not in shores[incident]

    opened: dict[str, Grid] = {}  # incident -> ``uniform`` with its edge open
    freed: dict[Cell, Grid] = {}  # a vehicle's cell -> the costly grid it can leave
    shared: list[Grid] = []

    def around() -> Grid:
        # ``uniform`` with the fire's edge open around every vehicle (ESCAPE_RADIUS): a vehicle
        # that has just pumped a fire stands on its edge, boxed in on the uniform grid. One
        # copy for all vehicles; burning cells stay blocked (the costly grid lets a vehicle
        # out through those).
        if not shared:
            assert uniform is not None
            shared.append(open_around(uniform, passable or weighted(), list(starts.values())))
        return shared[0]

    def lower_bound(sysid: int, incident: str) -> float:
        if incident not in rings:
            rings[incident] = ring_array(incidents[incident])
        ring = rings[incident]
        return float(_octiles(starts[sysid], ring).min()) if len(ring) else math.inf

    problem = DispatchProblem(
        vehicles=tuple(vehicles),
        incidents=tuple(incidents),
        cost=cost,
        lower_bound=lower_bound,
        vehicle_cells=dict(starts),
        incident_cells=dict(incidents),
        slots=dict(slots),
        held={i: tuple(c) for i, c in held.items()},
        approach_to=approach_to,
        busy=dict(busy),
        crews=dict(crews or {}),
    )
    # A rule may only pick pairs that have a path, each vehicle once; any other pick is
    # dropped, not driven.
    chosen: list[Assignment] = []
    for a in rule(problem):
        if (a.sysid, a.incident, a.apart_from) in paths and all(c.sysid != a.sysid for c in chosen):
            chosen.append(a)
    served = {a.incident for a in chosen}

    def in_reach(incident: str) -> bool:
        free = passable or weighted()  # the same blocked cells
        labels = region_labels(free)
        around = edge_regions(incident, free, labels)
        return any(
            labels[c[1], c[0]] in around
            for s, c in vehicles.items()
            if (s, incident) not in exclude and free.in_bounds(c)
        )

    unreachable = {}
    for incident in incidents:
        if incident in served or held.get(incident) or not vehicles:
            continue
        # Waiting for a vehicle, or out of reach of all? One path settles it -- or, with a
        # complete planner, a vehicle in the region of one of the fire's free neighbours: at
        # forest scale a front is hundreds of incidents, and planning one pair for each took
        # a round 22 s in the drill lab.
        if planner in COMPLETE and in_reach(incident):
            continue
        order = sorted(vehicles, key=lambda s: (lower_bound(s, incident), s))
        if all(cost(sysid, incident) is None for sysid in order) and not any(
            (sysid, incident) in later for sysid in order
        ):
            unreachable[incident] = "; ".join(
                f"vehicle {sysid}: {reasons[(sysid, incident, ())]}" for sysid in order
            )
    return Decision(
        assignments=tuple((a, paths[(a.sysid, a.incident, a.apart_from)]) for a in chosen),
        unreachable=unreachable,
        plan_s=time.perf_counter() - began,
    )
