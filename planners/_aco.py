"""Path planning using ant colony optimization: the thesis, ch. 9 (pp. 120-129), 9.4 (pp. 124-126).

Cells are ch. 9's first-quadrant ``(x, y)`` as Fig. 9.3.1 draws them: x counts rows up from the
bottom, y counts columns (:func:`to_transposed_quadrant`). Three ants walk from the actor with
the three moves of Fig. 9.3.2, RIGHT (0, ``y + 1``), DIAGONAL (1) and UP (2, ``x + 1``). Each
step an ant at ``x`` scores each neighbour ``y`` by ``P = tau_y^alpha eta_yg^beta / sum`` with
``alpha = beta = 1``, ``tau`` the pheromone of the cell and ``eta`` the inverse Euclidean distance
to the goal, and takes the highest (step 4b: "check which probability value of y is high, then
select that cell"). After all three reach the goal, every cell gains ``1 / (number of ants)``
(step 5) and loses ``rho = 1 / (number of free cells)`` (step 6). Ants start on the three moves
from the origin in the first iteration and on random ones after (step 8a). After the last
iteration the path with the fewest moves wins, then the fewest turns, then a random one
(steps 9-10).

Where the printed pseudo-code contradicts itself or cannot run, and what this module does:

- p. 124, step 1 sets every cell's pheromone to one constant; obstacles must never be chosen
  and step 5's "= 0 otherwise" keeps zero cells at zero, so obstacle cells start at 0 and free
  cells at 1.
- p. 125, step 5 adds the deposit to "all cells x in the grid", not to the cells the ants
  visited; as printed the pheromone is the same on every free cell and only ``eta`` decides a
  move. This module runs it as printed: the pheromone is computed, and does not discriminate.
- p. 125, step 6 subtracts ``rho`` from every cell; it is applied to cells with pheromone (a
  zero cell would turn negative and give a negative probability), and a pheromone never falls
  below 0.
- p. 124, ``eta = 1 / distance`` divides by zero at the goal: a neighbour that is the goal wins.
- p. 124, step 4 has no rule for a neighbour beyond the grid: it has no pheromone, so
  probability 0 (the thesis's own run 9.5.2 steps along the grid's edge this way). An ant whose
  three neighbours all have probability 0 can move no more, and that ant's walk fails
  (``dead-end``); if every ant of the last iteration fails, so does the planner.
- Ties between equal probabilities go to the move with the lower number (RIGHT, DIAGONAL, UP):
  this is the order of Fig. 9.3.2 and gives the thesis's own path in 9.5.2.
- p. 125, step 8a places an ant on a random move from the origin; if that cell is blocked or off
  the grid the ant has no walk.
- pp. 123-124, assumption 7 ("two adjacent cells (in all the eight directions) will not have
  obstacles") contradicts assumption 9 (an obstacle may fill two adjacent cells), so neither is
  enforced. Assumption 4 (the actor at the origin, so every goal lies up and right of it) is:
  a goal below or left of the actor cannot be reached by the three moves and raises
  ``assumption``.
- p. 126, 9.5 says the ants "move up, diagonal and left of the origin cell" and then "up,
  diagonal and right"; right is what the algorithm and Fig. 9.3.2 say.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from planners._conventions import from_transposed_quadrant, to_transposed_quadrant
from planners._errors import PlannerFailedError
from planners._grid import Cell, Grid
from planners._moves import Metric, Moves
from planners._path import Path
from planners._thesis import check_ends, finish

NAME = "aco"
ANTS = 3
# Fig. 9.3.2 in ch. 9's (x = row up, y = column) frame: RIGHT 0, DIAGONAL 1, UP 2.
MOVES: tuple[tuple[int, int], ...] = ((0, 1), (1, 1), (1, 0))
ITERATIONS = 50


Point = tuple[int, int]


def ant_walk(grid: Grid, tau: np.ndarray, s: Point, first: Point, g: Point) -> list[Point] | None:
    """Step 4 for one ant placed on ``first``: its walk to ``g`` in ch. 9's frame, or None.

    None when ``first`` is blocked or off the grid, or when the ant reaches a cell whose three
    neighbours all have probability 0.
    """
    rows, cols = grid.height, grid.width  # ch. 9's x runs over rows, y over columns

    def free(p: Point) -> bool:
        return 0 <= p[0] < rows and 0 <= p[1] < cols and grid.is_free(from_transposed_quadrant(*p))

    if not free(first):
        return None
    x = first
    memory = [s, x]
    while x != g:
        candidates = [(x[0] + dx, x[1] + dy) for dx, dy in MOVES]
        if g in candidates:
            # eta = 1 / 0: the goal outweighs every other cell.
            x = g
        else:
            score = [
                tau[y[0], y[1]] / math.hypot(g[0] - y[0], g[1] - y[1]) if free(y) else 0.0
                for y in candidates
            ]
            total = sum(score)
            if total == 0.0:
                return None
            p = [v / total for v in score]
            # The highest probability; ties go to the lower move number (max keeps the first).
            x = candidates[max(range(len(p)), key=lambda k: p[k])]
        memory.append(x)
    return memory


def turns(points: list[Point]) -> int:
    """The number of changes of direction along a walk (step 10)."""
    steps = [(b[0] - a[0], b[1] - a[1]) for a, b in itertools.pairwise(points)]
    return sum(1 for s, t in itertools.pairwise(steps) if s != t)


def aco(
    grid: Grid,
    start: Cell,
    goal: Cell,
    *,
    moves: Moves | None = None,
    metric: Metric = "octile",
    rng: np.random.Generator | None = None,
    iterations: int = ITERATIONS,
) -> Path:
    """Plan by ch. 9's three ants.

    Parameters
    ----------
    grid : Grid
        The map.
    start, goal : (x, y)
        Canonical cells; the goal must lie north and east of (or level with) the start.
    moves : Moves, optional
        The move rule the path must obey (8-connected, no corner cutting by default).
    metric : {"octile", "hops"}
        The metric of the path's cost.
    rng : numpy.random.Generator, optional
        Draws the ants' start moves after the first iteration and breaks step 10's last tie;
        seeded with 0 when not given.
    iterations : int
        Step 8's user-defined maximum (50 in the thesis's runs).

    Returns
    -------
    Path
        The chosen ant's walk.

    Raises
    ------
    OutOfGridError, BlockedCellError
        When the start or goal cannot be used.
    PlannerFailedError
        ``assumption`` when the goal lies below or left of the actor; ``dead-end`` when no
        ant of the last iteration reaches the goal; ``move-rule`` when the chosen walk cuts a
        corner the move rule forbids.

    Examples
    --------
    >>> grid = Grid.from_ascii('''
    ... .....
    ... ...#.
    ... .....
    ... .....
    ... .....
    ... ''')
    >>> p = aco(grid, (1, 1), (4, 4), moves=Moves(corner_cutting=True))
    >>> p.hops, p.cells[0], p.cells[-1]
    (4, (1, 1), (4, 4))
    """
    moves = moves or Moves()
    rng = rng if rng is not None else np.random.default_rng(0)
    if iterations < 1:
        raise ValueError(f"iterations must be at least 1, got {iterations}")
    check_ends(grid, start, goal)
    s = to_transposed_quadrant(start)
    g = to_transposed_quadrant(goal)
    if g[0] < s[0] or g[1] < s[1]:
        raise PlannerFailedError(
            planner=NAME,
            kind="assumption",
            detail=f"the goal {goal} is not up and right of the actor {start}: the ants' three "
            "moves never reach it (9.3 item 4 puts the actor at the origin)",
        )
    if s == g:
        return finish(
            grid,
            [start],
            start=start,
            goal=goal,
            moves=moves,
            metric=metric,
            planner=NAME,
            expanded=1,
        )

    # tau is indexed like grid.blocked, [y, x] canonical, which is [x, y] in ch. 9's frame.
    tau = np.where(grid.blocked, 0.0, 1.0)
    rho = 1.0 / grid.free_cells()
    examined = 0

    def walk(first: Point) -> list[Point] | None:
        nonlocal examined
        memory = ant_walk(grid, tau, s, first, g)
        examined += len(memory or ()) * len(MOVES)
        return memory

    firsts = [(s[0] + dx, s[1] + dy) for dx, dy in MOVES]
    paths: list[list[Point] | None] = []
    for iteration in range(iterations):
        if iteration > 0:
            picks = rng.integers(0, len(MOVES), size=ANTS)
            firsts = [(s[0] + MOVES[k][0], s[1] + MOVES[k][1]) for k in picks]
        paths = [walk(first) for first in firsts]
        tau = np.where(tau != 0, tau + 1.0 / ANTS, 0.0)
        tau = np.where(tau != 0, np.maximum(tau - rho, 0.0), 0.0)

    done = [p for p in paths if p is not None]
    if not done:
        raise PlannerFailedError(
            planner=NAME,
            kind="dead-end",
            detail=f"no ant of iteration {iterations} reached the goal {goal}",
        )
    fewest = min(len(p) for p in done)
    shortest = [p for p in done if len(p) == fewest]
    least_turns = min(turns(p) for p in shortest)
    candidates = [p for p in shortest if turns(p) == least_turns]
    chosen = (
        candidates[int(rng.integers(0, len(candidates)))] if len(candidates) > 1 else candidates[0]
    )
    cells = [from_transposed_quadrant(*p) for p in chosen]
    return finish(
        grid,
        cells,
        start=start,
        goal=goal,
        moves=moves,
        metric=metric,
        planner=NAME,
        expanded=examined,
    )


def run(
    grid: Grid, start: Cell, goal: Cell, *, moves: Moves, metric: Metric, rng: np.random.Generator
) -> Path:
    return aco(grid, start, goal, moves=moves, metric=metric, rng=rng)
