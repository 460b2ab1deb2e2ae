"""The mission-protocol messages as plain values, so the state machines never see pymavlink.

The numbers are MAVLink's (common.xml, ``MAV_MISSION_RESULT``); :mod:`gcs.link._codec` turns
these values into pymavlink messages and back at the edge.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

from missions import ItemInt


class MissionResult(IntEnum):
    """``MAV_MISSION_RESULT``: the verdict a vehicle sends in MISSION_ACK."""

    ACCEPTED = 0
    ERROR = 1
    UNSUPPORTED_FRAME = 2
    UNSUPPORTED = 3
    NO_SPACE = 4
    INVALID = 5
    INVALID_PARAM1 = 6
    INVALID_PARAM2 = 7
    INVALID_PARAM3 = 8
    INVALID_PARAM4 = 9
    INVALID_PARAM5_X = 10
    INVALID_PARAM6_Y = 11
    INVALID_PARAM7 = 12
    INVALID_SEQUENCE = 13
    DENIED = 14
    OPERATION_CANCELLED = 15


def result_name(result: int) -> str:
    """The MAV_MISSION_RESULT name of ``result`` (``"NO_SPACE"``), or ``"UNKNOWN_<n>"``.

    >>> result_name(4), result_name(99)
    ('NO_SPACE', 'UNKNOWN_99')
    """
    try:
        return MissionResult(result).name
    except ValueError:
        return f"UNKNOWN_{result}"


# --- sent by ground control -------------------------------------------------------------------


@dataclass(frozen=True, slots=True, kw_only=True)
class SendCount:
    count: int
    mission_type: int


@dataclass(frozen=True, slots=True, kw_only=True)
class SendItem:
    item: ItemInt


@dataclass(frozen=True, slots=True, kw_only=True)
class SendRequestList:
    mission_type: int


@dataclass(frozen=True, slots=True, kw_only=True)
class SendRequest:
    seq: int
    mission_type: int


@dataclass(frozen=True, slots=True, kw_only=True)
class SendAck:
    result: int
    mission_type: int


@dataclass(frozen=True, slots=True, kw_only=True)
class SendClearAll:
    mission_type: int


@dataclass(frozen=True, slots=True, kw_only=True)
class SendSetCurrent:
    seq: int


Outgoing = (
    SendCount | SendItem | SendRequestList | SendRequest | SendAck | SendClearAll | SendSetCurrent
)


# --- received from the vehicle ----------------------------------------------------------------


@dataclass(frozen=True, slots=True, kw_only=True)
class GotRequest:
    """MISSION_REQUEST_INT, or the legacy MISSION_REQUEST (``legacy=True``; ArduPilot sends
    it): either way the vehicle wants item ``seq``."""

    seq: int
    mission_type: int
    legacy: bool = False


@dataclass(frozen=True, slots=True, kw_only=True)
class GotAck:
    result: int
    mission_type: int


@dataclass(frozen=True, slots=True, kw_only=True)
class GotCount:
    count: int
    mission_type: int


@dataclass(frozen=True, slots=True, kw_only=True)
class GotItem:
    item: ItemInt


@dataclass(frozen=True, slots=True, kw_only=True)
class GotCurrent:
    seq: int


Incoming = GotRequest | GotAck | GotCount | GotItem | GotCurrent
