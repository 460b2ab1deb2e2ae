"""The mission model: plain degrees and metres inside, MAVLink's integers only at the edge.

A :class:`MissionItem` is what a person means (a waypoint at a latitude and longitude, run the
pump); :class:`ItemInt` is the exact content of one ``MISSION_ITEM_INT`` message (latitude and
longitude as degE7 integers), the form a link sends and receives. The numbers are MAVLink's
(common.xml and ardupilotmega.xml; a test checks them against pymavlink): this package never
imports pymavlink.

Which commands carry degE7 coordinates follows ArduPilot's ``AP_Mission``
(``convert_MISSION_ITEM_to_MISSION_ITEM_INT``): every command's x/y are latitude/longitude
except the few in :data:`RAW_XY`, whose x/y are plain integers. MAVProxy scales every command the
same way, so a file MAVProxy loads and a mission Fireline sends mean the same thing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

from missions._errors import MissionItemError


class MissionType(IntEnum):
    """MAV_MISSION_TYPE: which of a vehicle's three lists an item belongs to."""

    MISSION = 0
    FENCE = 1
    RALLY = 2


class Frame(IntEnum):
    """MAV_FRAME values. Items keep the float frames; the INT variants exist on the wire."""

    GLOBAL = 0
    LOCAL_NED = 1
    MISSION = 2
    GLOBAL_RELATIVE_ALT = 3
    LOCAL_ENU = 4
    GLOBAL_INT = 5
    GLOBAL_RELATIVE_ALT_INT = 6
    LOCAL_OFFSET_NED = 7
    BODY_NED = 8
    BODY_OFFSET_NED = 9
    GLOBAL_TERRAIN_ALT = 10
    GLOBAL_TERRAIN_ALT_INT = 11


class Cmd(IntEnum):
    """The MAV_CMD values a mission file may hold: those ArduPilot and PX4 run in a mission,
    and the fence and rally items. A file with any other command is rejected."""

    NAV_WAYPOINT = 16
    NAV_LOITER_UNLIM = 17
    NAV_LOITER_TURNS = 18
    NAV_LOITER_TIME = 19
    NAV_RETURN_TO_LAUNCH = 20
    NAV_LAND = 21
    NAV_TAKEOFF = 22
    NAV_CONTINUE_AND_CHANGE_ALT = 30
    NAV_LOITER_TO_ALT = 31
    NAV_SPLINE_WAYPOINT = 82
    NAV_ALTITUDE_WAIT = 83
    NAV_VTOL_TAKEOFF = 84
    NAV_VTOL_LAND = 85
    NAV_GUIDED_ENABLE = 92
    NAV_DELAY = 93
    NAV_PAYLOAD_PLACE = 94
    CONDITION_DELAY = 112
    CONDITION_DISTANCE = 114
    CONDITION_YAW = 115
    DO_SET_MODE = 176
    DO_JUMP = 177
    DO_CHANGE_SPEED = 178
    DO_SET_HOME = 179
    DO_SET_RELAY = 181
    DO_REPEAT_RELAY = 182
    DO_SET_SERVO = 183
    DO_REPEAT_SERVO = 184
    DO_LAND_START = 189
    DO_GO_AROUND = 191
    DO_SET_REVERSE = 194
    DO_SET_ROI_LOCATION = 195
    DO_SET_ROI_WPNEXT_OFFSET = 196
    DO_SET_ROI_NONE = 197
    DO_SET_ROI = 201
    DO_DIGICAM_CONFIGURE = 202
    DO_DIGICAM_CONTROL = 203
    DO_MOUNT_CONTROL = 205
    DO_SET_CAM_TRIGG_DIST = 206
    DO_FENCE_ENABLE = 207
    DO_PARACHUTE = 208
    DO_GRIPPER = 211
    DO_AUTOTUNE_ENABLE = 212
    NAV_SET_YAW_SPEED = 213
    DO_SET_CAM_TRIGG_INTERVAL = 214
    DO_SET_RESUME_REPEAT_DIST = 215
    DO_SPRAYER = 216
    DO_SEND_SCRIPT_MESSAGE = 217
    DO_AUX_FUNCTION = 218
    DO_GUIDED_LIMITS = 222
    DO_ENGINE_CONTROL = 223
    DO_GIMBAL_MANAGER_PITCHYAW = 1000
    IMAGE_START_CAPTURE = 2000
    IMAGE_STOP_CAPTURE = 2001
    VIDEO_START_CAPTURE = 2500
    VIDEO_STOP_CAPTURE = 2501
    DO_VTOL_TRANSITION = 3000
    NAV_FENCE_RETURN_POINT = 5000
    NAV_FENCE_POLYGON_VERTEX_INCLUSION = 5001
    NAV_FENCE_POLYGON_VERTEX_EXCLUSION = 5002
    NAV_FENCE_CIRCLE_INCLUSION = 5003
    NAV_FENCE_CIRCLE_EXCLUSION = 5004
    NAV_RALLY_POINT = 5100
    DO_WINCH = 42600
    NAV_SCRIPT_TIME = 42702
    NAV_ATTITUDE_TIME = 42703


