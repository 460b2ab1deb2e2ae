"""Fence and rally: MAVLink items both ways, and the grid's outline and obstacles as zones."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from missions import (
    Cmd,
    Fence,
    FenceCircle,
    FencePolygon,
    Home,
    MissionItemError,
    MissionType,
    RallyPoint,
    fence_from_items,
    fence_items,
    grid_fence,
    grid_m_to_latlon,
    latlon_to_grid_m,
    obstacle_rectangles,
    rally_from_items,
    rally_items,
)
from planners import Georef, Grid

FENCE = Fence(
    polygons=(
        FencePolygon(vertices=((1.0, 2.0), (1.0, 2.1), (1.1, 2.1)), inclusion=True),
        FencePolygon(
            vertices=((1.01, 2.01), (1.01, 2.02), (1.02, 2.02), (1.02, 2.01)), inclusion=False
        ),
    ),
    circles=(FenceCircle(lat_deg=1.05, lon_deg=2.05, radius_m=20.0, inclusion=False),),
    return_point=Home(lat_deg=1.001, lon_deg=2.001, alt_m=3.0),
)


def test_fence_items_follow_the_mavlink_fence_protocol() -> None:
    items = fence_items(FENCE)
    assert [int(i.command) for i in items] == [5000, 5001, 5001, 5001, 5002, 5002, 5002, 5002, 5004]
    assert [i.param1 for i in items[1:]] == [3, 3, 3, 4, 4, 4, 4, 20.0]
    assert {i.mission_type for i in items} == {MissionType.FENCE}
    assert fence_from_items(items) == FENCE


def test_rally_points_round_trip() -> None:
    pts = (RallyPoint(lat_deg=1.0, lon_deg=2.0, alt_m=0.0), RallyPoint(lat_deg=1.5, lon_deg=2.5))
    items = rally_items(pts)
    assert {i.command for i in items} == {Cmd.NAV_RALLY_POINT}
    assert {i.mission_type for i in items} == {MissionType.RALLY}
    assert rally_from_items(items) == pts
    with pytest.raises(MissionItemError):
        rally_from_items(fence_items(FENCE))


@pytest.mark.parametrize(
    ("cut", "reason"),
    [(slice(0, 3), "ends after 2"), (slice(1, 7), "ends after 3")],
)
def test_a_polygon_cut_short_is_refused(cut: slice, reason: str) -> None:
    with pytest.raises(MissionItemError, match=reason):
        fence_from_items(fence_items(FENCE)[cut])


def test_a_polygon_of_two_vertices_is_refused() -> None:
    items = fence_items(FENCE)[1:3]
    two = [dataclasses.replace(i, param1=2.0) for i in items]
    with pytest.raises(MissionItemError, match=">= 3"):
        fence_from_items(two)


def test_rectangles_cover_exactly_the_blocked_cells() -> None:
    rng = np.random.default_rng(11)
    for _ in range(20):
        blocked = rng.random((23, 31)) < 0.35
        cover = np.zeros(blocked.shape, dtype=int)
        for x0, y0, x1, y1 in obstacle_rectangles(blocked):
            cover[y0:y1, x0:x1] += 1
        assert np.array_equal(cover, blocked.astype(int))  # every cell once, no free cell


def test_grid_fence_places_outline_and_obstacles_on_earth() -> None:
    georef = Georef(origin_lat_deg=45.0, origin_lon_deg=7.0, cell_size_m=10.0, rotation_deg=30.0)
    grid = Grid.from_ascii(
        """
......
.##...
.##..#
......
""",
        georef=georef,
    )
    fence = grid_fence(grid)
    outline, *obstacles = fence.polygons
    assert outline.inclusion
    corners = [grid_m_to_latlon(georef, x, y) for x, y in ((0, 0), (60, 0), (60, 40), (0, 40))]
    assert outline.vertices == tuple(corners)
    boxes = []
    for poly in obstacles:
        assert not poly.inclusion
        pts = np.array([latlon_to_grid_m(georef, *v) for v in poly.vertices]) / 10.0
        boxes.append(
            tuple(np.round(pts.min(axis=0)).astype(int))
            + tuple(np.round(pts.max(axis=0)).astype(int))
        )
    assert sorted(boxes) == [(1, 1, 3, 3), (5, 1, 6, 2)]


def test_circles_cover_every_cell_of_their_cluster() -> None:
    georef = Georef(origin_lat_deg=45.0, origin_lon_deg=7.0, cell_size_m=10.0)
    grid = Grid.from_ascii(
        """
#.....
.#...#
......
""",
        georef=georef,
    )
    fence = grid_fence(grid, obstacles="circle")
    assert len(fence.circles) == 2  # the diagonal pair is one 8-connected cluster
    for x, y in zip(*np.nonzero(grid.blocked.T), strict=True):
        for cx, cy in ((x, y), (x + 1, y), (x, y + 1), (x + 1, y + 1)):
            corner = np.array([cx * 10.0, cy * 10.0])
            assert any(
                np.linalg.norm(corner - np.array(latlon_to_grid_m(georef, c.lat_deg, c.lon_deg)))
                <= c.radius_m + 1e-6
                for c in fence.circles
            )
    assert grid_fence(grid, obstacles="none").polygons == fence.polygons[:1]
