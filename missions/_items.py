"""The mission model: plain degrees and metres inside, MAVLink's integers only at the edge.

A :class:`MissionItem` is what a person means (a waypoint at a latitude and longitude, run the
pump); :class:`ItemInt` is the exact content of one ``MISSION_ITEM_INT`` message (latitude and
longitude as degE7 integers), the form a link sends and receives. The numbers are MAVLink's
(common.xml): this package never imports pymavlink.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

from missions._errors import MissionItemError


class MissionType(IntEnum):
    MISSION = 0
    FENCE = 1
    RALLY = 2


class Frame(IntEnum):
    """MAV_FRAME values. Items keep the float frames; the INT variants exist on the wire."""

    GLOBAL = 0
    LOCAL_NED = 1
    MISSION = 2
    GLOBAL_RELATIVE_ALT = 3
    GLOBAL_INT = 5
    GLOBAL_RELATIVE_ALT_INT = 6
    GLOBAL_TERRAIN_ALT = 10
    GLOBAL_TERRAIN_ALT_INT = 11


class Cmd(IntEnum):
    """The MAV_CMD values a fire-response mission, its fence and rally points use."""

    NAV_WAYPOINT = 16
    NAV_LOITER_UNLIM = 17
    NAV_LOITER_TIME = 19
    NAV_RETURN_TO_LAUNCH = 20
    NAV_LAND = 21
    NAV_TAKEOFF = 22
    NAV_DELAY = 93
    DO_JUMP = 177
    DO_CHANGE_SPEED = 178
    DO_SET_HOME = 179
    DO_SET_RELAY = 181
    DO_REPEAT_RELAY = 182
    DO_SET_SERVO = 183
    NAV_FENCE_RETURN_POINT = 5000
    NAV_FENCE_POLYGON_VERTEX_INCLUSION = 5001
    NAV_FENCE_POLYGON_VERTEX_EXCLUSION = 5002
    NAV_FENCE_CIRCLE_INCLUSION = 5003
    NAV_FENCE_CIRCLE_EXCLUSION = 5004
    NAV_RALLY_POINT = 5100


# Commands whose x/y/z are a position; the rest carry plain parameters there.
POSITIONAL = frozenset(
    {
        Cmd.NAV_WAYPOINT,
        Cmd.NAV_LOITER_UNLIM,
        Cmd.NAV_LOITER_TIME,
        Cmd.NAV_LAND,
        Cmd.NAV_TAKEOFF,
        Cmd.DO_SET_HOME,
        Cmd.NAV_FENCE_RETURN_POINT,
        Cmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION,
        Cmd.NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
        Cmd.NAV_FENCE_CIRCLE_INCLUSION,
        Cmd.NAV_FENCE_CIRCLE_EXCLUSION,
        Cmd.NAV_RALLY_POINT,
    }
)

_INT_FRAME = {
    Frame.GLOBAL: Frame.GLOBAL_INT,
    Frame.GLOBAL_RELATIVE_ALT: Frame.GLOBAL_RELATIVE_ALT_INT,
    Frame.GLOBAL_TERRAIN_ALT: Frame.GLOBAL_TERRAIN_ALT_INT,
}
_FLOAT_FRAME = {v: k for k, v in _INT_FRAME.items()}


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionItem:
    """One mission item in plain units. ``lat_deg``/``lon_deg``/``alt_m`` are x/y/z."""

    command: int
    frame: int = Frame.GLOBAL_RELATIVE_ALT
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    lat_deg: float = 0.0
    lon_deg: float = 0.0
    alt_m: float = 0.0
    autocontinue: bool = True
    mission_type: MissionType = MissionType.MISSION


@dataclass(frozen=True, slots=True, kw_only=True)
class ItemInt:
    """The fields of one ``MISSION_ITEM_INT`` message, exactly as sent."""

    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int
    y: int
    z: float
    mission_type: int


def _deg_e7(value: float, *, limit: float, name: str, seq: int) -> int:
    if not (math.isfinite(value) and -limit <= value <= limit):
        raise MissionItemError(reason=f"{name} {value} is not in -{limit}..{limit}", seq=seq)
    # Round, do not truncate: int() would move every negative coordinate by up to 1e-7 degrees.
    return round(value * 1e7)


def to_item_int(item: MissionItem, seq: int, *, current: bool = False) -> ItemInt:
    """Encode an item for ``MISSION_ITEM_INT`` (degE7 coordinates, the INT frame).

    >>> it = to_item_int(MissionItem(command=Cmd.NAV_WAYPOINT, lat_deg=-35.3632621,
    ...                              lon_deg=149.1652374, alt_m=0.0), 1)
    >>> it.x, it.y, it.frame
    (-353632621, 1491652374, 6)
    """
    frame = Frame(item.frame) if item.frame in Frame._value2member_map_ else None
    if item.command in POSITIONAL:
        x = _deg_e7(item.lat_deg, limit=90.0, name="latitude", seq=seq)
        y = _deg_e7(item.lon_deg, limit=180.0, name="longitude", seq=seq)
        wire_frame = _INT_FRAME.get(frame, item.frame) if frame is not None else item.frame
    else:
        # A parameter-only command carries x/y as plain integers (MAVLink's "if not a
        # position, the int fields are the raw param5/param6").
        x, y = int(item.lat_deg), int(item.lon_deg)
        wire_frame = item.frame
    for name in ("param1", "param2", "param3", "param4", "alt_m"):
        value = getattr(item, name)
        if math.isinf(value):
            raise MissionItemError(reason=f"{name} is infinite", seq=seq)
    return ItemInt(
        seq=seq,
        frame=int(wire_frame),
        command=int(item.command),
        current=int(current),
        autocontinue=int(item.autocontinue),
        param1=item.param1,
        param2=item.param2,
        param3=item.param3,
        param4=item.param4,
        x=x,
        y=y,
        z=item.alt_m,
        mission_type=int(item.mission_type),
    )


def from_item_int(msg: ItemInt) -> MissionItem:
    """Decode a received ``MISSION_ITEM_INT`` back to plain units (the inverse of
    :func:`to_item_int`)."""
    if msg.command in POSITIONAL:
        lat, lon = msg.x / 1e7, msg.y / 1e7
        frame = (
            _FLOAT_FRAME.get(Frame(msg.frame), msg.frame)
            if msg.frame in Frame._value2member_map_
            else msg.frame
        )
    else:
        lat, lon, frame = float(msg.x), float(msg.y), msg.frame
    try:
        mission_type = MissionType(msg.mission_type)
    except ValueError:
        raise MissionItemError(
            reason=f"unknown mission_type {msg.mission_type}", seq=msg.seq
        ) from None
    return MissionItem(
        command=msg.command,
        frame=int(frame),
        param1=msg.param1,
        param2=msg.param2,
        param3=msg.param3,
        param4=msg.param4,
        lat_deg=lat,
        lon_deg=lon,
        alt_m=msg.z,
        autocontinue=bool(msg.autocontinue),
        mission_type=mission_type,
    )
