"""Geofence and rally points: to and from MAVLink items, and from a grid.

The items follow MAVLink's fence protocol (``MAV_MISSION_TYPE_FENCE``): a polygon is its
vertices in order, each a ``NAV_FENCE_POLYGON_VERTEX_*`` item whose ``param1`` is the vertex
count; a circle is one ``NAV_FENCE_CIRCLE_*`` item with the radius in ``param1``. ArduPilot and
PX4 both read them this way (ArduPilot ``AC_PolyFence_loader``, PX4 ``Geofence``).

From a grid: the outline is one inclusion polygon (the vehicle must stay on the map), and the
obstacles become exclusion zones. Polygons are exact: each 4-connected obstacle cluster is cut
into maximal rectangles whose union is the cluster, so a rectangle never covers a free cell
(an outline tracer would need holes, which MAVLink fences cannot express). Circles are compact
but conservative: one circle around each 8-connected cluster's bounding box, which may cover
free cells next to it; use them where fence storage is short.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Literal

import numpy as np
import numpy.typing as npt

from missions._errors import MissionItemError
from missions._geo import cell_to_latlon, grid_m_to_latlon
from missions._items import Cmd, Frame, MissionItem, MissionType
from missions._mission import Fence, FenceCircle, FencePolygon, Home, LatLon, RallyPoint
from planners import Cell, Grid

ObstacleShape = Literal["polygon", "circle", "none"]
OBSTACLE_SHAPES: tuple[ObstacleShape, ...] = ("polygon", "circle", "none")

_VERTEX = {
    True: Cmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION,
    False: Cmd.NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
}
_CIRCLE = {True: Cmd.NAV_FENCE_CIRCLE_INCLUSION, False: Cmd.NAV_FENCE_CIRCLE_EXCLUSION}


def _fence_item(command: Cmd, lat: float, lon: float, param1: float = 0.0) -> MissionItem:
    return MissionItem(
        command=command,
        frame=Frame.GLOBAL,
        param1=param1,
        lat_deg=lat,
        lon_deg=lon,
        autocontinue=False,
        mission_type=MissionType.FENCE,
    )


def fence_items(fence: Fence) -> list[MissionItem]:
    """The fence as ``MAV_MISSION_TYPE_FENCE`` items: return point, polygons, then circles.

    >>> f = Fence(circles=(FenceCircle(lat_deg=1.0, lon_deg=2.0, radius_m=30.0,
    ...                                inclusion=False),))
    >>> [(int(i.command), i.param1) for i in fence_items(f)]
    [(5004, 30.0)]
    """
    out: list[MissionItem] = []
    if fence.return_point is not None:
        rp = fence.return_point
        out.append(
            MissionItem(
                command=Cmd.NAV_FENCE_RETURN_POINT,
                frame=Frame.GLOBAL_RELATIVE_ALT,
                lat_deg=rp.lat_deg,
                lon_deg=rp.lon_deg,
                alt_m=rp.alt_m,
                autocontinue=False,
                mission_type=MissionType.FENCE,
            )
        )
    for poly in fence.polygons:
        n = len(poly.vertices)
        out.extend(_fence_item(_VERTEX[poly.inclusion], lat, lon, n) for lat, lon in poly.vertices)
    for c in fence.circles:
        out.append(_fence_item(_CIRCLE[c.inclusion], c.lat_deg, c.lon_deg, c.radius_m))
    return out


def fence_from_items(items: Sequence[MissionItem]) -> Fence:
    """Fence items back to a :class:`Fence` (the inverse of :func:`fence_items`).

    Raises
    ------
    MissionItemError
        A polygon cut short, a vertex count below 3 or changing inside a polygon, or a
        command that is not a fence item; ``seq`` names the item.
    """
    polygons: list[FencePolygon] = []
    circles: list[FenceCircle] = []
    return_point: Home | None = None
    i = 0
    while i < len(items):
        item = items[i]
        cmd = item.command
        if cmd == Cmd.NAV_FENCE_RETURN_POINT:
            return_point = Home(lat_deg=item.lat_deg, lon_deg=item.lon_deg, alt_m=item.alt_m)
            i += 1
        elif cmd in (Cmd.NAV_FENCE_CIRCLE_INCLUSION, Cmd.NAV_FENCE_CIRCLE_EXCLUSION):
            try:
                circles.append(
                    FenceCircle(
                        lat_deg=item.lat_deg,
                        lon_deg=item.lon_deg,
                        radius_m=item.param1,
                        inclusion=cmd == Cmd.NAV_FENCE_CIRCLE_INCLUSION,
                    )
                )
            except MissionItemError as exc:
                raise MissionItemError(reason=exc.reason, seq=i) from None
            i += 1
        elif cmd in (
            Cmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION,
            Cmd.NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
        ):
            count = item.param1
            if count != int(count) or count < 3:
                raise MissionItemError(
                    reason=f"polygon vertex count {count:g} must be an integer >= 3", seq=i
                )
            group = items[i : i + int(count)]
            for j, v in enumerate(group):
                if v.command != cmd or v.param1 != count:
                    raise MissionItemError(
                        reason=f"polygon of {int(count)} vertices ends after {j}", seq=i + j
                    )
            if len(group) < count:
                raise MissionItemError(
                    reason=f"polygon of {int(count)} vertices ends after {len(group)}",
                    seq=i + len(group),
                )
            polygons.append(
                FencePolygon(
                    vertices=tuple((v.lat_deg, v.lon_deg) for v in group),
                    inclusion=cmd == Cmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                )
            )
            i += int(count)
        else:
            raise MissionItemError(reason=f"command {cmd} is not a fence item", seq=i)
    return Fence(polygons=tuple(polygons), circles=tuple(circles), return_point=return_point)


def rally_items(points: Sequence[RallyPoint]) -> list[MissionItem]:
    """Rally points as ``MAV_MISSION_TYPE_RALLY`` items (``NAV_RALLY_POINT``)."""
    return [
        MissionItem(
            command=Cmd.NAV_RALLY_POINT,
            frame=Frame.GLOBAL_RELATIVE_ALT,
            lat_deg=p.lat_deg,
            lon_deg=p.lon_deg,
            alt_m=p.alt_m,
            autocontinue=False,
            mission_type=MissionType.RALLY,
        )
        for p in points
    ]


def rally_from_items(items: Sequence[MissionItem]) -> tuple[RallyPoint, ...]:
    for i, item in enumerate(items):
        if item.command != Cmd.NAV_RALLY_POINT:
            raise MissionItemError(reason=f"command {item.command} is not a rally point", seq=i)
    return tuple(RallyPoint(lat_deg=p.lat_deg, lon_deg=p.lon_deg, alt_m=p.alt_m) for p in items)


# -- from a grid ---------------------------------------------------------------------------


def _corners(grid: Grid, x0: float, y0: float, x1: float, y1: float) -> tuple[LatLon, ...]:
    s = grid.georef.cell_size_m
    # Anticlockwise in the grid frame, from the south-west corner.
    pts = ((x0, y0), (x1, y0), (x1, y1), (x0, y1))
    return tuple(grid_m_to_latlon(grid.georef, x * s, y * s) for x, y in pts)


def obstacle_rectangles(blocked: npt.NDArray[np.bool_]) -> list[tuple[int, int, int, int]]:
    """Cover the True cells of a ``[y, x]`` array with rectangles ``(x0, y0, x1, y1)`` (cells
    ``x0 <= x < x1``, ``y0 <= y < y1``): each row's runs, merged upwards while a run repeats.

    >>> obstacle_rectangles(np.array([[1, 1, 0], [1, 1, 0], [0, 0, 1]], dtype=bool))
    [(0, 0, 2, 2), (2, 2, 3, 3)]
    """
    height, width = blocked.shape
    open_runs: dict[tuple[int, int], int] = {}
    done: list[tuple[int, int, int, int]] = []
    for y in range(height + 1):
        runs: set[tuple[int, int]] = set()
        if y < height:
            row = blocked[y]
            x = 0
            while x < width:
                if row[x]:
                    start = x
                    while x < width and row[x]:
                        x += 1
                    runs.add((start, x))
                else:
                    x += 1
        for run in [r for r in open_runs if r not in runs]:
            done.append((run[0], open_runs.pop(run), run[1], y))
        for run in runs:
            open_runs.setdefault(run, y)
    return sorted(done, key=lambda r: (r[1], r[0]))


def _clusters(blocked: npt.NDArray[np.bool_]) -> Iterator[list[Cell]]:
    """8-connected clusters of True cells, each as its cells, in scan order."""
    height, width = blocked.shape
    seen = np.zeros_like(blocked, dtype=bool)
    for y0 in range(height):
        for x0 in range(width):
            if not blocked[y0, x0] or seen[y0, x0]:
                continue
            seen[y0, x0] = True
            stack, cells = [(x0, y0)], []
            while stack:
                x, y = stack.pop()
                cells.append((x, y))
                for dx in (-1, 0, 1):
                    for dy in (-1, 0, 1):
                        nx, ny = x + dx, y + dy
                        inside = 0 <= nx < width and 0 <= ny < height
                        if inside and blocked[ny, nx] and not seen[ny, nx]:
                            seen[ny, nx] = True
                            stack.append((nx, ny))
            yield cells


def grid_fence(
    grid: Grid, *, obstacles: ObstacleShape = "polygon", return_point: Home | None = None
) -> Fence:
    """The grid's outline as an inclusion polygon, its blocked cells as exclusion zones.

    Parameters
    ----------
    grid : Grid
        Its georeference places the fence; its blocked cells (obstacles, and any burning cells
        the caller blocked) become exclusions. Leave the fire cell itself free if the vehicle
        is to stand on it.
    obstacles : {"polygon", "circle", "none"}
        Exact rectangles, conservative circles, or no exclusions.
    return_point : Home, optional
        Where the vehicle goes on a breach (``NAV_FENCE_RETURN_POINT``).

    Examples
    --------
    >>> from planners import Georef
    >>> g = Grid.from_ascii('''
    ... ..#
    ... ...
    ... ''', georef=Georef(origin_lat_deg=45.0, origin_lon_deg=7.0, cell_size_m=10.0))
    >>> f = grid_fence(g)
    >>> [(p.inclusion, len(p.vertices)) for p in f.polygons]
    [(True, 4), (False, 4)]
    """
    if obstacles not in OBSTACLE_SHAPES:
        raise ValueError(f"obstacles must be one of {', '.join(OBSTACLE_SHAPES)}")
    polygons = [
        FencePolygon(vertices=_corners(grid, 0, 0, grid.width, grid.height), inclusion=True)
    ]
    circles: list[FenceCircle] = []
    blocked = np.asarray(grid.blocked)
    if obstacles == "polygon":
        for x0, y0, x1, y1 in obstacle_rectangles(blocked):
            polygons.append(FencePolygon(vertices=_corners(grid, x0, y0, x1, y1), inclusion=False))
    elif obstacles == "circle":
        s = grid.georef.cell_size_m
        for cells in _clusters(blocked):
            xs = [c[0] for c in cells]
            ys = [c[1] for c in cells]
            x0, x1, y0, y1 = min(xs), max(xs) + 1, min(ys), max(ys) + 1
            lat, lon = grid_m_to_latlon(grid.georef, (x0 + x1) / 2 * s, (y0 + y1) / 2 * s)
            radius = 0.5 * s * float(np.hypot(x1 - x0, y1 - y0))
            circles.append(FenceCircle(lat_deg=lat, lon_deg=lon, radius_m=radius, inclusion=False))
    return Fence(polygons=tuple(polygons), circles=tuple(circles), return_point=return_point)


def base_rally(grid: Grid, base: Cell) -> RallyPoint:
    """The base cell's centre as a rally point (on the ground: altitude 0 above home)."""
    lat, lon = cell_to_latlon(grid.georef, base)
    return RallyPoint(lat_deg=lat, lon_deg=lon, alt_m=0.0)
