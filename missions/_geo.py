"""Cells to WGS84 and back, through a local east-north-up frame at the grid's south-west corner.

The grid frame is the ENU frame turned anticlockwise by ``rotation_deg``: a cell's centre
``((x + 0.5) s, (y + 0.5) s)`` in grid metres becomes east/north by that rotation, and pymap3d
(a well-kept geodesy library, WGS84 ellipsoid) maps east/north/up to latitude and longitude.

The grid is the ENU *plane* (up = 0), so a point far from the origin lies above the ellipsoid
(196 m at 50 km); its latitude and longitude are those of the ground point straight below it
along the ellipsoid normal. The inverse must undo exactly that: converting the ground point
back with the origin's height would move it sideways by 1.5 m at 50 km, so
:func:`latlon_to_grid_m` solves for the plane point whose normal passes through the position
(a fixed-point iteration on the height, converged to well under a millimetre in three steps).
"""

from __future__ import annotations

import math

import pymap3d

from missions._errors import GeoreferenceError
from planners import Cell, Georef

_TOLERANCE_M = 1e-6
_MAX_ITERATIONS = 12


def grid_to_enu(georef: Georef, gx_m: float, gy_m: float) -> tuple[float, float]:
    """Grid metres (x along the grid's columns, y along its rows) -> east, north metres."""
    r = math.radians(georef.rotation_deg)
    c, s = math.cos(r), math.sin(r)
    return (gx_m * c - gy_m * s, gx_m * s + gy_m * c)


def enu_to_grid(georef: Georef, east_m: float, north_m: float) -> tuple[float, float]:
    """East, north metres -> grid metres (the inverse of :func:`grid_to_enu`)."""
    r = math.radians(georef.rotation_deg)
    c, s = math.cos(r), math.sin(r)
    return (east_m * c + north_m * s, -east_m * s + north_m * c)


def grid_m_to_latlon(georef: Georef, gx_m: float, gy_m: float) -> tuple[float, float]:
    """A point in grid metres from the south-west corner -> (latitude, longitude) degrees."""
    east, north = grid_to_enu(georef, gx_m, gy_m)
    lat, lon, _ = pymap3d.enu2geodetic(
        east, north, 0.0, georef.origin_lat_deg, georef.origin_lon_deg, georef.origin_alt_m
    )
    return (float(lat), float(lon))


def latlon_to_grid_m(georef: Georef, lat_deg: float, lon_deg: float) -> tuple[float, float]:
    """(latitude, longitude) degrees -> grid metres from the south-west corner."""
    if not (math.isfinite(lat_deg) and math.isfinite(lon_deg)):
        raise GeoreferenceError(reason=f"position {lat_deg}, {lon_deg} is not a number")
    if not (-90.0 <= lat_deg <= 90.0 and -180.0 <= lon_deg <= 180.0):
        raise GeoreferenceError(reason=f"position {lat_deg}, {lon_deg} is not on Earth")
    lat0, lon0, h0 = georef.origin_lat_deg, georef.origin_lon_deg, georef.origin_alt_m
    height = h0
    east = north = 0.0
    for _ in range(_MAX_ITERATIONS):
        e, n, _u = pymap3d.geodetic2enu(lat_deg, lon_deg, height, lat0, lon0, h0)
        moved = math.hypot(float(e) - east, float(n) - north)
        east, north = float(e), float(n)
        if moved < _TOLERANCE_M:
            break
        # The height at which the ENU plane point (east, north, 0) sits over the ellipsoid.
        _lat, _lon, h = pymap3d.enu2geodetic(east, north, 0.0, lat0, lon0, h0)
        height = float(h)
    else:
        raise GeoreferenceError(reason=f"position {lat_deg}, {lon_deg} is too far from the grid")
    return enu_to_grid(georef, east, north)


def cell_to_latlon(georef: Georef, cell: Cell) -> tuple[float, float]:
    """A cell's centre -> (latitude, longitude) degrees.

    >>> g = Georef(origin_lat_deg=-35.0, origin_lon_deg=149.0, cell_size_m=10.0)
    >>> lat, lon = cell_to_latlon(g, (0, 0))
    >>> latlon_to_cell(g, lat, lon)
    (0, 0)
    """
    s = georef.cell_size_m
    return grid_m_to_latlon(georef, (cell[0] + 0.5) * s, (cell[1] + 0.5) * s)


def latlon_to_cell(georef: Georef, lat_deg: float, lon_deg: float) -> Cell:
    """The cell containing a position (it may lie outside the grid: check ``in_bounds``)."""
    gx, gy = latlon_to_grid_m(georef, lat_deg, lon_deg)
    s = georef.cell_size_m
    return (math.floor(gx / s), math.floor(gy / s))
