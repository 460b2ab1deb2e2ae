"""A whole mission: home, the items, the geofence and the rally points, in plain units.

``Mission.items`` never holds home, and a ``DO_JUMP``'s ``param1`` is the ArduPilot sequence
number of its target (home = 0), as in QGroundControl; ``missions._wire`` applies each
autopilot's numbering at the edge.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

from missions._errors import MissionItemError
from missions._items import Cmd, Frame, MissionItem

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