# Commands whose x/y/z name a place (where the vehicle goes, or what it points at).
POSITIONAL = frozenset(
    {
        Cmd.NAV_WAYPOINT,
        Cmd.NAV_LOITER_UNLIM,
        Cmd.NAV_LOITER_TURNS,
        Cmd.NAV_LOITER_TIME,
        Cmd.NAV_LAND,
        Cmd.NAV_TAKEOFF,
        Cmd.NAV_CONTINUE_AND_CHANGE_ALT,
        Cmd.NAV_LOITER_TO_ALT,
        Cmd.NAV_SPLINE_WAYPOINT,
        Cmd.NAV_VTOL_TAKEOFF,
        Cmd.NAV_VTOL_LAND,
        Cmd.NAV_PAYLOAD_PLACE,
        Cmd.DO_SET_HOME,
        Cmd.DO_LAND_START,
        Cmd.DO_SET_ROI_LOCATION,
        Cmd.DO_SET_ROI,
        Cmd.NAV_FENCE_RETURN_POINT,
        Cmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION,
        Cmd.NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
        Cmd.NAV_FENCE_CIRCLE_INCLUSION,
        Cmd.NAV_FENCE_CIRCLE_EXCLUSION,
        Cmd.NAV_RALLY_POINT,
    }
)

# Of those, the ones a vehicle drives to (what a mission's length is measured along).
DRIVEN = frozenset(
    {
        Cmd.NAV_WAYPOINT,
        Cmd.NAV_LOITER_UNLIM,
        Cmd.NAV_LOITER_TURNS,
        Cmd.NAV_LOITER_TIME,
        Cmd.NAV_LAND,
        Cmd.NAV_TAKEOFF,
        Cmd.NAV_LOITER_TO_ALT,
        Cmd.NAV_SPLINE_WAYPOINT,
        Cmd.NAV_VTOL_TAKEOFF,
        Cmd.NAV_VTOL_LAND,
        Cmd.NAV_PAYLOAD_PLACE,
    }
)

# Commands whose x/y are plain integers on the wire, not degE7 (ArduPilot's exceptions).
RAW_XY = frozenset(
    {
        Cmd.DO_DIGICAM_CONFIGURE,
        Cmd.DO_DIGICAM_CONTROL,
        Cmd.DO_GIMBAL_MANAGER_PITCHYAW,
        Cmd.NAV_SCRIPT_TIME,
        Cmd.NAV_ATTITUDE_TIME,
    }
)

_INT_FRAME = {
    Frame.GLOBAL: Frame.GLOBAL_INT,
    Frame.GLOBAL_RELATIVE_ALT: Frame.GLOBAL_RELATIVE_ALT_INT,
    Frame.GLOBAL_TERRAIN_ALT: Frame.GLOBAL_TERRAIN_ALT_INT,
}
_FLOAT_FRAME = {int(v): int(k) for k, v in _INT_FRAME.items()}
_INT32 = 2**31


