"""pymavlink messages to and from the plain values of the mission protocol.

The dialect is ``ardupilotmega`` in its MAVLink 2 build, imported directly
(``pymavlink.dialects.v20``) rather than through ``mavutil.set_dialect``, which would change a
process-wide global under every other user of pymavlink in the process.
"""

from __future__ import annotations

import math
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from gcs.link._messages import (
    GotAck,
    GotCount,
    GotCurrent,
    GotItem,
    GotRequest,
    Incoming,
    Outgoing,
    SendAck,
    SendClearAll,
    SendCount,
    SendItem,
    SendRequest,
    SendRequestList,
    SendSetCurrent,
)
from missions import POSITIONAL, Frame, ItemInt

Message = Any  # a pymavlink MAVLink_message (pymavlink ships no type information we can use)

GCS_SYSTEM_ID = 255
GCS_COMPONENT_ID = 190  # MAV_COMP_ID_MISSIONPLANNER, what ground-control stations use

_GLOBAL_FRAMES = frozenset({Frame.GLOBAL, Frame.GLOBAL_RELATIVE_ALT, Frame.GLOBAL_TERRAIN_ALT})


def new_mavlink(*, system: int = GCS_SYSTEM_ID, component: int = GCS_COMPONENT_ID) -> Any:
    """A MAVLink 2 packer/parser that writes nowhere (the link sends the bytes itself)."""
    mav = mavlink2.MAVLink(None, srcSystem=system, srcComponent=component)
    mav.robust_parsing = True  # skip garbage between frames instead of raising
    return mav


def encode(out: Outgoing, target_system: int, target_component: int) -> Message:
    """The pymavlink message for one outgoing mission-protocol value."""
    ts, tc = target_system, target_component
    match out:
        case SendCount(count=count, mission_type=kind):
            return mavlink2.MAVLink_mission_count_message(ts, tc, count, kind)
        case SendItem(item=it):
            return mavlink2.MAVLink_mission_item_int_message(
                ts,
                tc,
                it.seq,
                it.frame,
                it.command,
                it.current,
                it.autocontinue,
                it.param1,
                it.param2,
                it.param3,
                it.param4,
                it.x,
                it.y,
                it.z,
                it.mission_type,
            )
        case SendRequestList(mission_type=kind):
            return mavlink2.MAVLink_mission_request_list_message(ts, tc, kind)
        case SendRequest(seq=seq, mission_type=kind):
            return mavlink2.MAVLink_mission_request_int_message(ts, tc, seq, kind)
        case SendAck(result=result, mission_type=kind):
            return mavlink2.MAVLink_mission_ack_message(ts, tc, result, kind)
        case SendClearAll(mission_type=kind):
            return mavlink2.MAVLink_mission_clear_all_message(ts, tc, kind)
        case SendSetCurrent(seq=seq):
            return mavlink2.MAVLink_mission_set_current_message(ts, tc, seq)
    raise TypeError(f"not a mission-protocol message: {out!r}")


def _legacy_item(msg: Message) -> ItemInt:
    """A float MISSION_ITEM as the ItemInt it stands for (degE7 for global positions)."""
    positional = msg.command in POSITIONAL and msg.frame in _GLOBAL_FRAMES
    x = round(msg.x * 1e7) if positional else int(msg.x)
    y = round(msg.y * 1e7) if positional else int(msg.y)
    frame = msg.frame
    if positional:
        frame = {
            Frame.GLOBAL: Frame.GLOBAL_INT,
            Frame.GLOBAL_RELATIVE_ALT: Frame.GLOBAL_RELATIVE_ALT_INT,
            Frame.GLOBAL_TERRAIN_ALT: Frame.GLOBAL_TERRAIN_ALT_INT,
        }[Frame(msg.frame)]
    return _item(msg, x=x, y=y, frame=int(frame))


def _item(msg: Message, *, x: int, y: int, frame: int) -> ItemInt:
    return ItemInt(
        seq=msg.seq,
        frame=frame,
        command=msg.command,
        current=msg.current,
        autocontinue=msg.autocontinue,
        param1=msg.param1,
        param2=msg.param2,
        param3=msg.param3,
        param4=msg.param4,
        x=x,
        y=y,
        z=msg.z,
        mission_type=msg.mission_type,
    )


def decode(msg: Message) -> Incoming | None:
    """The mission-protocol value a received message carries, or ``None`` for any other."""
    kind = msg.get_type()
    if kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
        return GotRequest(
            seq=msg.seq, mission_type=msg.mission_type, legacy=kind == "MISSION_REQUEST"
        )
    if kind == "MISSION_ACK":
        return GotAck(result=msg.type, mission_type=msg.mission_type)
    if kind == "MISSION_COUNT":
        return GotCount(count=msg.count, mission_type=msg.mission_type)
    if kind == "MISSION_ITEM_INT":
        return GotItem(item=_item(msg, x=msg.x, y=msg.y, frame=msg.frame))
    if kind == "MISSION_ITEM":
        if not (math.isfinite(msg.x) and math.isfinite(msg.y)):
            return None
        return GotItem(item=_legacy_item(msg))
    if kind == "MISSION_CURRENT":
        return GotCurrent(seq=msg.seq)
    return None
