"""From hundreds of path cells to a handful of waypoints.

Two passes, both keeping the vehicle inside the cells the planner allowed:

- **Turning points**: a run of identical moves is one straight segment, so only the cells where
  the move changes are kept. The vehicle drives exactly the planner's cells.
- **Line-of-sight shortcuts** (optional): the post-smoothing of any-angle planning (Botea,
  Müller & Schaeffer 2004, "Near optimal hierarchical path-finding"; Nash & Koenig 2013,
  "Any-angle path planning", AI Magazine 34(4)): from each kept cell, skip ahead along the path
  while the straight segment to the next cell stays clear. "Clear" means every cell the segment
  passes through is free (obstacles and burning cells are blocked cells of the grid), with the
  planner's diagonal rule at lattice corners (a segment through a corner between two blocked
  cells is allowed only when the planner may cut corners), and -- with a clearance margin --
  every cell within ``clearance_m`` of the segment free as well. Off-grid cells count as
  blocked. A margin is stricter than any corner rule, so with ``clearance_m > 0`` corner
  touches must be free too. Where even the planner's own next step fails the margin (a narrow
  corridor), the step is kept as the planner made it.

A segment joins two cell centres. Its cells are found exactly: the Liang-Barsky clip of the
segment against each candidate square gives the parameter interval inside it; a positive
interval means it passes through the square, a single point means it only touches a corner.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from missions._errors import MissionBuildError
from planners import Cell, Grid, InvalidPathError, Moves, Path, validate_cells

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True, slots=True, kw_only=True)
class Simplified:
    """The waypoint cells kept from a path (its start and goal included)."""

    cells: tuple[Cell, ...]
    path_cells: int
    shortcut: bool
    clearance_m: float

    @property
    def waypoints(self) -> int:
        return len(self.cells)

    def summary(self) -> str:
        """``"212 cells -> 7 waypoints"``."""
        return f"{self.path_cells} cells -> {self.waypoints} waypoints"


def turning_points(cells: Sequence[Cell]) -> tuple[Cell, ...]:
    """The start, the goal and every cell where the direction of travel changes.

    >>> turning_points([(0, 0), (1, 0), (2, 0), (3, 1), (4, 2), (4, 3)])
    ((0, 0), (2, 0), (4, 2), (4, 3))
    """
    if len(cells) <= 2:
        return tuple(cells)
    out = [cells[0]]
    for prev, here, nxt in zip(cells, cells[1:], cells[2:], strict=False):
        if _direction(prev, here) != _direction(here, nxt):
            out.append(here)
    out.append(cells[-1])
    return tuple(out)


def _direction(a: Cell, b: Cell) -> tuple[float, float]:
    dx, dy = b[0] - a[0], b[1] - a[1]
    n = math.hypot(dx, dy)
    # Exact for the collinear multiples that matter ((2, 2) and (1, 1)), since each is a
    # correctly rounded quotient of the same real number.
    return (dx / n, dy / n) if n else (0.0, 0.0)


def _clip(
    ax: float, ay: float, bx: float, by: float, cx: FloatArray, cy: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Liang-Barsky: the parameter interval [lo, hi] of A + t (B - A), t in [0, 1], inside each
    closed square [cx, cx + 1] x [cy, cy + 1] (empty where lo > hi)."""
    lo = np.zeros(cx.shape)
    hi = np.ones(cx.shape)
    for a, d, c in ((ax, bx - ax, cx), (ay, by - ay, cy)):
        if d == 0.0:
            outside = (a < c) | (a > c + 1.0)
            lo = np.where(outside, 2.0, lo)
        else:
            t1 = (c - a) / d
            t2 = (c + 1.0 - a) / d
            lo = np.maximum(lo, np.minimum(t1, t2))
            hi = np.minimum(hi, np.maximum(t1, t2))
    return lo, hi


def _point_box_distance(px: float, py: float, cx: FloatArray, cy: FloatArray) -> FloatArray:
    dx = np.maximum(np.maximum(cx - px, 0.0), px - (cx + 1.0))
    dy = np.maximum(np.maximum(cy - py, 0.0), py - (cy + 1.0))
    return np.asarray(np.hypot(dx, dy), dtype=np.float64)


def _point_segment_distance(
    px: FloatArray, py: FloatArray, ax: float, ay: float, bx: float, by: float
) -> FloatArray:
    dx, dy = bx - ax, by - ay
    length2 = dx * dx + dy * dy
    t = np.clip(((px - ax) * dx + (py - ay) * dy) / length2, 0.0, 1.0) if length2 else 0.0
    return np.asarray(np.hypot(px - (ax + t * dx), py - (ay + t * dy)), dtype=np.float64)


