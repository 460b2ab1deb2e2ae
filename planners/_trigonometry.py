"""Trigonometry based path planning: the thesis, ch. 4 (pp. 47-58), Algorithms 1-3 (pp. 54-55).

The actor waits at the centre of the domain facing east. A fire's cell reaches it as signed
coordinates ``XC, YC`` about that centre (ch. 4's quadrant frame, :func:`to_quadrant`).
Algorithm 1 names the quadrant from the signs, Algorithm 2 turns ``arctan(YC / XC)`` into the
angle the actor rotates from east, Algorithm 3 gives the distance ``sqrt(XC^2 + YC^2) - D / 2``
(the actor stops at the edge of the burning cell, ``D`` the cell side). The chapter assumes a
savannah without obstacles (4.1, 4.6); the actor drives the straight line.

Where the printed pseudo-code contradicts itself or cannot run, and what this module does:

- p. 54, Algorithm 1 with an actor that is not at the domain centre: the quadrant frame is
  translated to the actor (``XC, YC`` = the goal's quadrant coordinates minus the start's).
  For the thesis's own case, the actor at the centre, this is the printed frame unchanged.
- p. 54, Algorithm 1 gives no quadrant when ``XC`` or ``YC`` is 0, and ``arctan(YC / XC)``
  divides by zero on the y axis. With the actor at the centre of an even grid (the thesis's
  20 x 20 of 4.6) that never happens, because every cell centre lies off both axes; with the
  actor on a cell centre it happens for every goal in the actor's row or column. Such a query
  raises ``PlannerFailedError(kind="assumption")`` instead of inventing a quadrant.
- pp. 54-55, Algorithm 2 tests ``QNO=2`` three times; the offsets +180 and +270 evidently belong
  to quadrants 3 and 4.
- pp. 54-55, Algorithm 2 with the signed ``arctan(YC / XC)`` plus the offsets 0/90/180/270 points
  the actor 90 degrees short in quadrants 2 and 4 (for ``XC = -1, YC = 1`` it gives 45, not 135
  degrees). The offsets say the angle is measured inside each quadrant from the axis where the
  quadrant begins, so this module takes ``arctan`` of the in-quadrant ratio: ``|YC|/|XC|`` in
  quadrants 1 and 3, ``|XC|/|YC|`` in 2 and 4. In quadrants 1 and 3 this equals the printed
  formula; in all four the heading points at the goal (tested against ``atan2``).
- p. 55, Algorithm 3 works in cells; the distance is reported in metres (``D`` is the grid's
  cell size).
- The chapter has no obstacles, so it has no rule for one. The straight segment from the actor
  to the goal is checked cell by cell; if it crosses an obstacle the planner raises
  ``kind="collision"`` rather than returning a path through it. The returned cells are the
  line's cells, one per step along the longer axis (:func:`line_cells`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from planners._conventions import quadrant_number, to_quadrant
from planners._errors import PlannerFailedError
from planners._grid import Cell, Grid
from planners._moves import Metric, Moves
from planners._path import Path
from planners._thesis import check_ends, check_segments, finish, line_cells, with_extras

NAME = "trigonometry"


@dataclass(frozen=True, slots=True, kw_only=True)
class TrigonometryPath(Path):
    """A trigonometry plan: the straight line's cells plus what Algorithms 1-3 compute.

    ``theta_deg`` is the angle the actor turns anticlockwise from east (its facing at the
    start); ``distance_m`` is the distance it drives, the centre-to-centre length less half a
    cell.
    """

    quadrant: int
    theta_deg: float
    distance_m: float


def quadrant_angle_deg(qno: int, xc: float, yc: float) -> float:
    """Algorithm 2: the arctangent inside the quadrant plus the quadrant's offset, in degrees.

    >>> [round(quadrant_angle_deg(q, x, y), 3) for q, x, y in ((1, 1, 1), (2, -1, 1), (3, -2, -1))]
    [45.0, 135.0, 206.565]
    """
    ax, ay = abs(xc), abs(yc)
    inside = {1: (ay, ax), 2: (ax, ay), 3: (ay, ax), 4: (ax, ay)}[qno]
    return 90.0 * (qno - 1) + math.degrees(math.atan(inside[0] / inside[1]))


def trigonometry(
    grid: Grid,
    start: Cell,
    goal: Cell,
    *,
    moves: Moves | None = None,
    metric: Metric = "octile",
) -> TrigonometryPath:
    """Plan by ch. 4's Algorithms 1-3: quadrant, heading, distance, then the straight line.

    Parameters
    ----------
    grid : Grid
        The map; the chapter assumes it has no obstacle on the line.
    start, goal : (x, y)
        Canonical cells: the actor and the fire.
    moves : Moves, optional
        The move rule the returned cells must obey (8-connected, no corner cutting by default).
    metric : {"octile", "hops"}
        The metric of the path's cost.

    Returns
    -------
    TrigonometryPath
        The line's cells with ``quadrant``, ``theta_deg`` and ``distance_m``.

    Raises
    ------
    OutOfGridError, BlockedCellError
        When the start or goal cannot be used.
    PlannerFailedError
        ``assumption`` when the goal is on an axis through the actor (no quadrant);
        ``collision`` when the straight line crosses an obstacle; ``move-rule`` when the
        line's cells pass a corner the move rule forbids.

    Examples
    --------
    >>> grid = Grid.from_ascii('''
    ... .....
    ... .....
    ... .....
    ... .....
    ... .....
    ... ''')
    >>> p = trigonometry(grid, (2, 2), (0, 4))
    >>> p.quadrant, p.theta_deg, round(p.distance_m, 3), p.cells
    (2, 135.0, 2.328, ((2, 2), (1, 3), (0, 4)))
    """
    moves = moves or Moves()
    check_ends(grid, start, goal)
    sx, sy = to_quadrant(start, grid.width, grid.height)
    gx, gy = to_quadrant(goal, grid.width, grid.height)
    xc, yc = gx - sx, gy - sy
    qno = quadrant_number(xc, yc)
    if qno is None:
        raise PlannerFailedError(
            planner=NAME,
            kind="assumption",
            detail=f"the goal is at XC={xc:g}, YC={yc:g} from the actor, on an axis: "
            "Algorithm 1 gives it no quadrant",
        )
    theta_deg = quadrant_angle_deg(qno, xc, yc)
    d_cells = math.sqrt(xc * xc + yc * yc)
    distance_m = (d_cells - 0.5) * grid.resolution_m
    check_segments(grid, [start, goal], NAME)
    cells = line_cells(start, goal)
    path = finish(
        grid,
        cells,
        start=start,
        goal=goal,
        moves=moves,
        metric=metric,
        planner=NAME,
        expanded=len(cells),
    )
    return with_extras(
        path, TrigonometryPath, quadrant=qno, theta_deg=theta_deg, distance_m=distance_m
    )
