"""The exact straight lines the thesis planners share (ch. 4's line, ch. 7's segments)."""

from __future__ import annotations

import itertools
import math

import numpy as np

from planners._thesis import crossed_cells, dedupe_consecutive, line_cells, round_half_away


def test_rounding_is_matlabs() -> None:
    assert [round_half_away(v) for v in (0.5, 1.5, 2.5, -0.5, -1.5)] == [1, 2, 3, -1, -2]


def test_line_cells_are_one_move_apart_and_lie_on_the_segment() -> None:
    rng = np.random.default_rng(7)
    for _ in range(300):
        a = (int(rng.integers(0, 12)), int(rng.integers(0, 12)))
        b = (int(rng.integers(0, 12)), int(rng.integers(0, 12)))
        cells = line_cells(a, b)
        assert cells[0] == a
        assert cells[-1] == b
        assert len(cells) == max(abs(b[0] - a[0]), abs(b[1] - a[1])) + 1
        for p, q in itertools.pairwise(cells):
            assert max(abs(q[0] - p[0]), abs(q[1] - p[1])) == 1
        assert set(cells) <= set(crossed_cells(a, b))


def test_crossed_cells_contain_every_sampled_point_and_are_ordered() -> None:
    rng = np.random.default_rng(8)
    for _ in range(120):
        a = (int(rng.integers(0, 9)), int(rng.integers(0, 9)))
        b = (int(rng.integers(0, 9)), int(rng.integers(0, 9)))
        crossed = crossed_cells(a, b)
        assert crossed[0] == a
        assert crossed[-1] == b
        for t in np.linspace(0.0, 1.0, 331):
            x = a[0] + (b[0] - a[0]) * t
            y = a[1] + (b[1] - a[1]) * t
            fx, fy = x + 0.5, y + 0.5
            if abs(fx - round(fx)) < 1e-9 or abs(fy - round(fy)) < 1e-9:
                continue  # on a cell boundary: in no cell's interior
            assert (math.floor(fx), math.floor(fy)) in crossed


def test_a_corner_crossing_touches_no_side_cell() -> None:
    assert crossed_cells((0, 0), (2, 2)) == [(0, 0), (1, 1), (2, 2)]
    assert crossed_cells((2, 2), (0, 0)) == [(2, 2), (1, 1), (0, 0)]


def test_dedupe_consecutive() -> None:
    assert dedupe_consecutive([(0, 0), (0, 0), (1, 1), (0, 0)]) == [(0, 0), (1, 1), (0, 0)]
