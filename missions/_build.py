"""A fire-response mission from a planned path, in one call.

The thesis's actor drives from its base to the burning cell, puts the fire out and returns to
base. As a MAVLink mission for a ground vehicle::

    [home]                      ArduPilot's item 0 (the base); PX4 keeps it out of the list
    DO_CHANGE_SPEED             ground speed from the profile
    NAV_WAYPOINT x n            the simplified path, start cell first, acceptance radius in p2
    NAV_LOITER_TIME             hold at the fire for the extinguish time
    DO_SET_RELAY / DO_SET_SERVO pump on
    NAV_WAYPOINT                the first leg back (or NAV_RETURN_TO_LAUNCH)
    DO_SET_RELAY / DO_SET_SERVO pump off
    NAV_WAYPOINT x (n - 2)      the rest of the path back (``return_along_path``)
    NAV_RETURN_TO_LAUNCH

The pump items sit *after* the navigation item they belong to because ArduPilot's AP_Mission
runs the DO items that follow a NAV item as soon as that NAV item starts: "pump on" after the
wait runs on arrival, "pump off" after the first leg back runs as the wait ends. Written the
intuitive way (on, wait, off) the pump would run on the last leg out and stop as the wait began.

Every coordinate is put on the degE7 grid the wire carries, so a mission read back from the
vehicle compares equal to the one built.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from missions._errors import MissionBuildError
from missions._fence import ObstacleShape, base_rally, grid_fence
from missions._geo import cell_to_latlon
from missions._items import Cmd, Frame, MissionItem, MissionType, quantize_deg
from missions._mission import Fence, FenceCircle, FencePolygon, Home, Mission, RallyPoint
from missions._profile import VehicleProfile
from missions._simplify import Simplified, simplify
from missions._wire import wire_items
from planners import Cell, Grid, Moves, Path

SPEED_TYPE_GROUND = 1.0  # MAVLink SPEED_TYPE_GROUNDSPEED
THROTTLE_UNCHANGED = -1.0


@dataclass(frozen=True, slots=True, kw_only=True)
class FireMission:
    """The mission, how the path was simplified into it, and the profile it was built for."""

    mission: Mission
    simplified: Simplified
    fire: Cell
    profile: VehicleProfile

    def upload_items(self, mission_type: MissionType = MissionType.MISSION) -> list[MissionItem]:
        """The list to upload for ``mission_type``, numbered for the profile's autopilot."""
        return wire_items(self.mission, mission_type, autopilot=self.profile.autopilot)


def _q(lat: float, lon: float) -> tuple[float, float]:
    return quantize_deg(lat), quantize_deg(lon)


def waypoint(lat_deg: float, lon_deg: float, *, acceptance_m: float) -> MissionItem:
    """A ground waypoint: altitude 0 above home, the acceptance radius in param2."""
    lat, lon = _q(lat_deg, lon_deg)
    return MissionItem(
        command=Cmd.NAV_WAYPOINT,
        frame=Frame.GLOBAL_RELATIVE_ALT,
        param2=acceptance_m,
        lat_deg=lat,
        lon_deg=lon,
    )


def change_speed(speed_m_s: float) -> MissionItem:
    return MissionItem(
        command=Cmd.DO_CHANGE_SPEED,
        frame=Frame.MISSION,
        param1=SPEED_TYPE_GROUND,
        param2=speed_m_s,
        param3=THROTTLE_UNCHANGED,
    )


def _quantized_fence(fence: Fence) -> Fence:
    return Fence(
        polygons=tuple(
            FencePolygon(vertices=tuple(_q(*v) for v in p.vertices), inclusion=p.inclusion)
            for p in fence.polygons
        ),
        circles=tuple(
            FenceCircle(
                lat_deg=quantize_deg(c.lat_deg),
                lon_deg=quantize_deg(c.lon_deg),
                radius_m=c.radius_m,
                inclusion=c.inclusion,
            )
            for c in fence.circles
        ),
        return_point=fence.return_point,
    )


