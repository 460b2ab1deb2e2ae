"""The forest's terrain: what a vehicle cannot cross, what burns and how well, and the ground's
height.

Fuel follows the two classes of Alexandridis et al. (2008, Applied Mathematics and Computation
204:191-201, Table 1): vegetation *type* (agricultural, thickets, pine) and vegetation
*density* (sparse, normal, dense). A cell with no fuel (rock, water, a road, a firebreak) never
burns. Obstacles are a separate layer, the one the UGV plans around: a stand of pine is an
obstacle that burns, a pond is an obstacle that does not, a clearing is neither.

Map files say which is which through the Moving AI terrain letters (Sturtevant 2012): ``T``
(trees) is an obstacle with dense pine, ``W`` (water) and ``@``/``O`` (out of bounds) are
obstacles without fuel, and passable ground (``.``, ``G``, ``S``) carries normal thickets. ASCII
drawings and ``.npy`` arrays carry thickets of normal density on every free cell and no fuel on
obstacles (rock).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum
from pathlib import Path as FsPath

import numpy as np
import numpy.typing as npt

from planners import Georef, Grid, read_map


class Vegetation(IntEnum):
    """Alexandridis et al. (2008) vegetation types, with ``NONE`` for cells without fuel."""

    NONE = 0
    AGRICULTURAL = 1
    THICKETS = 2
    PINE = 3


class Density(IntEnum):
    """Alexandridis et al. (2008) vegetation densities."""

    SPARSE = 0
    NORMAL = 1
    DENSE = 2


# Alexandridis et al. (2008) Table 1: p_veg by type and p_den by density. NONE never burns, so
# its value is never read (the no-fuel mask stops spread first).
P_VEG = np.array([0.0, -0.3, 0.0, 0.4])
P_DEN = np.array([-0.4, 0.0, 0.3])

# Moving AI letters: obstacle and fuel of each.
_MOVINGAI_FUEL = {
    ".": Vegetation.THICKETS,
    "G": Vegetation.THICKETS,
    "S": Vegetation.THICKETS,
    "T": Vegetation.PINE,
}
_MOVINGAI_TREES = frozenset("T")


def _frozen(array: npt.NDArray[np.generic]) -> npt.NDArray[np.generic]:
    out: npt.NDArray[np.generic] = np.array(array, copy=True)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class Terrain:
    """The grid the UGV drives on plus the fuel and height of each cell, all indexed ``[y, x]``.

    Examples
    --------
    >>> t = Terrain.from_grid(Grid.from_ascii('''
    ... ..#
    ... ...
    ... '''))
    >>> int(t.vegetation[1, 2]), int(t.vegetation[0, 0]), t.fuel_cells()
    (0, 2, 5)
    """

    grid: Grid
    vegetation: npt.NDArray[np.uint8]
    density: npt.NDArray[np.uint8]
    elevation_m: npt.NDArray[np.float64] | None = None
    has_fuel: npt.NDArray[np.bool_] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        shape = self.grid.occupied.shape
        veg = np.asarray(self.vegetation, dtype=np.uint8)
        den = np.asarray(self.density, dtype=np.uint8)
        for name, arr, top in (("vegetation", veg, 3), ("density", den, 2)):
            if arr.shape != shape:
                raise ValueError(f"{name} shape {arr.shape} differs from the grid {shape}")
            if arr.size and int(arr.max()) > top:
                raise ValueError(f"{name} codes must be 0..{top}, found {int(arr.max())}")
        object.__setattr__(self, "vegetation", _frozen(veg))
        object.__setattr__(self, "density", _frozen(den))
        if self.elevation_m is not None:
            elev = np.asarray(self.elevation_m, dtype=np.float64)
            if elev.shape != shape:
                raise ValueError(f"elevation shape {elev.shape} differs from the grid {shape}")
            if not np.isfinite(elev).all():
                raise ValueError("every elevation must be a finite number of metres")
            object.__setattr__(self, "elevation_m", _frozen(elev))
        object.__setattr__(self, "has_fuel", _frozen(veg != Vegetation.NONE))

    @classmethod
    def from_grid(
        cls,
        grid: Grid,
        *,
        vegetation: Vegetation = Vegetation.THICKETS,
        density: Density = Density.NORMAL,
        elevation_m: npt.ArrayLike | None = None,
    ) -> Terrain:
        """Uniform fuel on every free cell; obstacles carry none (rock)."""
        veg = np.where(grid.blocked, Vegetation.NONE, vegetation).astype(np.uint8)
        den = np.full(grid.occupied.shape, density, dtype=np.uint8)
        elev = None if elevation_m is None else np.asarray(elevation_m, dtype=np.float64)
        return cls(grid=grid, vegetation=veg, density=den, elevation_m=elev)

    @property
    def width(self) -> int:
        return self.grid.width

    @property
    def height(self) -> int:
        return self.grid.height

    def fuel_cells(self) -> int:
        return int(self.has_fuel.sum())

    def with_firebreak(self, cells: npt.NDArray[np.intp]) -> Terrain:
        """A copy with the fuel removed from ``cells`` (an ``(n, 2)`` array of x, y)."""
        veg = self.vegetation.copy()
        veg[cells[:, 1], cells[:, 0]] = Vegetation.NONE
        return Terrain(
            grid=self.grid, vegetation=veg, density=self.density, elevation_m=self.elevation_m
        )


def read_terrain(path: str | FsPath, *, georef: Georef | None = None) -> Terrain:
    """Read a map file into terrain, with fuel from its terrain letters (see the module notes).

    Raises
    ------
    planners.MapFormatError
        When the file cannot be read as a map.
    """
    p = FsPath(path)
    grid = read_map(p, georef=georef)
    if p.suffix == ".npy" or (p.suffix != ".map" and not _is_movingai(p)):
        return Terrain.from_grid(grid)
    text = p.read_text(encoding="ascii")  # read_map has read and checked it a moment ago
    lines = [line.rstrip("\r") for line in text.splitlines()]
    start = lines.index("map") + 1
    rows = lines[start : start + grid.height]
    veg = np.zeros(grid.occupied.shape, dtype=np.uint8)
    den = np.full(grid.occupied.shape, Density.NORMAL, dtype=np.uint8)
    for r, row in enumerate(rows):
        y = grid.height - 1 - r
        veg[y] = [_MOVINGAI_FUEL.get(c, Vegetation.NONE) for c in row]
        den[y] = [Density.DENSE if c in _MOVINGAI_TREES else Density.NORMAL for c in row]
    return Terrain(grid=grid, vegetation=veg, density=den)


def _is_movingai(p: FsPath) -> bool:
    with p.open("rb") as f:
        return f.read(5) == b"type "
