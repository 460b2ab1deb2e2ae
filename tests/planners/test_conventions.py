import itertools

import pytest

from planners import (
    from_first_quadrant,
    from_matrix,
    from_number,
    from_quadrant,
    quadrant_number,
    to_first_quadrant,
    to_matrix,
    to_number,
    to_quadrant,
)

SIZES = [(1, 1), (5, 5), (10, 10), (4, 7), (20, 20)]


@pytest.mark.parametrize(("width", "height"), SIZES)
def test_every_adapter_round_trips_every_cell(width, height):
    numbers = set()
    for cell in itertools.product(range(width), range(height)):
        assert from_quadrant(*to_quadrant(cell, width, height), width, height) == cell
        assert from_matrix(*to_matrix(cell, width, height), width, height) == cell
        s = to_number(cell, width, height)
        numbers.add(s)
        assert from_number(s, width, height) == cell
        assert from_first_quadrant(*to_first_quadrant(cell)) == cell
    assert numbers == set(range(1, width * height + 1))


def test_the_thesis_frames_agree_on_the_corners():
    # A 5 x 5 grid: the north-west cell is matrix (1, 1) and number 1; the south-east is
    # matrix (5, 5) and number 25; the actor's centre cell is quadrant (0, 0).
    assert to_matrix((0, 4), 5, 5) == (1, 1)
    assert to_number((0, 4), 5, 5) == 1
    assert to_matrix((4, 0), 5, 5) == (5, 5)
    assert to_number((4, 0), 5, 5) == 25
    assert to_quadrant((2, 2), 5, 5) == (0.0, 0.0)
    # Number s + n is the cell below s (ch. 6's move "s + n").
    assert from_number(1 + 5, 5, 5) == (0, 3)


def test_quadrants_follow_algorithm_1():
    assert quadrant_number(*to_quadrant((4, 4), 5, 5)) == 1
    assert quadrant_number(*to_quadrant((0, 4), 5, 5)) == 2
    assert quadrant_number(*to_quadrant((0, 0), 5, 5)) == 3
    assert quadrant_number(*to_quadrant((4, 0), 5, 5)) == 4
    assert quadrant_number(*to_quadrant((2, 4), 5, 5)) is None  # on the y axis


def test_adapters_refuse_cells_off_the_grid():
    with pytest.raises(ValueError, match="outside"):
        to_matrix((5, 0), 5, 5)
    with pytest.raises(ValueError, match=r"not in 1\.\.25"):
        from_number(26, 5, 5)
    with pytest.raises(ValueError, match="not a cell centre"):
        from_quadrant(0.25, 0.0, 5, 5)