def fire_response_mission(
    grid: Grid,
    path: Path | Sequence[Cell],
    *,
    fire: Cell,
    profile: VehicleProfile | None = None,
    moves: Moves | None = None,
    shortcut: bool = False,
    clearance_m: float = 0.0,
    home: Home | None = None,
    fence: ObstacleShape | None = None,
    rally: bool = False,
) -> FireMission:
    """Build the mission that drives ``path`` to ``fire``, fights it and returns to base.

    Parameters
    ----------
    grid : Grid
        The grid the path was planned on; its georeference places every waypoint.
    path : Path or sequence of cells
        From the base (the vehicle's cell) to where it fights the fire.
    fire : (x, y)
        The burning cell; the path must end on it, or within ``profile.pump_reach_m``.
    profile : VehicleProfile
        Speed, pump, extinguish time, autopilot.
    moves : Moves
        The planner's move rule (default 8-connected without corner cutting).
    shortcut, clearance_m
        Line-of-sight simplification and its margin (see :func:`simplify`).
    home : Home, optional
        The base; default the path's start cell at the grid's origin altitude.
    fence : {"polygon", "circle", "none"}, optional
        Add the grid's outline and its obstacles as a geofence (see :func:`grid_fence`).
    rally : bool
        Add the base as a rally point.

    Raises
    ------
    MissionBuildError
        The path is not a legal path on the grid, or it ends out of the pump's reach.

    Examples
    --------
    >>> from planners import Georef, plan
    >>> grid = Grid.from_ascii('''
    ... .....
    ... .###.
    ... .....
    ... ''', georef=Georef(origin_lat_deg=-35.36, origin_lon_deg=149.16, cell_size_m=5.0))
    >>> path = plan(grid, (0, 0), (4, 2))
    >>> built = fire_response_mission(grid, path, fire=(4, 2))
    >>> built.simplified.summary()
    '7 cells -> 3 waypoints'
    >>> [Cmd(i.command).name for i in built.mission.items][:4]
    ['DO_CHANGE_SPEED', 'NAV_WAYPOINT', 'NAV_WAYPOINT', 'NAV_WAYPOINT']
    """
    profile = profile or VehicleProfile()
    simplified = simplify(grid, path, moves=moves, shortcut=shortcut, clearance_m=clearance_m)
    cells = simplified.cells
    goal = cells[-1]
    fire = (int(fire[0]), int(fire[1]))
    if not grid.in_bounds(fire):
        raise MissionBuildError(
            reason=f"fire {fire[0]},{fire[1]} is outside the {grid.width} x {grid.height} grid"
        )
    s = grid.georef.cell_size_m
    gap_m = math.hypot(goal[0] - fire[0], goal[1] - fire[1]) * s
    if gap_m > profile.pump_reach_m + 1e-9:
        raise MissionBuildError(
            reason=(
                f"the path ends at {goal[0]},{goal[1]}, {gap_m:.1f} m from the fire at "
                f"{fire[0]},{fire[1]}; the pump reaches {profile.pump_reach_m:g} m"
            )
        )
    georef = grid.georef
    acceptance = profile.acceptance_m(s)
    out_leg = [waypoint(*cell_to_latlon(georef, c), acceptance_m=acceptance) for c in cells]
    goal_lat, goal_lon = _q(*cell_to_latlon(georef, goal))
    wait = MissionItem(
        command=Cmd.NAV_LOITER_TIME,
        frame=Frame.GLOBAL_RELATIVE_ALT,
        param1=float(profile.extinguish_time_s),
        lat_deg=goal_lat,
        lon_deg=goal_lon,
    )
    back = list(reversed(out_leg[:-1])) if profile.return_along_path else []
    back.append(MissionItem(command=Cmd.NAV_RETURN_TO_LAUNCH, frame=Frame.MISSION))
    items: list[MissionItem] = [change_speed(profile.speed_m_s), *out_leg, wait]
    items += [profile.pump.item(True), back[0], profile.pump.item(False), *back[1:]]
    if home is None:
        lat, lon = _q(*cell_to_latlon(georef, cells[0]))
        home = Home(lat_deg=lat, lon_deg=lon, alt_m=georef.origin_alt_m)
    rally_points: tuple[RallyPoint, ...] = ()
    if rally:
        p = base_rally(grid, cells[0])
        lat, lon = _q(p.lat_deg, p.lon_deg)
        rally_points = (RallyPoint(lat_deg=lat, lon_deg=lon),)
    mission_fence = Fence()
    if fence is not None:
        mission_fence = _quantized_fence(grid_fence(grid, obstacles=fence))
    return FireMission(
        mission=Mission(home=home, items=tuple(items), fence=mission_fence, rally=rally_points),
        simplified=simplified,
        fire=fire,
        profile=profile,
    )
