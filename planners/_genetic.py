"""Genetic algorithm based path planning: the thesis, ch. 7 (pp. 91-105), 7.3-7.4 (pp. 93-100).

Cells are ch. 7's first-quadrant ``(x, y)`` as Fig. 7.2.1 draws them: x counts rows up from the
bottom, y counts columns (:func:`to_transposed_quadrant`). A chromosome is a fixed-length
sequence of ``L - 2`` integer via points between the start and the goal, ``L`` the longer grid
side (7.4.1). Each generation (Fig. 7.3.1):

1. inversion: bubble-sort the via points into x-monotonic order (7.4.6);
2. fitness ``F = D + ON``: ``D`` the length of the polyline start - via points - goal, ``ON``
   the number of via points on obstacles, which are marked negative (7.4.2-7.4.4);
3. selection: sort by increasing ``F``, duplicate the first two, delete the last two (7.4.5);
4. mutation of every negative gene: made positive, ``y + 1`` (7.4.7);
5. one-point crossover from a random via point 1..``L - 2`` to the end (7.4.8);

until the fitness values equal those of the previous generation (convergence) or ``NG = L x NC``
generations have run (7.4.9). The best chromosome then loses repeated via points (the Remove
operator, 7.4.10). The initial population is given (7.5.1) or drawn at random (7.5.2).

The actor drives straight from via point to via point (the graphs of 7.5 draw these
segments), so the returned cells are the cells of those segments (:func:`line_cells`), and a
segment that crosses an obstacle -- the fitness only looks at the via points -- raises
``collision``.

Where the printed pseudo-code contradicts itself or cannot run, and what this module does:

- p. 96, Step 12 stops at ``G < 25`` while Fig. 7.3.1 stops at ``G > 25`` and 7.4.9 gives
  ``NG = L x NC``: ``NG`` generations of selection, mutation and crossover run, then the final
  population is evaluated once more to pick the best. ``NG`` is settable.
- p. 98, a via point on an obstacle "is changed to (-x1, -y1)", which cannot mark a via point
  at ``(0, 0)``; the sign is kept as a flag beside the gene.
- p. 93, Step 8 does not say where the two duplicates go; they follow their originals
  (``p1, p2, p1, p2, p3, ...``), and crossover pairs neighbours (1 with 2, 3 with 4, ...), an odd
  last chromosome crossing with none.
- pp. 99-100, 7.4.9's convergence test compares "the individuals ... in the current generation" with
  "the previous generation" by fitness: the sorted lists of fitness values are compared.
- Selection "duplicates the best two and deletes the worst two", which needs four chromosomes;
  a smaller population is refused (``ValueError``).
- Mutation can push a via point past the grid's last column; such a point counts as an obstacle
  in ``ON`` (there is no cell to be free), and a final path through it raises ``left-grid``.
- When the best chromosome still has a via point on an obstacle the planner raises
  ``obstacle`` if the run converged and ``no-convergence`` if the generations ran out.
- 7.5.2 enters the goal "1 1" but prints and plots (4, 1) everywhere after; its final
  chromosome ``0,0 1,0 2,0 2,0 4,1`` has ``D = 2 + sqrt 5 = 4.236``, not the printed 3.414214,
  and its last segment ``(2, 0) -> (4, 1)`` crosses the obstacle at (3, 1). A faithful run
  reports such a chromosome as a ``collision``.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from planners._conventions import from_transposed_quadrant, to_transposed_quadrant
from planners._errors import PlannerFailedError
from planners._grid import Cell, Grid
from planners._moves import Metric, Moves
from planners._path import Path
from planners._thesis import (
    check_ends,
    check_segments,
    dedupe_consecutive,
    finish,
    line_cells,
    with_extras,
)

NAME = "genetic"
POPULATION = 5  # NC of 7.4.9


class Gene(NamedTuple):
    """A via point in ch. 7's frame; ``negative`` is the sign 7.4.4 gives an obstacle point.

    A named tuple rather than a frozen dataclass: a run builds hundreds of thousands of genes.
    """

    x: int
    y: int
    negative: bool = False


Chromosome = list[Gene]


@dataclass(frozen=True, slots=True, kw_only=True)
class GeneticPath(Path):
    """A genetic plan: the cells of the best chromosome's segments, and how the run ended.

    ``via_points`` are the best chromosome's via points after the Remove operator (canonical
    cells), ``fitness`` its ``F = D + ON`` in cells, ``generations`` the number run and
    ``converged`` whether the run stopped by 7.4.9's convergence test.
    """

    via_points: tuple[Cell, ...]
    fitness: float
    generations: int
    converged: bool


def parse_obstacle_string(text: str, width: int, height: int) -> Grid:
    """The obstacle input of 7.5 (``0000000000000000100000000``) as a grid.

    The program reads ``O[x][y]`` with x (ch. 7's row, up from the bottom) the outer index.

    >>> parse_obstacle_string("0000000000000000100000000", 5, 5).blocked.nonzero()
    (array([3]), array([1]))
    """
    text = text.strip()
    if len(text) != width * height or set(text) - {"0", "1"}:
        raise ValueError(f"expected {width * height} characters of 0 and 1, got {text!r}")
    occupied = np.zeros((height, width), dtype=np.bool_)
    for i, ch in enumerate(text):
        x, y = divmod(i, width)
        if ch == "1":
            cx, cy = from_transposed_quadrant(x, y)
            occupied[cy, cx] = True
    return Grid.from_occupancy(occupied)


def inversion(chromosome: Chromosome) -> Chromosome:
    """7.4.6: bubble sort by x, swapping two successive genes only when out of order."""
    genes = list(chromosome)
    xs = [gene.x for gene in genes]  # the sort key, read once
    for end in range(len(genes) - 1, 0, -1):
        swapped = False
        for i in range(end):
            if xs[i] > xs[i + 1]:
                genes[i], genes[i + 1] = genes[i + 1], genes[i]
                xs[i], xs[i + 1] = xs[i + 1], xs[i]
                swapped = True
        if not swapped:  # in order: the remaining passes would swap nothing
            break
    return genes


def fitness(grid: Grid, s: Cell, g: Cell, chromosome: Chromosome) -> tuple[float, Chromosome]:
    """7.4.2-7.4.4: ``F = D + ON``, and the chromosome with its obstacle via points negative."""
    points = [s, *((gene.x, gene.y) for gene in chromosome), g]
    D = math.fsum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in itertools.pairwise(points))
    # O[x, y]; a point off the grid has no free cell, so it counts as an obstacle.
    marked = []
    for gene in chromosome:
        negative = not grid.is_free(from_transposed_quadrant(gene.x, gene.y))
        marked.append(gene if gene.negative == negative else Gene(gene.x, gene.y, negative))
    ON = sum(gene.negative for gene in marked)
    return D + ON, marked


def mutation(chromosome: Chromosome) -> Chromosome:
    """7.4.7: a negative via point becomes positive with ``y + 1``."""
    return [Gene(g.x, g.y + 1) if g.negative else g for g in chromosome]


def crossover(a: Chromosome, b: Chromosome, position: int) -> tuple[Chromosome, Chromosome]:
    """7.4.8: exchange the genes from via point ``position`` (1-based) to the last."""
    k = position - 1
    return a[:k] + b[k:], b[:k] + a[k:]


def remove(via: Sequence[Cell]) -> list[Cell]:
    """7.4.10: keep the first of repeated via points."""
    out: list[Cell] = []
    for p in via:
        if p not in out:
            out.append(p)
    return out


def genetic(
    grid: Grid,
    start: Cell,
    goal: Cell,
    *,
    moves: Moves | None = None,
    metric: Metric = "octile",
    rng: np.random.Generator | None = None,
    population: int = POPULATION,
    generations: int | None = None,
    initial: Sequence[Sequence[Cell]] | None = None,
) -> GeneticPath:
    """Plan by ch. 7's genetic algorithm.

    Parameters
    ----------
    grid : Grid
        The map.
    start, goal : (x, y)
        Canonical cells: the actor and the fire.
    moves : Moves, optional
        The move rule the path must obey (8-connected, no corner cutting by default).
    metric : {"octile", "hops"}
        The metric of the path's cost.
    rng : numpy.random.Generator, optional
        Draws the initial population (when not given) and the crossover points; seeded with 0
        when not given.
    population : int
        NC, the number of chromosomes (at least 4); ignored when ``initial`` is given.
    generations : int, optional
        NG; ``L x NC`` when not given (25 on the thesis's 5 x 5 grid).
    initial : sequence of chromosomes, optional
        The initial population given directly (7.5.1): each chromosome is ``L - 2`` canonical
        via points, start and goal excluded.

    Returns
    -------
    GeneticPath
        The cells of the best chromosome's segments.

    Raises
    ------
    OutOfGridError, BlockedCellError
        When the start or goal cannot be used.
    PlannerFailedError
        ``obstacle`` / ``no-convergence`` when the best chromosome keeps a via point on an
        obstacle; ``collision`` when one of its segments crosses an obstacle; ``left-grid``;
        ``move-rule``; ``assumption`` when the grid is too small for a via point.
    ValueError
        When the population is below 4 or a given chromosome has the wrong length.

    Examples
    --------
    >>> grid = parse_obstacle_string("0000000000000000100000000", 5, 5)
    >>> p = genetic(grid, (0, 0), (1, 4), moves=Moves(corner_cutting=True),
    ...             rng=np.random.default_rng(5))
    >>> p.via_points, p.fitness, p.converged
    (((0, 0), (0, 4)), 5.0, True)
    """
    moves = moves or Moves()
    rng = rng if rng is not None else np.random.default_rng(0)
    check_ends(grid, start, goal)
    rows, cols = grid.height, grid.width  # ch. 7's x runs over rows, y over columns
    L = max(rows, cols)
    V = L - 2
    if V < 1:
        raise PlannerFailedError(
            planner=NAME,
            kind="assumption",
            detail=f"L = {L}: a chromosome needs room for a via point",
        )
    s = to_transposed_quadrant(start)
    g = to_transposed_quadrant(goal)
    pop: list[Chromosome]
    if initial is not None:
        pop = []
        for i, chromosome in enumerate(initial):
            if len(chromosome) != V:
                raise ValueError(f"chromosome {i} has {len(chromosome)} via points; L - 2 = {V}")
            pop.append([Gene(*to_transposed_quadrant(c)) for c in chromosome])
    else:
        pop = [
            [Gene(int(rng.integers(0, rows)), int(rng.integers(0, cols))) for _ in range(V)]
            for _ in range(population)
        ]
    K = len(pop)
    if K < 4:
        raise ValueError(f"selection duplicates the best two and deletes the worst two: {K} < 4")
    NG = generations if generations is not None else L * K
    if NG < 0:
        raise ValueError(f"generations must be >= 0, got {NG}")

    previous: list[float] | None = None
    G = 1
    converged = False
    while True:
        pop = [inversion(c) for c in pop]  # step 5
        evaluated = [fitness(grid, s, g, c) for c in pop]  # step 6
        scores = [f for f, _ in evaluated]
        pop = [c for _, c in evaluated]
        order = sorted(range(K), key=lambda i: scores[i])  # step 7 (stable)
        pop = [pop[i] for i in order]
        scores = [scores[i] for i in order]
        if previous is not None and scores == previous:
            converged = True
            break
        if G > NG:
            break
        previous = scores
        pop = [pop[0], pop[1], list(pop[0]), list(pop[1]), *pop[2 : K - 2]]  # step 8
        pop = [mutation(c) for c in pop]  # step 9
        for i in range(0, K - 1, 2):  # step 10
            position = int(rng.integers(1, V + 1))
            pop[i], pop[i + 1] = crossover(pop[i], pop[i + 1], position)
        G += 1  # step 11

    best = pop[0]
    if any(gene.negative for gene in best):
        kind = "obstacle" if converged else "no-convergence"
        raise PlannerFailedError(
            planner=NAME,
            kind=kind,
            detail=f"the best chromosome after {G - 1} generations keeps a via point on an "
            "obstacle",
        )
    via = remove([from_transposed_quadrant(gene.x, gene.y) for gene in best])
    points = [start, *via, goal]
    check_segments(grid, points, NAME)
    cells: list[Cell] = []
    for a, b in itertools.pairwise(points):
        cells.extend(line_cells(a, b))
    cells = dedupe_consecutive(cells)
    path = finish(
        grid,
        cells,
        start=start,
        goal=goal,
        moves=moves,
        metric=metric,
        planner=NAME,
        expanded=(G - 1) * K,
    )
    return with_extras(
        path,
        GeneticPath,
        via_points=tuple(via),
        fitness=scores[0],
        generations=G - 1,
        converged=converged,
    )


def run(
    grid: Grid, start: Cell, goal: Cell, *, moves: Moves, metric: Metric, rng: np.random.Generator
) -> Path:
    return genetic(grid, start, goal, moves=moves, metric=metric, rng=rng)
