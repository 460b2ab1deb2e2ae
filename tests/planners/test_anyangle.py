"""Theta*: every segment in line of sight (checked against exact geometry), never longer than
the 8-connected optimum, and the refusals of what it cannot measure."""

from __future__ import annotations

import itertools
import math
from fractions import Fraction
from pathlib import Path as FsPath

import numpy as np
import pytest

from planners import (
    Grid,
    InvalidPathError,
    Moves,
    NoPathError,
    UnsupportedGridError,
    astar,
    line_of_sight,
    plan,
    read_map,
    read_scenarios,
    thetastar,
    validate_any_angle,
)

MOVINGAI = FsPath(__file__).parents[1] / "data" / "movingai"


def _segment_meets_square(a, b, lo, hi, *, closed: bool) -> bool:
    """Exact Liang-Barsky: does segment a-b meet the square [lo, hi]^2 (open or closed)?"""
    t0, t1 = Fraction(0), Fraction(1)
    for p0, p1, low, high in ((a[0], b[0], lo[0], hi[0]), (a[1], b[1], lo[1], hi[1])):
        d = p1 - p0
        if d == 0:
            inside = (low <= p0 <= high) if closed else (low < p0 < high)
            if not inside:
                return False
            continue
        ta, tb = (low - p0) / d, (high - p0) / d
        if ta > tb:
            ta, tb = tb, ta
        t0, t1 = max(t0, ta), min(t1, tb)
    return t0 <= t1 if closed else t0 < t1


def reference_sight(grid: Grid, a, b, corner_cutting: bool) -> bool:
    """No blocked cell's square meets the segment: closed squares, or open ones when corners
    may be cut (a segment through a corner then grazes the cells beside it)."""
    ca = (Fraction(a[0]) + Fraction(1, 2), Fraction(a[1]) + Fraction(1, 2))
    cb = (Fraction(b[0]) + Fraction(1, 2), Fraction(b[1]) + Fraction(1, 2))
    for x in range(min(a[0], b[0]) - 1, max(a[0], b[0]) + 2):
        for y in range(min(a[1], b[1]) - 1, max(a[1], b[1]) + 2):
            if grid.in_bounds((x, y)) and grid.blocked[y, x]:
                lo, hi = (Fraction(x), Fraction(y)), (Fraction(x + 1), Fraction(y + 1))
                if _segment_meets_square(ca, cb, lo, hi, closed=not corner_cutting):
                    return False
    return True


def random_grid(seed: int) -> Grid:
    rng = np.random.default_rng(seed)
    w, h = (int(v) for v in rng.integers(5, 25, size=2))
    return Grid.from_occupancy(rng.random((h, w)) < rng.uniform(0.05, 0.4))


@pytest.mark.parametrize("corner_cutting", [False, True])
def test_line_of_sight_matches_exact_geometry(corner_cutting: bool) -> None:
    rng = np.random.default_rng(5)
    checked = 0
    for seed in range(40):
        grid = random_grid(seed)
        free = [(int(x), int(y)) for y, x in np.argwhere(~grid.blocked)]
        for _ in range(25):
            i, j = rng.choice(len(free), size=2)
            a, b = free[i], free[j]
            got = line_of_sight(grid, a, b, corner_cutting=corner_cutting)
            assert got == reference_sight(grid, a, b, corner_cutting), (seed, a, b)
            checked += got
    assert checked > 50  # enough segments were in sight for the test to mean something


@pytest.mark.parametrize("corner_cutting", [False, True])
def test_thetastar_paths_are_in_sight_and_no_longer_than_octile(corner_cutting: bool) -> None:
    moves = Moves(corner_cutting=corner_cutting)
    solved = 0
    for seed in range(60):
        grid = random_grid(seed)
        free = [(int(x), int(y)) for y, x in np.argwhere(~grid.blocked)]
        rng = np.random.default_rng(seed)
        i, j = rng.choice(len(free), size=2)
        start, goal = free[i], free[j]
        try:
            octile = astar(grid, start, goal, moves=moves).cost
        except NoPathError:
            with pytest.raises(NoPathError):
                thetastar(grid, start, goal, moves=moves)
            continue
        path = thetastar(grid, start, goal, moves=moves)
        for a, b in itertools.pairwise(path.cells):
            assert reference_sight(grid, a, b, corner_cutting), (seed, a, b)
        euclid = math.dist(start, goal)
        assert euclid - 1e-9 <= path.cost <= octile + 1e-9, seed
        assert path.length_m == pytest.approx(path.cost * grid.resolution_m)
        solved += 1
    assert solved > 30


def test_thetastar_against_the_octile_optimum_on_moving_ai() -> None:
    grid = read_map(MOVINGAI / "den312d.map")
    ratios = []
    for s in read_scenarios(MOVINGAI / "den312d.map.scen")[::6]:
        path = plan(grid, s.start, s.goal, planner="thetastar")
        assert path.cost <= s.optimal_length + 1e-9
        ratios.append(path.cost / s.optimal_length)
    assert min(ratios) < 0.97  # straight lines do beat the 8-connected optimum somewhere


def test_an_open_field_is_one_straight_segment() -> None:
    grid = Grid.from_occupancy(np.zeros((20, 30), dtype=bool))
    path = thetastar(grid, (0, 0), (29, 7))
    assert path.cells == ((0, 0), (29, 7))
    assert path.cost == pytest.approx(math.hypot(29, 7))


def test_validation_rejects_a_segment_through_a_wall() -> None:
    grid = Grid.from_ascii(
        """
        .....
        ..#..
        .....
        """.replace(" ", "")
    )
    validate_any_angle(grid, [(0, 1), (2, 2), (4, 1)], (0, 1), (4, 1), Moves(), "t")
    with pytest.raises(InvalidPathError, match="not in sight"):
        validate_any_angle(grid, [(0, 1), (4, 1)], (0, 1), (4, 1), Moves(), "t")
    with pytest.raises(InvalidPathError, match="runs"):
        validate_any_angle(grid, [(0, 1), (2, 2)], (0, 1), (4, 1), Moves(), "t")


def test_thetastar_refuses_what_it_cannot_measure() -> None:
    grid = Grid.from_occupancy(np.zeros((4, 4), dtype=bool))
    with pytest.raises(UnsupportedGridError, match="traversal costs"):
        thetastar(grid.with_cost(np.full((4, 4), 2.0)), (0, 0), (3, 3))
    with pytest.raises(UnsupportedGridError, match="8-connected"):
        thetastar(grid, (0, 0), (3, 3), moves=Moves(connectivity=4))
    with pytest.raises(UnsupportedGridError, match="hops"):
        thetastar(grid, (0, 0), (3, 3), metric="hops")
