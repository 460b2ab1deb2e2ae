"""Line based path planning: the thesis, ch. 8 (pp. 107-119), 8.3 (pp. 108-115).

Cells are first-quadrant ``(x, y)`` with x east (Fig. 8.2.1, the canonical cell). Phase one
(8.3.1) takes the cells of the straight line through the actor ``(x1, y1)`` and the fire
``(x2, y2)``: for ``x1 = x2`` it steps y; otherwise it steps x by one and rounds
``y = m x + c``. Phase two (8.3.2) replaces each blocked intermediate cell by the cell above it
when that is free, else by the cell to its right. The integrity check (8.3.3) then recomputes
the intermediate cells between any two consecutive cells more than one move apart, until every
step is one move. Last (8.3.4), the rotation plan: each step's next-cell number of Fig. 8.3.5
(1 E, 2 NE, 3 N, 4 NW, 5 W, 6 SW, 7 S, 8 SE) and the turn ``(c - f) * 45`` degrees of
Fig. 8.3.6 from the current facing ``f`` (1, east, at the start), positive anticlockwise.

Where the printed pseudo-code contradicts itself or cannot run, and what this module does:

- p. 109, case (i)a stores ``x1, y2`` at every step, a jump to the goal; ``x1, y1`` is meant.
- pp. 109-110, case (i)b loops ``while (x1 = x2 and y1 < y2)`` while decrementing ``y1``, so it
  never runs when ``y1 > y2``; it loops while ``y1 > y2`` here.
- p. 110, case (ii) substitutes ``x = x1`` before incrementing, so it stores the actor's cell
  twice and stops before ``x2``, never storing the goal; it substitutes ``x1 + 1, ..., x2`` here
  (and refers to "equation 2" for the line's equation 10).
- p. 111, case (iii) loops ``while (x1 is less than x2)`` while decrementing, so it never runs;
  it steps ``x1 - 1, ..., x2`` here.
- p. 111, 8.3.2 loops ``while (location != goal location - 1)`` from location 2, which skips the
  last intermediate cell; every intermediate cell (locations 2 .. goal - 1) is checked here.
- p. 111, 8.3.2 takes the right cell without checking it: if it is blocked too, the path
  enters the obstacle and the planner raises ``obstacle``. An up cell beyond the grid is not
  "free from obstacle"; a right cell beyond the grid raises ``left-grid``.
- p. 112, 8.3.3's test ``((x2-x1) <= 1) and ((y2-y1) <= 1)`` has no absolute values, so it would
  pass any step backwards however long; ``|x2-x1| <= 1 and |y2-y1| <= 1`` runs here.
- p. 112, 8.3.3 "a call is made to the algorithm which finds the sequence of the intermediate
  points" cannot finish as printed for two cells one column apart and two or more rows apart:
  stepping x finds no cell between them, so the call returns the same two cells forever -- yet
  the thesis says the call "will not go into an infinite loop". The evident intent is that the
  call finds the cells between the two; when stepping x finds none, this module steps y
  instead (``x = (y - c) / m``, rounded the same way). The recomputed cells are spliced in
  without a second pass of 8.3.2 (the check calls 8.3.1's algorithm, not 8.3.2's), so a
  recomputed cell that is blocked ends the run with ``obstacle``.
- A cell equal to the one before it (8.3.2's up cell can be the next cell of a vertical line)
  passes the integrity test, ``0 <= 1``, but is no move: the path check raises ``jump``.
- p. 113, the next-cell procedure gives 1 (East) for ``x2 - x1 = 0, y2 - y1 > 0`` and 3 (North)
  for ``x2 - x1 > 0, y2 - y1 = 0``: right only if x pointed north, which Fig. 8.2.1 (x east)
  contradicts. The numbers here are the compass directions Fig. 8.3.5 names, on Fig. 8.2.1's
  axes.
- Rounding is MATLAB's (ch. 8 was implemented in MATLAB, p. 115): halves away from zero.
- The angles are ``(c - f) * 45`` exactly as Fig. 8.3.6 prints them (a turn of -315 degrees is
  not shortened to +45).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from fractions import Fraction

from planners._conventions import from_first_quadrant, to_first_quadrant
from planners._errors import PlannerFailedError
from planners._grid import Cell, Grid
from planners._moves import Metric, Moves
from planners._path import Path
from planners._thesis import check_ends, finish, round_half_away, with_extras

NAME = "line"

# Fig. 8.3.5: the next-cell number of each compass move, anticlockwise from east.
NEXT_CELL: dict[tuple[int, int], int] = {
    (1, 0): 1,
    (1, 1): 2,
    (0, 1): 3,
    (-1, 1): 4,
    (-1, 0): 5,
    (-1, -1): 6,
    (0, -1): 7,
    (1, -1): 8,
}


@dataclass(frozen=True, slots=True, kw_only=True)
class LinePath(Path):
    """A line plan with its rotation plan (8.3.4).

    ``next_cells[i]`` is the Fig. 8.3.5 number of step ``i``; ``rotations_deg[i]`` is the turn
    before that step, ``(c - f) * 45``, positive anticlockwise, starting facing east.
    """

    next_cells: tuple[int, ...]
    rotations_deg: tuple[float, ...]


def intermediate_cells(a: Cell, b: Cell) -> list[Cell]:
    """8.3.1: the cells from ``a`` to ``b`` (both included) by the three cases, stepping x.

    >>> intermediate_cells((2, 3), (7, 8))
    [(2, 3), (3, 4), (4, 5), (5, 6), (6, 7), (7, 8)]
    >>> intermediate_cells((0, 0), (3, 1)), intermediate_cells((1, 4), (1, 2))
    ([(0, 0), (1, 0), (2, 1), (3, 1)], [(1, 4), (1, 3), (1, 2)])
    """
    x1, y1 = a
    x2, y2 = b
    memory = [(x1, y1)]
    if x1 == x2:  # case (i)
        step = 1 if y1 < y2 else -1
        while y1 != y2:
            y1 += step
            memory.append((x1, y1))
        return memory
    m = Fraction(y2 - y1, x2 - x1)
    c = y1 - m * x1
    step = 1 if x1 < x2 else -1  # case (ii) or (iii)
    while x1 != x2:
        x1 += step
        memory.append((x1, round_half_away(m * x1 + c)))
    return memory


def intermediate_cells_by_y(a: Cell, b: Cell) -> list[Cell]:
    """The same line stepped in y (``x = (y - c) / m``): used when stepping x finds no cell."""
    (x1, y1), (x2, y2) = a, b
    memory = [a]
    step = 1 if y1 < y2 else -1
    y = y1
    while y != y2:
        y += step
        memory.append((round_half_away(x1 + Fraction((y - y1) * (x2 - x1), y2 - y1)), y))
    return memory


def alternate_cells(grid: Grid, memory: list[Cell]) -> list[Cell]:
    """8.3.2: each blocked intermediate cell becomes its up cell if free, else its right cell."""
    out = list(memory)
    for location in range(1, len(out) - 1):
        x, y = out[location]
        if not grid.is_free((x, y)):
            up = (x, y + 1)
            out[location] = up if grid.is_free(up) else (x + 1, y)
    return out


def integrity_check(memory: list[Cell]) -> list[Cell]:
    """8.3.3: splice recomputed cells between every two cells more than one move apart."""
    cells = list(memory)
    # Each splice adds at least one cell and a line of N cells needs at most N - 1 splices.
    budget = 4 * (
        sum(max(abs(b[0] - a[0]), abs(b[1] - a[1])) for a, b in itertools.pairwise(cells)) + 1
    )
    i = 0
    while i < len(cells) - 1:
        (x1, y1), (x2, y2) = cells[i], cells[i + 1]
        if abs(x2 - x1) <= 1 and abs(y2 - y1) <= 1:
            i += 1
            continue
        between = intermediate_cells(cells[i], cells[i + 1])[1:-1]
        if not between:
            between = intermediate_cells_by_y(cells[i], cells[i + 1])[1:-1]
        budget -= 1
        if not between or budget < 0:
            raise PlannerFailedError(
                planner=NAME,
                kind="loop",
                detail=f"the integrity check cannot split {cells[i]} -> {cells[i + 1]}",
            )
        cells[i + 1 : i + 1] = between
    return cells


def rotation_plan(cells: tuple[Cell, ...]) -> tuple[tuple[int, ...], tuple[float, ...]]:
    """8.3.4: the next-cell numbers (Fig. 8.3.5) and turns ``(c - f) * 45`` (Fig. 8.3.6).

    >>> rotation_plan(((0, 0), (1, 1), (1, 2), (2, 2)))
    ((2, 3, 1), (45.0, 45.0, -90.0))
    """
    facing = 1
    numbers, angles = [], []
    for (x1, y1), (x2, y2) in itertools.pairwise(cells):
        c = NEXT_CELL[(x2 - x1, y2 - y1)]
        numbers.append(c)
        angles.append(float((c - facing) * 45))
        facing = c
    return tuple(numbers), tuple(angles)


def line(
    grid: Grid,
    start: Cell,
    goal: Cell,
    *,
    moves: Moves | None = None,
    metric: Metric = "octile",
) -> LinePath:
    """Plan by ch. 8: the straight line's cells, alternate cells, integrity check, rotations.

    Parameters
    ----------
    grid : Grid
        The map.
    start, goal : (x, y)
        Canonical cells (ch. 8's first quadrant): the actor and the fire.
    moves : Moves, optional
        The move rule the path must obey (8-connected, no corner cutting by default; the
        thesis cuts corners).
    metric : {"octile", "hops"}
        The metric of the path's cost.

    Returns
    -------
    LinePath
        The cells, with ``next_cells`` and ``rotations_deg``.

    Raises
    ------
    OutOfGridError, BlockedCellError
        When the start or goal cannot be used.
    PlannerFailedError
        ``obstacle`` when a replaced or recomputed cell is blocked; ``left-grid`` when a right
        cell is off the grid; ``jump`` when a cell repeats; ``move-rule`` when a diagonal cuts
        a corner the move rule forbids.

    Examples
    --------
    >>> grid = Grid.from_ascii('''
    ... .....
    ... .....
    ... ..#..
    ... .....
    ... ''')
    >>> p = line(grid, (0, 0), (4, 2), moves=Moves(corner_cutting=True))
    >>> p.cells, p.next_cells, p.rotations_deg
    (((0, 0), (1, 1), (2, 2), (3, 2), (4, 2)), (2, 2, 1, 1), (45.0, 0.0, -45.0, 0.0))
    """
    moves = moves or Moves()
    check_ends(grid, start, goal)
    a = to_first_quadrant(start)
    b = to_first_quadrant(goal)
    memory = intermediate_cells(a, b)
    memory = alternate_cells(grid, memory)
    memory = integrity_check(memory)
    cells = [from_first_quadrant(x, y) for x, y in memory]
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
    next_cells, rotations_deg = rotation_plan(path.cells)
    return with_extras(path, LinePath, next_cells=next_cells, rotations_deg=rotations_deg)