def command_name(command: int) -> str:
    """``16`` -> ``"NAV_WAYPOINT"``; an unknown number is shown as itself.

    >>> command_name(183), command_name(7)
    ('DO_SET_SERVO', '7')
    """
    try:
        return Cmd(command).name
    except ValueError:
        return str(command)


def is_known_command(command: int) -> bool:
    return command in Cmd._value2member_map_


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionItem:
    """One mission item in plain units. ``lat_deg``/``lon_deg``/``alt_m`` are x/y/z.

    For a command in :data:`RAW_XY`, ``lat_deg``/``lon_deg`` hold the raw integer x/y. A NaN
    parameter means "unset" (what QGroundControl writes as ``null``).
    """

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
        raise MissionItemError(reason=f"{name} {value} is not in -{limit:g}..{limit:g}", seq=seq)
    # Round, do not truncate: int() would move every negative coordinate by up to 1e-7 degrees.
    return round(value * 1e7)


def _raw_int(value: float, *, name: str, seq: int) -> int:
    if not (math.isfinite(value) and value == int(value) and -_INT32 <= value < _INT32):
        raise MissionItemError(reason=f"{name} {value} is not a 32-bit integer", seq=seq)
    return int(value)


def to_item_int(item: MissionItem, seq: int, *, current: bool = False) -> ItemInt:
    """Encode an item for ``MISSION_ITEM_INT`` (degE7 coordinates, the INT frame).

    Raises
    ------
    MissionItemError
        A latitude outside -90..90, a longitude outside -180..180, an infinite parameter, or a
        raw x/y that is not an integer.

    Examples
    --------
    >>> it = to_item_int(MissionItem(command=Cmd.NAV_WAYPOINT, lat_deg=-35.3632621,
    ...                              lon_deg=149.1652374, alt_m=0.0), 1)
    >>> it.x, it.y, it.frame
    (-353632621, 1491652374, 6)
    """
    if item.command in RAW_XY:
        x = _raw_int(item.lat_deg, name="x", seq=seq)
        y = _raw_int(item.lon_deg, name="y", seq=seq)
    else:
        x = _deg_e7(item.lat_deg, limit=90.0, name="latitude", seq=seq)
        y = _deg_e7(item.lon_deg, limit=180.0, name="longitude", seq=seq)
    for name in ("param1", "param2", "param3", "param4", "alt_m"):
        if math.isinf(getattr(item, name)):
            raise MissionItemError(reason=f"{name} is infinite", seq=seq)
    frame = int(item.frame)
    return ItemInt(
        seq=seq,
        frame=int(_INT_FRAME.get(frame, frame)),  # type: ignore[call-overload]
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
    :func:`to_item_int`: ``to_item_int(from_item_int(m), m.seq) == m`` for every valid ``m``).

    >>> m = to_item_int(MissionItem(command=Cmd.NAV_WAYPOINT, lat_deg=-35.5, lon_deg=149.25), 3)
    >>> from_item_int(m).lat_deg, from_item_int(m).frame
    (-35.5, 3)
    """
    try:
        mission_type = MissionType(msg.mission_type)
    except ValueError:
        raise MissionItemError(
            reason=f"unknown mission_type {msg.mission_type}", seq=msg.seq
        ) from None
    if msg.command in RAW_XY:
        lat, lon = float(msg.x), float(msg.y)
    else:
        lat, lon = msg.x / 1e7, msg.y / 1e7
        if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
            raise MissionItemError(reason=f"position {lat}, {lon} is not on Earth", seq=msg.seq)
    return MissionItem(
        command=msg.command,
        frame=_FLOAT_FRAME.get(msg.frame, msg.frame),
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


def quantize_deg(value: float) -> float:
    """A coordinate on the degE7 grid the wire carries, so what is uploaded reads back equal.

    >>> quantize_deg(-35.36326214999)
    -35.3632621
    """
    return round(value * 1e7) / 1e7
