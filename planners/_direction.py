"""Direction based path planning: the thesis, ch. 5 (pp. 59-74), 5.3.3 (pp. 64-72).

The grid is read in matrix coordinates ``(row, col)`` from ``(1, 1)`` at the top left
(Fig. 5.2.1, :func:`to_matrix`); ``xs, ys`` is the actor's cell and ``xg, yg`` the fire's. Each
step the procedure ``direction`` names one of eight moves from the signs of ``xs - xg`` and
``ys - yg``; if the obstacle array holds 1 for that cell, ``freespacesearch`` looks for a free
cell anticlockwise from it; when all eight are blocked there is "no path for the robot".

Where the printed pseudo-code contradicts itself or cannot run, and what this module does:

- p. 68, the loop ``while ((xs - xg != 0) and (ys - yg != 0))`` stops as soon as either
  coordinate matches, short of the goal on every goal not on an exact diagonal; Step 3 of
  5.3.3.1 (p. 65) says "repeat until (xs = xg and ys = yg)", which is what runs here.
- pp. 63-68, the labels disagree with the arithmetic: Fig. 5.2.3 and the table of Fig. 5.3.1
  call move 5 "Diagonal Down Right" and move 7 "Diagonal Down Left", but the cases of 5.3.3.2
  move 5 to ``O[xs+1, ys-1]`` (down-left) and 7 to ``O[xs+1, ys+1]`` (down-right). The
  arithmetic of ``direction`` and the cases agrees and moves toward the goal, so it is what
  runs: 1 up-right, 2 up, 3 up-left, 4 left, 5 down-left, 6 down, 7 down-right, 8 right -- in
  that order anticlockwise, as ``freespacesearch`` needs.
- p. 66, 5.3.3.1 Step 3 tests ``(xs-xg=0) and (ys-yg)<0`` twice, once for Right and once for
  Left; the table and ``direction`` give Left for ``ys - yg > 0``, which runs here.
- p. 70, ``freespacesearch(s, f, e)`` switches on an undefined ``t`` and its cases fall through
  from ``e`` down to ``case 8`` and then to ``Default: no path``, so as printed it never tries
  the directions anticlockwise *before* ``e`` and says "no path" with free cells beside the
  actor. Its prose says it finds "the next cell which is free ... in the anti clock wise
  direction", so this module tries ``e+1, e+2, ...`` wrapping past 8 to 1 until it has tried all
  eight, and reports no path (:class:`NoPathError`) only when all eight are blocked.
- The obstacle array has no cells beyond the grid; an off-grid neighbour counts as blocked (the
  grid's border is a wall), so the actor never steps off the grid.
- The procedure only ever looks at the next cell, so it can circle: the state is the actor's
  cell alone (``direction`` depends on nothing else), so the first revisit of a cell means the
  printed loop would never end, and the planner raises ``PlannerFailedError(kind="loop")``.
- The move test is ``O[...] != 1`` only: a diagonal may pass between two blocked cells (the
  thesis's rule). Under a move rule without corner cutting such a step raises ``move-rule``.
"""

from __future__ import annotations

from planners._conventions import from_matrix, to_matrix
from planners._errors import NoPathError, PlannerFailedError
from planners._grid import Cell, Grid
from planners._moves import Metric, Moves
from planners._path import Path
from planners._thesis import check_ends, finish

NAME = "direction"

# (row, col) offsets of moves 1..8 as the cases of 5.3.3.2 compute them (pp. 66-68).
MOVES: dict[int, tuple[int, int]] = {
    1: (-1, +1),
    2: (-1, 0),
    3: (-1, -1),
    4: (0, -1),
    5: (+1, -1),
    6: (+1, 0),
    7: (+1, +1),
    8: (0, +1),
}


def direction(xs: int, xg: int, ys: int, yg: int) -> int:
    """Procedure ``direction`` (pp. 68-70): the move 1-8 from the signs of the differences.

    >>> direction(5, 2, 3, 8), direction(5, 5, 3, 8), direction(2, 5, 8, 3)
    (1, 8, 5)
    """
    dx, dy = xs - xg, ys - yg
    if dx > 0 and dy < 0:
        return 1
    if dx > 0 and dy == 0:
        return 2
    if dx > 0 and dy > 0:
        return 3
    if dx == 0 and dy > 0:
        return 4
    if dx < 0 and dy > 0:
        return 5
    if dx < 0 and dy == 0:
        return 6
    if dx < 0 and dy < 0:
        return 7
    if dx == 0 and dy < 0:
        return 8
    raise ValueError("direction() is only called while the actor is not at the goal")


def direction_planner(
    grid: Grid,
    start: Cell,
    goal: Cell,
    *,
    moves: Moves | None = None,
    metric: Metric = "octile",
) -> Path:
    """Plan by ch. 5's incremental moves with ``freespacesearch`` around obstacles.

    Parameters
    ----------
    grid : Grid
        The map.
    start, goal : (x, y)
        Canonical cells: the actor and the fire.
    moves : Moves, optional
        The move rule the path must obey (8-connected, no corner cutting by default; the
        thesis cuts corners).
    metric : {"octile", "hops"}
        The metric of the path's cost.

    Returns
    -------
    Path
        The cells the actor visits.

    Raises
    ------
    OutOfGridError, BlockedCellError
        When the start or goal cannot be used.
    NoPathError
        When all eight neighbours of the actor are blocked (the thesis's "no path").
    PlannerFailedError
        ``loop`` when the actor returns to a cell it has visited; ``move-rule`` when a step
        cuts a corner the move rule forbids.

    Examples
    --------
    >>> grid = Grid.from_ascii('''
    ... .....
    ... .....
    ... ..#..
    ... .....
    ... .....
    ... ''')
    >>> direction_planner(grid, (0, 0), (4, 4), moves=Moves(corner_cutting=True)).cells
    ((0, 0), (1, 1), (1, 2), (2, 3), (3, 4), (4, 4))
    """
    moves = moves or Moves()
    check_ends(grid, start, goal)
    W, H = grid.width, grid.height
    xs, ys = to_matrix(start, W, H)
    xg, yg = to_matrix(goal, W, H)

    def free(row: int, col: int) -> bool:
        # O[x, y] != 1, with the grid's border a wall.
        return 1 <= row <= H and 1 <= col <= W and grid.is_free(from_matrix(row, col, W, H))

    cells = [start]
    visited = {(xs, ys)}
    while not (xs == xg and ys == yg):
        d = direction(xs, xg, ys, yg)
        for k in range(8):
            e = (d - 1 + k) % 8 + 1
            dr, dc = MOVES[e]
            if free(xs + dr, ys + dc):
                break
        else:
            raise NoPathError(start=start, goal=goal, planner=NAME, expanded=len(cells))
        xs, ys = xs + dr, ys + dc
        cell = from_matrix(xs, ys, W, H)
        if (xs, ys) in visited:
            raise PlannerFailedError(
                planner=NAME,
                kind="loop",
                detail=f"the actor returns to {cell} after {len(cells)} moves; "
                "the printed loop would never end",
            )
        visited.add((xs, ys))
        cells.append(cell)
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