def swept_cells(
    a: Cell, b: Cell, *, corner_cutting: bool = False, clearance_cells: float = 0.0
) -> list[Cell]:
    """The cells that must be free for a vehicle to drive straight from ``a``'s centre to
    ``b``'s (cells off any grid included: the caller decides what they mean).

    >>> swept_cells((0, 0), (2, 0))
    [(0, 0), (1, 0), (2, 0)]
    >>> sorted(swept_cells((0, 0), (1, 1)))
    [(0, 0), (0, 1), (1, 0), (1, 1)]
    >>> sorted(swept_cells((0, 0), (1, 1), corner_cutting=True))
    [(0, 0), (1, 1)]
    """
    if not (math.isfinite(clearance_cells) and clearance_cells >= 0.0):
        raise ValueError(f"clearance {clearance_cells} cells must be >= 0")
    ax, ay = a[0] + 0.5, a[1] + 0.5
    bx, by = b[0] + 0.5, b[1] + 0.5
    pad = math.ceil(clearance_cells) + 1
    xs = np.arange(min(a[0], b[0]) - pad, max(a[0], b[0]) + pad + 1, dtype=np.float64)
    ys = np.arange(min(a[1], b[1]) - pad, max(a[1], b[1]) + pad + 1, dtype=np.float64)
    cx, cy = (m.ravel() for m in np.meshgrid(xs, ys))
    lo, hi = _clip(ax, ay, bx, by, cx, cy)
    if clearance_cells > 0.0:
        touching = lo <= hi
        distance = np.minimum(
            _point_box_distance(ax, ay, cx, cy), _point_box_distance(bx, by, cx, cy)
        )
        for ox, oy in ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)):
            corner = _point_segment_distance(cx + ox, cy + oy, ax, ay, bx, by)
            distance = np.minimum(distance, corner)
        must = touching | (distance < clearance_cells)
    elif corner_cutting:
        must = lo < hi
    else:
        must = lo <= hi
    return [(int(x), int(y)) for x, y in zip(cx[must], cy[must], strict=True)]


def line_of_sight(
    grid: Grid, a: Cell, b: Cell, *, moves: Moves | None = None, clearance_m: float = 0.0
) -> bool:
    """True when the straight segment between the centres of ``a`` and ``b`` stays clear.

    Parameters
    ----------
    grid : Grid
        Its blocked cells (obstacles, burning cells) may not be entered; nor may off-grid cells.
    moves : Moves
        The planner's move rule: corners may be cut only where ``moves.corner_cutting`` and
        8-connectivity allow it.
    clearance_m : float
        The margin in metres every blocked cell must keep from the segment.

    Examples
    --------
    >>> g = Grid.from_ascii('''
    ... #..
    ... .#.
    ... ''')
    >>> line_of_sight(g, (0, 0), (1, 1))
    False
    >>> line_of_sight(g, (0, 0), (1, 1), moves=Moves(corner_cutting=True))
    True
    >>> line_of_sight(g, (0, 0), (2, 1), moves=Moves(corner_cutting=True))
    False
    """
    moves = moves or Moves()
    if not (math.isfinite(clearance_m) and clearance_m >= 0.0):
        raise ValueError(f"clearance {clearance_m} m must be >= 0")
    cut = moves.corner_cutting and moves.connectivity == 8
    cells = swept_cells(
        a, b, corner_cutting=cut, clearance_cells=clearance_m / grid.georef.cell_size_m
    )
    return all(grid.is_free(c) for c in cells)


def _drop_collinear(cells: list[Cell]) -> tuple[Cell, ...]:
    out: list[Cell] = []
    for c in cells:
        while len(out) >= 2 and _between(out[-2], out[-1], c):
            out.pop()
        out.append(c)
    return tuple(out)


def _between(a: Cell, b: Cell, c: Cell) -> bool:
    """True when ``b`` lies on segment a-c (so a-c drives exactly a-b then b-c)."""
    cross = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    dot = (b[0] - a[0]) * (c[0] - b[0]) + (b[1] - a[1]) * (c[1] - b[1])
    return cross == 0 and dot >= 0


def simplify(
    grid: Grid,
    path: Path | Sequence[Cell],
    *,
    moves: Moves | None = None,
    shortcut: bool = False,
    clearance_m: float = 0.0,
) -> Simplified:
    """Keep the turning points of a path, and optionally shortcut it by line of sight.

    Parameters
    ----------
    grid : Grid
        The grid the path was planned on (with the same blocked cells).
    path : Path or sequence of cells
        A legal move-by-move path on ``grid`` under ``moves``.
    moves : Moves
        The planner's move rule (default: 8-connected, no corner cutting).
    shortcut : bool
        Also skip ahead by line of sight.
    clearance_m : float
        The margin a shortcut keeps from every blocked cell, in metres.

    Raises
    ------
    MissionBuildError
        The path is empty or not a legal path on this grid.

    Examples
    --------
    >>> g = Grid.from_ascii('''
    ... ....
    ... .#..
    ... ....
    ... ''')
    >>> cells = [(0, 0), (1, 0), (2, 0), (3, 1), (3, 2)]
    >>> simplify(g, cells).cells
    ((0, 0), (2, 0), (3, 1), (3, 2))
    >>> s = simplify(g, cells, shortcut=True)
    >>> s.cells, s.summary()
    (((0, 0), (2, 0), (3, 2)), '5 cells -> 3 waypoints')
    """
    moves = moves or Moves()
    cells = tuple(path.cells if isinstance(path, Path) else ((int(x), int(y)) for x, y in path))
    if not cells:
        raise MissionBuildError(reason="the path is empty")
    try:
        validate_cells(grid, cells, cells[0], cells[-1], moves, "the path")
    except InvalidPathError as exc:
        where = f" at step {exc.index}" if exc.index is not None else ""
        raise MissionBuildError(
            reason=f"the path is not legal on this grid{where}: {exc.reason}"
        ) from None
    if not shortcut:
        kept = turning_points(cells)
    else:
        out = [cells[0]]
        i, n = 0, len(cells)
        while i < n - 1:
            j = i + 1
            while j + 1 < n and line_of_sight(
                grid, cells[i], cells[j + 1], moves=moves, clearance_m=clearance_m
            ):
                j += 1
            out.append(cells[j])
            i = j
        kept = _drop_collinear(out)
    return Simplified(
        cells=kept, path_cells=len(cells), shortcut=shortcut, clearance_m=float(clearance_m)
    )
