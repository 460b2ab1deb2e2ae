"""The occupancy grid every planner runs on.

Canonical cells are ``(x, y)``: x east, y north, ``(0, 0)`` the south-west cell. Arrays are
indexed ``[y, x]``, so row 0 of an array is the *southern* row (the ROS ``OccupancyGrid`` and
Foxglove ``Grid`` layout). Text formats draw north at the top; their readers flip rows.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from planners._errors import BlockedCellError, OutOfGridError

Cell = tuple[int, int]
BoolArray = npt.NDArray[np.bool_]
FloatArray = npt.NDArray[np.float64]

# Above this a grid is refused before any array is allocated: 10^8 cells of bool and float
# state is several GiB across a planner's arrays, enough to swap a 24 GiB machine. Map files
# check it before reading (planners/_mapfiles.py), a Grid built in memory here.
MAX_CELLS = 50_000_000


def _check_cells(shape: tuple[int, ...]) -> None:
    if len(shape) == 2 and shape[0] * shape[1] > MAX_CELLS:
        raise ValueError(
            f"a {shape[1]} x {shape[0]} grid has {shape[0] * shape[1]} cells, more than the "
            f"{MAX_CELLS} a planner can hold in memory"
        )


@dataclass(frozen=True, slots=True, kw_only=True)
class Georef:
    """Where the grid lies on Earth: its south-west *corner*, cell size and rotation.

    ``rotation_deg`` turns the grid's x axis anticlockwise from east (a compass heading of
    ``90 - rotation_deg``).
    """

    origin_lat_deg: float = 0.0
    origin_lon_deg: float = 0.0
    origin_alt_m: float = 0.0
    cell_size_m: float = 1.0
    rotation_deg: float = 0.0

    def __post_init__(self) -> None:
        if not -90.0 <= self.origin_lat_deg <= 90.0:
            raise ValueError(f"origin latitude {self.origin_lat_deg} is not in -90..90 degrees")
        if not -180.0 <= self.origin_lon_deg <= 180.0:
            raise ValueError(f"origin longitude {self.origin_lon_deg} is not in -180..180 degrees")
        if not (math.isfinite(self.cell_size_m) and self.cell_size_m > 0):
            raise ValueError(f"cell size {self.cell_size_m} m must be a positive number")
        if not math.isfinite(self.rotation_deg):
            raise ValueError(f"rotation {self.rotation_deg} degrees is not a number")


def _frozen(array: npt.NDArray[np.generic]) -> npt.NDArray[Any]:
    out: npt.NDArray[Any] = np.array(array, copy=True)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class Grid:
    """A frozen occupancy grid with optional traversal costs and a georeference.

    Parameters
    ----------
    occupied : bool array ``[y, x]``
        True where a vehicle cannot go.
    cost : float array ``[y, x]`` or None
        Traversal cost of entering each cell, at least 1; ``inf`` blocks the cell. None means
        every free cell costs 1 (a uniform grid).
    georef : Georef
        The south-west corner on Earth and the cell size.

    Examples
    --------
    >>> g = Grid.from_ascii('''
    ... ..#
    ... ...
    ... ''')
    >>> g.width, g.height, g.is_free((2, 1)), g.is_free((2, 0))
    (3, 2, False, True)
    """

    occupied: BoolArray
    cost: FloatArray | None = None
    georef: Georef = field(default_factory=Georef)
    blocked: BoolArray = field(init=False, repr=False)
    # Computed once: auto asks on every query, and the answer is a pass over the whole grid.
    _uniform: bool = field(init=False, repr=False)

    def __post_init__(self) -> None:
        occupied = np.asarray(self.occupied)
        if occupied.ndim != 2 or occupied.shape[0] < 1 or occupied.shape[1] < 1:
            raise ValueError(f"occupancy must be a non-empty 2-D array, got shape {occupied.shape}")
        _check_cells(occupied.shape)
        occupied = _frozen(occupied.astype(np.bool_))
        object.__setattr__(self, "occupied", occupied)
        blocked = occupied
        if self.cost is not None:
            cost = np.asarray(self.cost, dtype=np.float64)
            if cost.shape != occupied.shape:
                raise ValueError(f"cost shape {cost.shape} differs from grid {occupied.shape}")
            if np.isnan(cost).any() or (cost < 1.0).any():
                raise ValueError("every traversal cost must be >= 1 (inf blocks a cell)")
            object.__setattr__(self, "cost", _frozen(cost))
            blocked = occupied | np.isinf(cost)
        object.__setattr__(self, "blocked", _frozen(blocked))
        uniform = self.cost is None or bool(np.all(self.cost[~blocked] == 1.0))
        object.__setattr__(self, "_uniform", uniform)

    # -- constructors ----------------------------------------------------------------------

    @classmethod
    def from_occupancy(
        cls,
        occupied: npt.ArrayLike,
        *,
        cost: npt.ArrayLike | None = None,
        georef: Georef | None = None,
    ) -> Grid:
        """A grid from an array indexed ``[y, x]`` with row 0 the southern row.

        Raises ``ValueError`` for more than ``MAX_CELLS`` cells, before converting anything.
        """
        _check_cells(np.shape(occupied))
        return cls(
            occupied=np.asarray(occupied, dtype=np.bool_),
            cost=None if cost is None else np.asarray(cost, dtype=np.float64),
            georef=georef or Georef(),
        )

    @classmethod
    def from_ascii(cls, text: str, *, georef: Georef | None = None) -> Grid:
        """A grid drawn as text, north at the top: ``.`` free, ``#`` blocked.

        Other characters the drawings use (``S``, ``G``, ``*``, ``o``) count as free.
        """
        from planners._mapfiles import parse_ascii

        return parse_ascii(text, georef=georef)

    @classmethod
    def from_file(cls, path: str, *, georef: Georef | None = None) -> Grid:
        """A grid from a Moving AI ``.map``, an ASCII ``.txt``/``.grid`` or a ``.npy`` file."""
        from planners._mapfiles import read_map

        return read_map(path, georef=georef)

    # -- shape and cells -------------------------------------------------------------------

    @property
    def width(self) -> int:
        return int(self.occupied.shape[1])

    @property
    def height(self) -> int:
        return int(self.occupied.shape[0])

    @property
    def resolution_m(self) -> float:
        return self.georef.cell_size_m

    @property
    def uniform(self) -> bool:
        """True when every free cell costs 1 (what JPS and the Moving AI optima assume)."""
        return self._uniform

    def in_bounds(self, cell: Cell) -> bool:
        x, y = cell
        return 0 <= x < self.width and 0 <= y < self.height

    def is_free(self, cell: Cell) -> bool:
        """True when the cell is on the grid and a vehicle may enter it."""
        return self.in_bounds(cell) and not bool(self.blocked[cell[1], cell[0]])

    def cell_cost(self, cell: Cell) -> float:
        """The cost of entering ``cell`` (1 on a uniform grid, ``inf`` when blocked)."""
        x, y = cell
        if self.blocked[y, x]:
            return math.inf
        return 1.0 if self.cost is None else float(self.cost[y, x])

    def check_endpoint(self, role: str, cell: Cell) -> None:
        """Raise the error a person can act on when ``cell`` cannot start or end a path."""
        if not self.in_bounds(cell):
            raise OutOfGridError(role=role, cell=cell, width=self.width, height=self.height)
        if self.blocked[cell[1], cell[0]]:
            raise BlockedCellError(role=role, cell=cell)

    def free_cells(self) -> int:
        return int((~self.blocked).sum())

    # -- derived grids ---------------------------------------------------------------------

    def with_blocked(self, cells: Iterable[Cell]) -> Grid:
        """A copy with ``cells`` made obstacles (a fire, a fallen tree)."""
        occupied = self.occupied.copy()
        for x, y in cells:
            if self.in_bounds((x, y)):
                occupied[y, x] = True
        return Grid(occupied=occupied, cost=self.cost, georef=self.georef)

    def with_cost(self, cost: npt.ArrayLike | None) -> Grid:
        """A copy with new traversal costs (terrain, the risk near a burning cell)."""
        return Grid(
            occupied=self.occupied,
            cost=None if cost is None else np.asarray(cost, dtype=np.float64),
            georef=self.georef,
        )

    def with_georef(self, georef: Georef) -> Grid:
        return Grid(occupied=self.occupied, cost=self.cost, georef=georef)

    def to_ascii(self, marks: dict[Cell, str] | None = None) -> str:
        """The grid as text, north at the top; ``marks`` draws characters over cells."""
        from planners._mapfiles import format_ascii

        return format_ascii(self, marks or {})

    def to_movingai(self) -> str:
        """The grid as a Moving AI ``.map`` (``@`` for blocked cells)."""
        from planners._mapfiles import format_movingai

        return format_movingai(self)

    def __repr__(self) -> str:
        weighted = "" if self.cost is None else ", weighted"
        return (
            f"Grid({self.width} x {self.height}, {int(self.blocked.sum())} blocked{weighted}, "
            f"{self.georef.cell_size_m} m cells)"
        )
