"""The georeference: cells to WGS84 and back, checked against an independent ENU construction
(ECEF by the textbook formulas, pymap3d only for ECEF -> geodetic) to a millimetre over 50 km."""

from __future__ import annotations

import math

import numpy as np
import pymap3d
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from missions import (
    GeoreferenceError,
    cell_to_latlon,
    grid_m_to_latlon,
    latlon_to_cell,
    latlon_to_grid_m,
)
from planners import Georef

A = 6378137.0
F = 1 / 298.257223563
E2 = F * (2 - F)


def ecef(lat_deg: float, lon_deg: float, h: float) -> np.ndarray:
    lat, lon = math.radians(lat_deg), math.radians(lon_deg)
    n = A / math.sqrt(1 - E2 * math.sin(lat) ** 2)
    return np.array(
        [
            (n + h) * math.cos(lat) * math.cos(lon),
            (n + h) * math.cos(lat) * math.sin(lon),
            (n * (1 - E2) + h) * math.sin(lat),
        ]
    )


def expected_latlon(g: Georef, gx: float, gy: float) -> tuple[float, float]:
    """Rotate grid metres to east/north, lift through the ENU basis at the origin."""
    r = math.radians(g.rotation_deg)
    east = gx * math.cos(r) - gy * math.sin(r)
    north = gx * math.sin(r) + gy * math.cos(r)
    lat0, lon0 = math.radians(g.origin_lat_deg), math.radians(g.origin_lon_deg)
    e_hat = np.array([-math.sin(lon0), math.cos(lon0), 0.0])
    n_hat = np.array(
        [-math.sin(lat0) * math.cos(lon0), -math.sin(lat0) * math.sin(lon0), math.cos(lat0)]
    )
    p = ecef(g.origin_lat_deg, g.origin_lon_deg, g.origin_alt_m) + east * e_hat + north * n_hat
    lat, lon, _h = pymap3d.ecef2geodetic(*p)
    return float(lat), float(lon)


def ground_distance_m(a: tuple[float, float], b: tuple[float, float]) -> float:
    return float(np.linalg.norm(ecef(a[0], a[1], 0.0) - ecef(b[0], b[1], 0.0)))


ORIGINS = [(-35.363261, 149.165230, 584.0), (51.4779, -0.0015, 45.0), (68.9, 33.1, 0.0)]


@pytest.mark.parametrize(("lat0", "lon0", "alt0"), ORIGINS)
@pytest.mark.parametrize("rotation", [0.0, 27.5, -90.0, 180.0])
def test_forward_agrees_with_an_independent_enu_to_a_millimetre_over_50_km(
    lat0: float, lon0: float, alt0: float, rotation: float
) -> None:
    g = Georef(origin_lat_deg=lat0, origin_lon_deg=lon0, origin_alt_m=alt0, rotation_deg=rotation)
    for gx, gy in [(50_000.0, 0.0), (0.0, 50_000.0), (35_355.3, 35_355.3), (-20_000.0, 45_000.0)]:
        got = grid_m_to_latlon(g, gx, gy)
        assert ground_distance_m(got, expected_latlon(g, gx, gy)) < 1e-3


@settings(max_examples=150, deadline=None)
@given(
    lat0=st.floats(-80, 80),
    lon0=st.floats(-179, 179),
    rotation=st.floats(-180, 180),
    gx=st.floats(-50_000, 50_000),
    gy=st.floats(-50_000, 50_000),
)
def test_grid_metres_round_trip_to_a_millimetre(
    lat0: float, lon0: float, rotation: float, gx: float, gy: float
) -> None:
    g = Georef(origin_lat_deg=lat0, origin_lon_deg=lon0, rotation_deg=rotation)
    lat, lon = grid_m_to_latlon(g, gx, gy)
    bx, by = latlon_to_grid_m(g, lat, lon)
    assert math.hypot(bx - gx, by - gy) < 1e-3


def test_every_cell_of_a_50_km_grid_maps_back_to_itself() -> None:
    g = Georef(origin_lat_deg=-35.36, origin_lon_deg=149.16, cell_size_m=10.0, rotation_deg=33.0)
    rng = np.random.default_rng(5)
    for x, y in rng.integers(0, 5000, size=(300, 2)):
        cell = (int(x), int(y))
        assert latlon_to_cell(g, *cell_to_latlon(g, cell)) == cell


def test_rotation_turns_the_grid_anticlockwise_from_east() -> None:
    north_up = Georef(origin_lat_deg=10.0, origin_lon_deg=20.0, rotation_deg=90.0)
    lat, lon = grid_m_to_latlon(north_up, 1000.0, 0.0)  # along the grid's x axis
    assert lat > 10.0 + 0.008
    assert abs(lon - 20.0) < 1e-9
    plain = Georef(origin_lat_deg=10.0, origin_lon_deg=20.0)
    lat, lon = grid_m_to_latlon(plain, 1000.0, 0.0)
    assert lon > 20.0
    assert abs(lat - 10.0) < 1e-6


def test_a_cell_centre_is_half_a_cell_in_from_the_south_west_corner() -> None:
    g = Georef(origin_lat_deg=0.0, origin_lon_deg=0.0, cell_size_m=10.0)
    gx, gy = latlon_to_grid_m(g, *cell_to_latlon(g, (3, 7)))
    assert (gx, gy) == pytest.approx((35.0, 75.0), abs=1e-6)


@pytest.mark.parametrize(
    ("lat", "lon"), [(math.nan, 0.0), (0.0, math.inf), (91.0, 0.0), (0.0, 181.0)]
)
def test_positions_not_on_earth_are_refused(lat: float, lon: float) -> None:
    g = Georef()
    with pytest.raises(GeoreferenceError):
        latlon_to_grid_m(g, lat, lon)
