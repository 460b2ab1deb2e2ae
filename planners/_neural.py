"""Neural network based path planning: the thesis, ch. 6 (pp. 75-90), 6.3-6.4 (pp. 82-89).

Cells are numbered row-major from 1 at the top left (Fig. 6.3.1, :func:`to_number`); ``n`` is
the number of cells in a row. The actor starts at cell 1 and has three moves, ``s + n + 1``
(the diagonal), ``s + n`` and ``s + 1`` (Fig. 6.3.2 calls them DIAGONAL, UP and LEFT; on the
numbering of Fig. 6.3.1 they go down-right, down and right). The parallel distributed model of
6.4.2 has three neurons with binary weights

    w1 = 1 if |s - g| mod (n + 1) = 0,   w2 = 1 if |s - g| mod n = 0,   w3 = 1 if neither,

outputs ``w1 s + (n + 1)``, ``w2 s + n``, ``w3 s + 1``, activation functions AF1-AF3 that pass an
output only when it is the move (``s + n + 1``, ``s + n``, ``s + 1``), and a net output ``o``, the
sum of the three. If cell ``o`` holds an obstacle, the fallbacks of 6.4.1 choose between the
two other moves. The loop runs until ``s = g``.

Assumptions checked (6.3, pp. 82-83), each raising ``PlannerFailedError(kind="assumption")``:
item 4, the actor at cell 1 (the top-left cell); items 6-7, "two adjacent cells will have
obstacles either lengthwise or breadthwise, but not combined", read as: no blocked cell has both
a blocked east/west neighbour and a blocked north/south neighbour (an L), which is what makes
item 8's promise "definitely one cell will be free" true away from the grid's edge.

Where the printed pseudo-code contradicts itself or cannot run, and what this module does:

- p. 85, the second fallback reads "if (either cells do not contain obstacle or left move cell
  contains an obstacle) then s = s+n+1", which would step onto a blocked diagonal whenever the
  left cell is free; the first and third fallbacks say "both cells do not contain an obstacle",
  and that symmetric reading runs here.
- pp. 84-86, each fallback is two consecutive ``If``s over the same two cells; they are read as
  ``if / else if`` on the cells as they were before the move (the second must not re-test after
  ``s`` has changed).
- When both alternative cells are blocked the fallbacks' first branch still fires ("or left move
  cell contains an obstacle") and the actor steps onto an obstacle, which raises ``obstacle``;
  the assumption check keeps this from happening inside the grid.
- p. 87, ``w1`` and ``w2`` can both be 1 (when ``|s - g|`` is a multiple of ``n (n + 1)``, possible
  only on a grid taller than it is wide), and then ``o = 2s + 2n + 1`` is no cell one move away;
  6.4.1's ``if / else if`` gives the diagonal precedence, and so does this module.
- A cell number beyond the last row has no cell and counts as blocked. The numbering knows no
  east edge: from the last column, ``s + 1`` is the first cell of the next row. The algorithm
  takes such a wrapped move as printed and the path check reports it as ``left-grid``.
- The moves only ever increase ``s``: a goal up or left of the actor is passed and never
  reached; the actor then runs off the numbering (``left-grid``).
- p. 82, Fig. 6.3.1 survives in the text as the sequence 1, 21, 41, ... 381, 2, 22, ..., which
  could be a column-major numbering read row by row; 6.3 calls the numbering row-major
  ("integers") and Fig. 6.5 puts cell 1 at the top left, so the row-major reading of
  :func:`to_number` runs here. Transposing it would only swap which of ``s + 1`` and ``s + n``
  the fallbacks prefer.
- 6.3 item 1 says M x N grids while 6.4.1 uses one ``n`` for rows and columns; ``n`` is the row
  length here, which is all the numbering needs.
"""

from __future__ import annotations

import itertools

import numpy as np

from planners._conventions import from_number, to_number
from planners._errors import PlannerFailedError
from planners._grid import Cell, Grid
from planners._moves import Metric, Moves
from planners._path import Path
from planners._thesis import check_ends, finish

NAME = "neural"


def weights(s: int, g: int, n: int) -> tuple[int, int, int]:
    """The binary weights ``w1, w2, w3`` of 6.4.2 (p. 87).

    >>> weights(1, 13, 5), weights(1, 21, 5), weights(1, 9, 5)
    ((1, 0, 0), (0, 1, 0), (0, 0, 1))
    """
    d = abs(s - g)
    w1 = 1 if d % (n + 1) == 0 else 0
    w2 = 1 if d % n == 0 else 0
    w3 = 1 if d % (n + 1) != 0 and d % n != 0 else 0
    return w1, w2, w3


