"""Ch. 7: the operators and the worked examples 7.5.1 and 7.5.2."""

from __future__ import annotations

import numpy as np
import pytest

from planners import Grid, Moves, PlannerFailedError, plan
from planners._conventions import from_transposed_quadrant as cell
from planners._conventions import to_transposed_quadrant as thesis
from planners._genetic import (
    Gene,
    GeneticPath,
    crossover,
    fitness,
    genetic,
    inversion,
    mutation,
    parse_obstacle_string,
    remove,
)
from planners._thesis import check_segments

CUT = Moves(corner_cutting=True)
OBSTACLES = "0000000000000000100000000"  # 7.5.1 and 7.5.2: one obstacle, at ch. 7's (3, 1)


def chromosomes(lines: list[str]) -> list[list[tuple[int, int]]]:
    """The thesis's chromosome input ("011131" = via points (0,1) (1,1) (3,1)) as cells."""
    return [[cell(int(t[i]), int(t[i + 1])) for i in range(0, len(t), 2)] for t in lines]


DIRECT = chromosomes(["011131", "112132", "103031", "102030", "112132"])  # 7.5.1
RANDOM = chromosomes(["102012", "003143", "142021", "324100", "442141"])  # 7.5.2 as printed


def test_the_obstacle_string_puts_the_obstacle_at_3_1() -> None:
    grid = parse_obstacle_string(OBSTACLES, 5, 5)
    assert grid.free_cells() == 24
    assert not grid.is_free(cell(3, 1))
    # Paths 1 and 3 of Fig. 7.5.1 are the ones "which pass through an obstacle".
    assert [any(not grid.is_free(c) for c in ch) for ch in DIRECT] == [
        True,
        False,
        True,
        False,
        False,
    ]


def test_fitness_of_the_7_5_1_population() -> None:
    grid = parse_obstacle_string(OBSTACLES, 5, 5)
    s, g = (0, 0), (4, 1)
    evaluated = [fitness(grid, s, g, [Gene(*thesis(c)) for c in ch]) for ch in DIRECT]
    scores = [f for f, _ in evaluated]
    # 7.4.4: the obstacle via point (3, 1) of chromosomes 1 and 3 turns negative.
    assert [[gene.negative for gene in c] for _, c in evaluated] == [
        [False, False, True],
        [False, False, False],
        [False, False, True],
        [False, False, False],
        [False, False, False],
    ]
    assert scores == pytest.approx([6.0, 5.242641, 6.0, 4.414214, 5.242641], abs=1e-6)


def test_operators() -> None:
    assert [(g.x, g.y) for g in inversion([Gene(3, 0), Gene(1, 2), Gene(2, 2)])] == [
        (1, 2),
        (2, 2),
        (3, 0),
    ]
    marked = [Gene(1, 1), Gene(3, 1, negative=True)]
    assert [(g.x, g.y, g.negative) for g in mutation(marked)] == [(1, 1, False), (3, 2, False)]
    a = [Gene(1, 0), Gene(2, 0), Gene(3, 0)]
    b = [Gene(1, 1), Gene(2, 1), Gene(3, 2)]
    c, d = crossover(a, b, 2)
    assert [(g.x, g.y) for g in c] == [(1, 0), (2, 1), (3, 2)]
    assert [(g.x, g.y) for g in d] == [(1, 1), (2, 0), (3, 0)]
    assert remove([(1, 0), (2, 0), (2, 0), (1, 0)]) == [(1, 0), (2, 0)]


def test_7_5_1_direct_input_finds_the_published_optimum() -> None:
    """7.5.1: start (0, 0), goal (4, 1), the five printed chromosomes; published result
    (0,0) (1,0) (2,0) (3,0) (4,1), length 4.414214, after 25 generations.

    A faithful run reaches exactly that chromosome for most seeds (27 of 50 here), and
    otherwise stops on 7.4.9's convergence test -- the sorted fitness values repeat between two
    generations -- at a worse chromosome of fitness 5.242641. No seed does better than the
    published optimum, and every answer is a valid path around the obstacle.
    """
    grid = parse_obstacle_string(OBSTACLES, 5, 5)
    published = ((0, 0), (1, 0), (2, 0), (3, 0), (4, 1))
    hits = 0
    for seed in range(50):
        p = genetic(
            grid, cell(0, 0), cell(4, 1), moves=CUT, initial=DIRECT, rng=np.random.default_rng(seed)
        )
        assert p.fitness >= 4.414213
        assert p.converged
        if tuple(thesis(c) for c in p.cells) == published:
            assert p.fitness == pytest.approx(4.414214, abs=1e-6)
            hits += 1
        else:
            assert p.fitness == pytest.approx(5.242641, abs=1e-6)
    assert hits == 27


def test_7_5_2_the_printed_random_population() -> None:
    """7.5.2: goal (4, 1) (the input line says "1 1"; everything after says (4, 1)).

    Its published answer 0,0 1,0 2,0 2,0 4,1 has D = 2 + sqrt 5 = 4.236, not the printed
    3.414214, and its segment (2, 0) -> (4, 1) crosses the obstacle (3, 1). Started from the
    printed population, a faithful run either finds a chromosome whose segments are clear or
    reports the crossing as a collision -- never a path through the obstacle.
    """
    grid = parse_obstacle_string(OBSTACLES, 5, 5)
    kinds = set()
    for seed in range(30):
        try:
            p = genetic(
                grid,
                cell(0, 0),
                cell(4, 1),
                moves=CUT,
                initial=RANDOM,
                rng=np.random.default_rng(seed),
            )
        except PlannerFailedError as exc:
            kinds.add(exc.kind)
            continue
        assert all(grid.is_free(c) for c in p.cells)
        kinds.add("path")
    assert kinds == {"path", "collision"}
    published = [cell(0, 0), cell(1, 0), cell(2, 0), cell(4, 1)]
    with pytest.raises(PlannerFailedError) as err:
        check_segments(grid, published, "genetic")
    assert err.value.kind == "collision"


def test_random_initial_population_is_seeded() -> None:
    grid = Grid.from_occupancy(np.zeros((10, 10), dtype=bool)).with_blocked([(4, 4), (5, 6)])
    results = []
    for _ in range(2):
        try:
            results.append(
                plan(grid, (0, 0), (9, 9), planner="genetic", seed=11, corner_cutting=True)
            )
        except PlannerFailedError as exc:
            results.append(exc.kind)  # type: ignore[arg-type]
    assert results[0] == results[1]


def test_knobs_population_and_generations() -> None:
    grid = parse_obstacle_string(OBSTACLES, 5, 5)
    p = genetic(grid, (0, 0), cell(4, 1), moves=CUT, initial=DIRECT, generations=1)
    assert isinstance(p, GeneticPath)
    assert (p.generations, p.converged) == (1, False)
    empty = Grid.from_occupancy(np.zeros((5, 5), dtype=bool))
    q = genetic(empty, (0, 0), (4, 4), moves=CUT, population=8, rng=np.random.default_rng(2))
    assert q.expanded == 8 * q.generations
    with pytest.raises(ValueError, match="4"):
        genetic(grid, (0, 0), cell(4, 1), population=3)
    with pytest.raises(ValueError, match="via points"):
        genetic(grid, (0, 0), cell(4, 1), initial=[[(0, 1)]] * 4)
