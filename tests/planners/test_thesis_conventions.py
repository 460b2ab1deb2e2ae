"""The thesis's cell conventions: every adapter round-trips with the canonical cell."""

from __future__ import annotations

import itertools

import pytest

from planners._conventions import (
    from_first_quadrant,
    from_matrix,
    from_number,
    from_quadrant,
    from_transposed_quadrant,
    to_first_quadrant,
    to_matrix,
    to_number,
    to_quadrant,
    to_transposed_quadrant,
)

SIZES = [(1, 1), (5, 5), (10, 10), (7, 4), (4, 9)]


@pytest.mark.parametrize(("width", "height"), SIZES)
def test_every_adapter_round_trips_every_cell(width: int, height: int) -> None:
    for cell in itertools.product(range(width), range(height)):
        assert from_quadrant(*to_quadrant(cell, width, height), width, height) == cell
        assert from_matrix(*to_matrix(cell, width, height), width, height) == cell
        assert from_number(to_number(cell, width, height), width, height) == cell
        assert from_first_quadrant(*to_first_quadrant(cell)) == cell
        assert from_transposed_quadrant(*to_transposed_quadrant(cell)) == cell


def test_fig_5_2_1_matrix_corners() -> None:
    # (1, 1) top left, (m, n) bottom right.
    assert to_matrix((0, 9), 10, 10) == (1, 1)
    assert to_matrix((9, 0), 10, 10) == (10, 10)


def test_fig_6_3_1_numbering_runs_along_rows_from_the_top_left() -> None:
    assert to_number((0, 19), 20, 20) == 1
    assert to_number((19, 19), 20, 20) == 20
    assert to_number((0, 18), 20, 20) == 21
    assert to_number((19, 0), 20, 20) == 400


def test_figs_7_2_1_and_9_3_1_put_x_up_the_rows() -> None:
    # The top-left cell of the 5 x 5 drawing is labelled "4,0", the bottom-right "0,4".
    assert to_transposed_quadrant((0, 4)) == (4, 0)
    assert to_transposed_quadrant((4, 0)) == (0, 4)


def test_fig_8_2_1_puts_x_along_the_rows() -> None:
    # The top-left cell of the 10 x 10 drawing is labelled "0,9".
    assert to_first_quadrant((0, 9)) == (0, 9)


def test_an_even_grid_has_no_cell_on_the_quadrant_axes() -> None:
    # Ch. 4's actor waits at the centre of the domain: on a 20 x 20 grid, a cell corner.
    coords = {to_quadrant(c, 20, 20) for c in itertools.product(range(20), range(20))}
    assert all(x != 0 and y != 0 for x, y in coords)


@pytest.mark.parametrize(
    "bad",
    [
        lambda: to_matrix((5, 0), 5, 5),
        lambda: from_number(26, 5, 5),
        lambda: from_quadrant(0.5, 0, 5, 5),
    ],
)
def test_cells_off_the_grid_are_refused(bad: object) -> None:
    with pytest.raises(ValueError, match=r"outside|not"):
        bad()  # type: ignore[operator]