def network(s: int, g: int, n: int) -> int:
    """The net output ``o`` of the parallel distributed model (Fig. 6.4.2, pp. 87-89).

    >>> network(1, 13, 5), network(1, 21, 5), network(1, 9, 5)
    (7, 6, 2)
    """
    w1, w2, w3 = weights(s, g, n)
    out1, out2, out3 = w1 * s + (n + 1), w2 * s + n, w3 * s + 1
    af1 = out1 if out1 == s + n + 1 else 0
    af2 = out2 if out2 == s + n else 0
    af3 = out3 if out3 == s + 1 else 0
    if af1 and af2:
        # 6.4.1's "if ... else if": the diagonal neuron wins (see the module docstring).
        return af1
    return af1 + af2 + af3


def check_assumptions(grid: Grid, start: Cell) -> None:
    """Raise ``assumption`` unless the actor is at cell 1 and no obstacles form an L."""
    n = grid.width
    if to_number(start, grid.width, grid.height) != 1:
        raise PlannerFailedError(
            planner=NAME,
            kind="assumption",
            detail=f"the actor is at cell {to_number(start, grid.width, grid.height)}, not at "
            "cell 1 "
            f"(the top-left cell {from_number(1, n, grid.height)}) as 6.3 item 4 requires",
        )
    b = grid.blocked
    horizontal = np.zeros_like(b)
    horizontal[:, 1:] |= b[:, 1:] & b[:, :-1]
    horizontal[:, :-1] |= b[:, :-1] & b[:, 1:]
    vertical = np.zeros_like(b)
    vertical[1:, :] |= b[1:, :] & b[:-1, :]
    vertical[:-1, :] |= b[:-1, :] & b[1:, :]
    corners = np.argwhere(horizontal & vertical)
    if len(corners):
        y, x = (int(v) for v in corners[0])
        raise PlannerFailedError(
            planner=NAME,
            kind="assumption",
            detail=f"the obstacles at {(x, y)} extend both lengthwise and breadthwise, "
            "which 6.3 item 7 excludes",
        )


def neural(
    grid: Grid,
    start: Cell,
    goal: Cell,
    *,
    moves: Moves | None = None,
    metric: Metric = "octile",
) -> Path:
    """Plan by ch. 6's three-neuron model and the obstacle fallbacks of 6.4.1.

    Parameters
    ----------
    grid : Grid
        The map; its obstacles must satisfy 6.3 item 7.
    start, goal : (x, y)
        Canonical cells; the start must be cell 1, the top-left cell.
    moves : Moves, optional
        The move rule the path must obey (8-connected, no corner cutting by default).
    metric : {"octile", "hops"}
        The metric of the path's cost.

    Returns
    -------
    Path
        The cells of the stored sequence of cell numbers.

    Raises
    ------
    OutOfGridError, BlockedCellError
        When the start or goal cannot be used.
    PlannerFailedError
        ``assumption`` when 6.3's assumptions do not hold; ``left-grid`` when the moves run off
        or wrap around the numbering; ``obstacle`` when a fallback steps onto an obstacle;
        ``move-rule`` when a diagonal cuts a corner the move rule forbids.

    Examples
    --------
    >>> grid = Grid.from_ascii('''
    ... .....
    ... .#...
    ... .....
    ... .....
    ... .....
    ... ''')
    >>> neural(grid, (0, 4), (2, 2), moves=Moves(corner_cutting=True)).cells
    ((0, 4), (0, 3), (1, 2), (2, 2))
    """
    moves = moves or Moves()
    check_ends(grid, start, goal)
    check_assumptions(grid, start)
    W, H = grid.width, grid.height
    n, last = W, W * H
    s, g = to_number(start, W, H), to_number(goal, W, H)

    def obstacle(c: int) -> bool:
        # A number past the last cell has no cell: it counts as blocked.
        return c > last or not grid.is_free(from_number(c, W, H))

    numbers = [s]
    while s != g:
        o = network(s, g, n)
        if obstacle(o):
            diag, down, right = s + n + 1, s + n, s + 1
            if o == diag:
                a, b = down, right
            elif o == down:
                a, b = diag, right
            else:
                a, b = diag, down
            # "If (both cells free or <b> contains an obstacle) then <a>; if (<a> only contains
            # an obstacle) then <b>" -- the same rule in all three fallbacks of 6.4.1.
            if (not obstacle(a) and not obstacle(b)) or obstacle(b):
                o = a
            elif obstacle(a):
                o = b
        s = o
        numbers.append(s)
        if s > last:
            raise PlannerFailedError(
                planner=NAME,
                kind="left-grid",
                detail=f"cell number {s} is past the last cell {last}: the goal {g} lies behind "
                "the "
                "actor's three moves",
            )
    cells = [from_number(c, W, H) for c in numbers]
    for (a_cell, b_cell), (na, nb) in zip(
        itertools.pairwise(cells), itertools.pairwise(numbers), strict=True
    ):
        if abs(a_cell[0] - b_cell[0]) > 1:
            raise PlannerFailedError(
                planner=NAME,
                kind="left-grid",
                detail=f"the move {na} -> {nb} wraps across the grid's east edge",
            )
    return finish(
        grid,
        cells,
        start=start,
        goal=goal,
        moves=moves,
        metric=metric,
        planner=NAME,
        expanded=len(cells),
    )
