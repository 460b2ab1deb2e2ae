"""A whole mission: home, the items, the geofence and the rally points, in plain units.

ArduPilot and PX4 number a mission differently. ArduPilot reserves item 0 of the mission list
for home (whatever a ground station uploads there is overwritten by the vehicle's home) and the
mission proper starts at seq 1; PX4 keeps home out of the list and starts at seq 0.
QGroundControl models both the ArduPilot way (home is seq 0, ``DO_JUMP`` targets count it) and
shifts on upload to PX4 (``MissionManager``: "home is in sequence 0, remainder of items start at
sequence 1"). :class:`Mission` does the same: ``items`` never holds home, a ``DO_JUMP``'s
``param1`` is the ArduPilot sequence number of its target, and :func:`wire_items` /
:func:`mission_from_wire` apply the autopilot's numbering at the edge.

Fence and rally lists carry no home on either autopilot.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

from missions._errors import MissionItemError
from missions._items import Cmd, Frame, MissionItem, MissionType

Autopilot = Literal["ardupilot", "px4"]
AUTOPILOTS: tuple[Autopilot, ...] = ("ardupilot", "px4")
LatLon = tuple[float, float]


@dataclass(frozen=True, slots=True, kw_only=True)
class Home:
    """The home (launch, base) position. ``alt_m`` is above mean sea level."""

    lat_deg: float
    lon_deg: float
    alt_m: float = 0.0


@dataclass(frozen=True, slots=True, kw_only=True)
class FencePolygon:
    """A polygon fence: the vehicle must stay inside (``inclusion``) or outside it."""

    vertices: tuple[LatLon, ...]
    inclusion: bool

    def __post_init__(self) -> None:
        if len(self.vertices) < 3:
            raise MissionItemError(
                reason=f"a fence polygon needs at least 3 vertices, got {len(self.vertices)}"
            )


@dataclass(frozen=True, slots=True, kw_only=True)
class FenceCircle:
    lat_deg: float
    lon_deg: float
    radius_m: float
    inclusion: bool

    def __post_init__(self) -> None:
        if not (math.isfinite(self.radius_m) and self.radius_m > 0):
            raise MissionItemError(reason=f"fence circle radius {self.radius_m} m must be > 0")


@dataclass(frozen=True, slots=True, kw_only=True)
class Fence:
    """A geofence: polygons and circles, and where to go on a breach (optional)."""

    polygons: tuple[FencePolygon, ...] = ()
    circles: tuple[FenceCircle, ...] = ()
    return_point: Home | None = None

    @property
    def empty(self) -> bool:
        return not (self.polygons or self.circles or self.return_point)


@dataclass(frozen=True, slots=True, kw_only=True)
class RallyPoint:
    """A safe place to go instead of home. ``alt_m`` is relative to home."""

    lat_deg: float
    lon_deg: float
    alt_m: float = 0.0


@dataclass(frozen=True, slots=True, kw_only=True)
class Mission:
    """Everything a vehicle is given: home, the mission items (home excluded), the fence and
    the rally points. ``home`` is None only for a file that holds a fence or rally list alone.
    """

    home: Home | None
    items: tuple[MissionItem, ...] = ()
    fence: Fence = field(default_factory=Fence)
    rally: tuple[RallyPoint, ...] = ()


def home_item(home: Home) -> MissionItem:
    """Home as ArduPilot's item 0: a waypoint in the absolute-altitude frame."""
    return MissionItem(
        command=Cmd.NAV_WAYPOINT,
        frame=Frame.GLOBAL,
        lat_deg=home.lat_deg,
        lon_deg=home.lon_deg,
        alt_m=home.alt_m,
    )


def _shift_jumps(items: Sequence[MissionItem], by: int) -> list[MissionItem]:
    out = []
    for item in items:
        if item.command == Cmd.DO_JUMP:
            item = MissionItem(
                command=item.command,
                frame=item.frame,
                param1=item.param1 + by,
                param2=item.param2,
                param3=item.param3,
                param4=item.param4,
                lat_deg=item.lat_deg,
                lon_deg=item.lon_deg,
                alt_m=item.alt_m,
                autocontinue=item.autocontinue,
                mission_type=item.mission_type,
            )
        out.append(item)
    return out


def wire_items(
    mission: Mission, mission_type: MissionType, *, autopilot: Autopilot
) -> list[MissionItem]:
    """The list to upload for one mission type, numbered the way ``autopilot`` numbers it
    (``result[i]`` is sent as seq ``i``).

    For ArduPilot the mission list starts with home at seq 0; for PX4 it does not, and every
    ``DO_JUMP`` target moves down by one.

    >>> m = Mission(home=Home(lat_deg=1.0, lon_deg=2.0),
    ...             items=(MissionItem(command=Cmd.NAV_RETURN_TO_LAUNCH, frame=Frame.MISSION),))
    >>> [int(i.command) for i in wire_items(m, MissionType.MISSION, autopilot="ardupilot")]
    [16, 20]
    >>> [int(i.command) for i in wire_items(m, MissionType.MISSION, autopilot="px4")]
    [20]
    """
    if autopilot not in AUTOPILOTS:
        raise ValueError(f"unknown autopilot {autopilot!r}; use one of {', '.join(AUTOPILOTS)}")
    if mission_type == MissionType.FENCE:
        from missions._fence import fence_items

        return fence_items(mission.fence)
    if mission_type == MissionType.RALLY:
        from missions._fence import rally_items

        return rally_items(mission.rally)
    if autopilot == "px4":
        return _shift_jumps(mission.items, -1)
    if mission.home is None:
        raise MissionItemError(reason="an ArduPilot mission needs a home position for item 0")
    return [home_item(mission.home), *mission.items]


def mission_from_wire(
    items: Sequence[MissionItem], *, autopilot: Autopilot, home: Home | None = None
) -> Mission:
    """A downloaded mission list back to a :class:`Mission` (the inverse of
    :func:`wire_items`). ArduPilot's item 0 becomes ``home``; for PX4 pass the vehicle's home
    (from ``HOME_POSITION``) as ``home``."""
    if autopilot not in AUTOPILOTS:
        raise ValueError(f"unknown autopilot {autopilot!r}; use one of {', '.join(AUTOPILOTS)}")
    if autopilot == "px4":
        return Mission(home=home, items=tuple(_shift_jumps(items, +1)))
    if not items:
        return Mission(home=home)
    first = items[0]
    return Mission(
        home=Home(lat_deg=first.lat_deg, lon_deg=first.lon_deg, alt_m=first.alt_m),
        items=tuple(items[1:]),
    )
