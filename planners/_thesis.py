"""What the six thesis planners share: exact straight lines on cells, and the exit check.

Every thesis planner ends in :func:`finish`, which walks the cells the algorithm produced and
names the first thing wrong with them as a :class:`PlannerFailedError` kind, so a comparison can
count failures by cause and a caller never receives a wrong path:

==============  ===============================================================================
kind            meaning
==============  ===============================================================================
``obstacle``    a step enters a blocked cell
``collision``   a straight segment the actor drives (ch. 4, ch. 7) crosses a blocked cell
``left-grid``   a step leaves the grid (or, on ch. 6's numbering, wraps across its east edge)
``jump``        two consecutive cells are not one move apart (or are the same cell)
``move-rule``   a diagonal step the requested move rule forbids (corner cutting, 4-connected)
``loop``        the algorithm revisits a state, so as printed it would never stop
``dead-end``    no move is left to the algorithm (ch. 9's ants at the grid's edge)
``assumption``  the grid or the query breaks an assumption the chapter states
``no-convergence``  the generation limit ran out with obstacles still on the best chromosome
==============  ===============================================================================

Page numbers in the planners' docstrings are those printed on the thesis's pages
(``seed/000_00786892a3b266e0.txt``); its table of contents numbers the same pages 12 lower.

Rounding is "half away from zero", MATLAB's and C's ``round`` (the thesis implemented chapters
in MATLAB, C++ and Java), never Python's round-half-to-even. Lines are computed in exact
rational arithmetic so that a segment through a cell corner is decided exactly.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Sequence
from fractions import Fraction
from typing import Any, TypeVar

from planners._errors import PlannerFailedError
from planners._grid import Cell, Grid
from planners._moves import Metric, Moves
from planners._path import Path, make_path

P = TypeVar("P", bound=Path)


def round_half_away(value: Fraction | float) -> int:
    """MATLAB's ``round``: halves go away from zero.

    >>> [round_half_away(v) for v in (2.5, -2.5, 2.4999, 0.5)]
    [3, -3, 2, 1]
    """
    if value >= 0:
        return math.floor(value + Fraction(1, 2))
    return -math.floor(-value + Fraction(1, 2))


def line_cells(a: Cell, b: Cell) -> list[Cell]:
    """The cells of the straight line ``a -> b``: one per step along the longer axis.

    The minor coordinate is the line's value at each major-axis cell centre, rounded half away
    from zero, so consecutive cells are always one 8-connected move apart.

    >>> line_cells((0, 0), (4, 1))
    [(0, 0), (1, 0), (2, 1), (3, 1), (4, 1)]
    """
    (x0, y0), (x1, y1) = a, b
    dx, dy = x1 - x0, y1 - y0
    n = max(abs(dx), abs(dy))
    if n == 0:
        return [a]
    out = []
    for i in range(n + 1):
        t = Fraction(i, n)
        out.append((round_half_away(x0 + dx * t), round_half_away(y0 + dy * t)))
    return out


def crossed_cells(a: Cell, b: Cell) -> list[Cell]:
    """Every cell whose interior the segment between cell centres ``a`` and ``b`` passes through.

    A segment that only touches a cell's corner does not cross it.

    >>> crossed_cells((0, 0), (2, 1))
    [(0, 0), (1, 0), (1, 1), (2, 1)]
    >>> crossed_cells((0, 0), (1, 1))
    [(0, 0), (1, 1)]
    """
    (x0, y0), (x1, y1) = a, b
    if x0 == x1:
        step = 1 if y1 >= y0 else -1
        return [(x0, y) for y in range(y0, y1 + step, step)]
    m = Fraction(y1 - y0, x1 - x0)
    half = Fraction(1, 2)
    lo_x, hi_x = min(x0, x1), max(x0, x1)
    out: list[Cell] = []
    for c in range(lo_x, hi_x + 1):
        xa, xb = max(c - half, Fraction(lo_x)), min(c + half, Fraction(hi_x))
        ya, yb = y0 + m * (xa - x0), y0 + m * (xb - x0)
        lo, hi = min(ya, yb), max(ya, yb)
        if lo == hi:
            rows = [round_half_away(lo)]
        else:
            rows = [
                r
                for r in range(math.floor(lo) - 1, math.ceil(hi) + 2)
                if r - half < hi and r + half > lo
            ]
        # Along the segment, the rows of a column come in the direction the line climbs.
        out.extend((c, r) for r in (rows if m >= 0 else reversed(rows)))
    if x1 < x0:
        out.reverse()
    return out


def check_segments(grid: Grid, points: Sequence[Cell], planner: str) -> None:
    """Raise ``collision`` (or ``left-grid``) when a straight segment between points crosses a
    blocked cell or leaves the grid."""
    for a, b in itertools.pairwise(points):
        for cell in crossed_cells(a, b):
            if not grid.in_bounds(cell):
                raise PlannerFailedError(
                    planner=planner,
                    kind="left-grid",
                    detail=f"the segment {a} -> {b} leaves the grid at {cell}",
                )
            if not grid.is_free(cell):
                raise PlannerFailedError(
                    planner=planner,
                    kind="collision",
                    detail=f"the straight segment {a} -> {b} crosses the obstacle at {cell}",
                )


def finish(
    grid: Grid,
    cells: Sequence[Cell],
    *,
    start: Cell,
    goal: Cell,
    moves: Moves,
    metric: Metric,
    planner: str,
    expanded: int,
) -> Path:
    """Name the first fault of ``cells`` as a :class:`PlannerFailedError`, else validate them."""
    for i, (a, b) in enumerate(itertools.pairwise(cells), start=1):
        dx, dy = b[0] - a[0], b[1] - a[1]
        if not grid.in_bounds(b):
            raise PlannerFailedError(
                planner=planner, kind="left-grid", detail=f"step {i} {a} -> {b} leaves the grid"
            )
        if max(abs(dx), abs(dy)) != 1:
            raise PlannerFailedError(
                planner=planner, kind="jump", detail=f"step {i} {a} -> {b} is not one move"
            )
        if not grid.is_free(b):
            raise PlannerFailedError(
                planner=planner, kind="obstacle", detail=f"step {i} {a} -> {b} enters an obstacle"
            )
        if not moves.allowed(grid, a, b):
            raise PlannerFailedError(
                planner=planner,
                kind="move-rule",
                detail=f"step {i} {a} -> {b} is a diagonal the move rule forbids",
            )
    if tuple(cells[-1]) != tuple(goal):
        raise PlannerFailedError(
            planner=planner, kind="jump", detail=f"the path ends at {cells[-1]}, not {goal}"
        )
    return make_path(
        grid,
        cells,
        start=start,
        goal=goal,
        moves=moves,
        metric=metric,
        planner=planner,
        expanded=expanded,
    )


def check_ends(grid: Grid, start: Cell, goal: Cell) -> None:
    grid.check_endpoint("start", start)
    grid.check_endpoint("goal", goal)


def dedupe_consecutive(cells: Sequence[Cell]) -> list[Cell]:
    """Drop a cell equal to the one before it (joined line segments share their end cells)."""
    out: list[Cell] = []
    for c in cells:
        if not out or out[-1] != c:
            out.append(c)
    return out


def with_extras(path: Path, cls: type[P], **extra: Any) -> P:
    """``path`` re-made as the planner's own :class:`Path` subclass carrying ``extra`` results."""
    base: dict[str, Any] = {f.name: getattr(path, f.name) for f in dataclasses.fields(Path)}
    return cls(**base, **extra)
