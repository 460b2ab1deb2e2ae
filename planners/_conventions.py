"""The thesis's four cell conventions, as adapters to and from the canonical cell.

Canonical: ``(x, y)``, x east, y north, ``(0, 0)`` the south-west cell. Nothing inside Fireline
holds a cell in any other form; a thesis planner converts at its door.

- Ch. 4, quadrant-centred: signed coordinates of a cell centre relative to the domain centre
  (where the actor waits), in cells. On an odd-sized grid they are integers and the centre
  cell is ``(0, 0)``; on an even-sized grid every coordinate is an odd multiple of 0.5.
- Ch. 5, matrix: ``(row, col)`` from ``(1, 1)`` at the top-left (north-west) cell.
- Ch. 6, row-major numbering: integers from 1 at the top-left cell, left to right, then down.
- Ch. 8, first quadrant (Fig. 8.2.1 labels the bottom row ``0,0 1,0 ... 9,0``): ``(x, y)`` from
  ``(0, 0)`` at the bottom-left, x east, which is the canonical cell itself; the adapter exists so
  that the thesis's code says which frame it means.
- Ch. 7 and 9, first quadrant *transposed*: Figs. 7.2.1 and 9.3.1 label the top row of a 5 x 5
  grid ``4,0 4,1 ... 4,4`` and the graphs of 7.5 say "horizontal axis - y coordinate, vertical
  axis - x coordinate", so there ``x`` counts rows up from the bottom (north) and ``y`` counts
  columns (east): the thesis's ``(x, y)`` is the canonical ``(y, x)``. It matters because the
  genetic planner sorts its via points by x and mutates them in y, and the ant colony's RIGHT
  move is ``y + 1``.
"""

from __future__ import annotations

from planners._grid import Cell


def _check(cell: Cell, width: int, height: int) -> None:
    if not (0 <= cell[0] < width and 0 <= cell[1] < height):
        raise ValueError(f"cell {cell} is outside the {width} x {height} grid")


def to_quadrant(cell: Cell, width: int, height: int) -> tuple[float, float]:
    """Ch. 4: canonical cell -> signed coordinates about the domain centre.

    >>> to_quadrant((4, 0), 5, 5), to_quadrant((0, 0), 4, 4)
    ((2.0, -2.0), (-1.5, -1.5))
    """
    _check(cell, width, height)
    return (cell[0] + 0.5 - width / 2, cell[1] + 0.5 - height / 2)


def from_quadrant(xc: float, yc: float, width: int, height: int) -> Cell:
    """Ch. 4: signed coordinates about the domain centre -> canonical cell.

    >>> from_quadrant(-1.5, -1.5, 4, 4)
    (0, 0)
    """
    x, y = xc - 0.5 + width / 2, yc - 0.5 + height / 2
    if x != int(x) or y != int(y):
        raise ValueError(f"({xc}, {yc}) is not a cell centre of a {width} x {height} grid")
    cell = (int(x), int(y))
    _check(cell, width, height)
    return cell


def quadrant_number(xc: float, yc: float) -> int | None:
    """Ch. 4 Algorithm 1: the quadrant (1-4) of a signed position, None on an axis.

    >>> [quadrant_number(x, y) for x, y in ((1, 2), (-1, 2), (-1, -2), (1, -2), (0, 3))]
    [1, 2, 3, 4, None]
    """
    if xc > 0 and yc > 0:
        return 1
    if xc < 0 < yc:
        return 2
    if xc < 0 and yc < 0:
        return 3
    if xc > 0 > yc:
        return 4
    return None


def to_matrix(cell: Cell, width: int, height: int) -> tuple[int, int]:
    """Ch. 5: canonical cell -> ``(row, col)`` from ``(1, 1)`` at the top left.

    >>> to_matrix((0, 4), 5, 5), to_matrix((0, 0), 5, 5)
    ((1, 1), (5, 1))
    """
    _check(cell, width, height)
    return (height - cell[1], cell[0] + 1)


def from_matrix(row: int, col: int, width: int, height: int) -> Cell:
    """Ch. 5: ``(row, col)`` from ``(1, 1)`` at the top left -> canonical cell."""
    cell = (col - 1, height - row)
    _check(cell, width, height)
    return cell


def to_number(cell: Cell, width: int, height: int) -> int:
    """Ch. 6: canonical cell -> row-major number from 1 at the top left.

    >>> to_number((0, 2), 3, 3), to_number((2, 0), 3, 3)
    (1, 9)
    """
    _check(cell, width, height)
    return (height - 1 - cell[1]) * width + cell[0] + 1


def from_number(s: int, width: int, height: int) -> Cell:
    """Ch. 6: row-major number from 1 at the top left -> canonical cell."""
    if not 1 <= s <= width * height:
        raise ValueError(f"cell number {s} is not in 1..{width * height}")
    row, col = divmod(s - 1, width)
    return (col, height - 1 - row)


def to_first_quadrant(cell: Cell) -> Cell:
    """Ch. 7-9: canonical cell -> first-quadrant ``(x, y)`` (the same numbers)."""
    return (cell[0], cell[1])


def from_first_quadrant(x: int, y: int) -> Cell:
    """Ch. 7-9: first-quadrant ``(x, y)`` -> canonical cell (the same numbers)."""
    return (x, y)


def to_transposed_quadrant(cell: Cell) -> Cell:
    """Ch. 7 and 9: canonical cell -> the thesis's ``(x, y)`` = (row from the bottom, column).

    >>> to_transposed_quadrant((1, 4))
    (4, 1)
    """
    return (cell[1], cell[0])


def from_transposed_quadrant(x: int, y: int) -> Cell:
    """Ch. 7 and 9: the thesis's ``(x, y)`` = (row from the bottom, column) -> canonical cell.

    >>> from_transposed_quadrant(4, 1)
    (1, 4)
    """
    return (y, x)
