"""Any-angle planning: Theta* and its line-of-sight check.

Nash, Daniel, Koenig and Felner, "Theta*: Any-Angle Path Planning on Grids", AAAI 2007. A*
over the 8-connected grid, except that a neighbour in sight of the expanded cell's parent takes
that parent as its own ("path 2"), so a path bends only where an obstacle makes it. A vehicle
does not drive cell to cell: the 8-connected optimum can be about 8 % longer than the straight
lines Theta* finds.

The vertices of the path are cell centres and are *not* one move apart; each segment is
checked by :func:`line_of_sight` over the grid, which honours the same corner rule as a
diagonal move: where a segment passes exactly through a cell corner, both cells beside it must
be free unless corners may be cut. The cost is the Euclidean length in cells (Theta* is not
guaranteed optimal among any-angle paths; it is usually within a percent of it).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np

from planners import _kernels as kn
from planners._errors import InvalidPathError, NoPathError, UnsupportedGridError
from planners._fast import scratch, workspace
from planners._grid import Cell, Grid
from planners._moves import Metric, Moves
from planners._path import Path, polyline_length_m


def line_of_sight(grid: Grid, a: Cell, b: Cell, *, corner_cutting: bool = False) -> bool:
    """True when a vehicle can drive straight from the centre of ``a`` to the centre of ``b``.

    Every cell the segment crosses must be free; where it passes exactly through a corner the
    two cells beside the corner must be free too, unless ``corner_cutting``.

    Examples
    --------
    >>> grid = Grid.from_ascii('''
    ... .#.
    ... ...
    ... #..
    ... ''')
    >>> line_of_sight(grid, (0, 1), (2, 1)), line_of_sight(grid, (0, 1), (2, 2))
    (True, False)
    >>> line_of_sight(grid, (1, 0), (0, 1))
    False
    >>> line_of_sight(grid, (1, 0), (0, 1), corner_cutting=True)
    True
    """
    if not (grid.in_bounds(a) and grid.in_bounds(b)):
        return False
    ws = workspace(grid)
    return bool(kn.line_of_sight(ws.blocked, ws.W, ws.index(a), ws.index(b), corner_cutting))


def validate_any_angle(
    grid: Grid,
    cells: Sequence[Cell],
    start: Cell,
    goal: Cell,
    moves: Moves,
    planner: str,
) -> None:
    """Raise :class:`InvalidPathError` unless ``cells`` is a drivable any-angle path.

    The ends must be right, every vertex free, consecutive vertices distinct, and every
    segment in line of sight under the move rule's corner rule.
    """
    if not cells:
        raise InvalidPathError(planner=planner, reason="the path is empty")
    if tuple(cells[0]) != tuple(start) or tuple(cells[-1]) != tuple(goal):
        raise InvalidPathError(
            planner=planner, reason=f"runs {cells[0]} -> {cells[-1]}, not {start} -> {goal}"
        )
    if not grid.is_free(cells[0]):
        raise InvalidPathError(planner=planner, reason=f"{cells[0]} is blocked", index=0)
    for i, (a, b) in enumerate(itertools.pairwise(cells), start=1):
        if a == b:
            raise InvalidPathError(planner=planner, reason=f"{a} repeats", index=i)
        if not line_of_sight(grid, a, b, corner_cutting=moves.corner_cutting):
            raise InvalidPathError(planner=planner, reason=f"{a} -> {b} is not in sight", index=i)


def thetastar(
    grid: Grid, start: Cell, goal: Cell, *, moves: Moves | None = None, metric: Metric = "octile"
) -> Path:
    """A short any-angle path by Theta*.

    Parameters
    ----------
    grid : Grid
        A uniform grid (traversal costs are refused: a straight segment across cells of
        different costs has no single cost).
    start, goal : (x, y)
        Canonical cells.
    moves : Moves, optional
        8-connected; the corner rule also governs line of sight.
    metric : {"octile"}
        Accepted for the common planner signature; the cost is the Euclidean length in cells.

    Returns
    -------
    Path
        The any-angle vertices (start, every bend, goal); ``cost`` is the Euclidean length in
        cells, ``hops`` the number of straight segments.

    Raises
    ------
    UnsupportedGridError
        On a weighted grid, 4-connectivity or the hop metric.
    OutOfGridError, BlockedCellError, NoPathError
        As :func:`planners.astar`.

    Examples
    --------
    >>> grid = Grid.from_ascii('''
    ... ......
    ... .####.
    ... ......
    ... ''')
    >>> p = thetastar(grid, (0, 0), (5, 1))
    >>> p.cells, round(p.cost, 3)
    (((0, 0), (5, 0), (5, 1)), 6.0)
    """
    moves = moves or Moves()
    if not grid.uniform:
        raise UnsupportedGridError(planner="thetastar", reason="the grid has traversal costs")
    if moves.connectivity != 8:
        raise UnsupportedGridError(planner="thetastar", reason="any-angle search is 8-connected")
    if metric != "octile":
        raise UnsupportedGridError(
            planner="thetastar", reason="any-angle paths are measured in length, not hops"
        )
    grid.check_endpoint("start", start)
    grid.check_endpoint("goal", goal)
    ws = workspace(grid)
    off, ox, oy = ws.moves_table(moves)
    s, t = ws.index(start), ws.index(goal)
    with scratch(ws) as sc:
        found, expanded = kn.theta_kernel(
            ws.blocked, ws.W, s, t, off, ox, oy, len(off), moves.corner_cutting,
            sc.g, sc.seen, sc.closed, sc.parent, sc.next_gen(),
        )  # fmt: skip
        if not found:
            raise NoPathError(start=start, goal=goal, planner="thetastar", expanded=int(expanded))
        flat = kn.trace(sc.parent, s, t)
    cells = ws.cells(flat)
    validate_any_angle(grid, cells, start, goal, moves, "thetastar")
    d = np.diff(np.stack([flat % ws.W, flat // ws.W]), axis=1).astype(np.float64)
    length = math.fsum(np.hypot(d[0], d[1]).tolist())
    return Path(
        cells=cells,
        cost=length,
        length_m=polyline_length_m(grid, cells),
        hops=len(cells) - 1,
        expanded=int(expanded),
        planner="thetastar",
        metric="octile",
    )
