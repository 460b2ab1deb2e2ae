"""pymavlink messages to and from the plain values of the mission protocol.

The dialect is ``ardupilotmega`` in its MAVLink 2 build, imported directly
(``pymavlink.dialects.v20``) rather than through ``mavutil.set_dialect``, which would change a
process-wide global under every other user of pymavlink in the process.
"""

from __future__ import annotations

import math
import struct
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from gcs.link._frames import CRC_EXTRA, frame_crc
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


_V2_HEADER = struct.Struct("<BBBBBBBHB")  # magic, len, incompat, compat, seq, sys, comp, id
_ITEM_INT = mavlink2.MAVLink_mission_item_int_message


class PackedItem:
    """A MISSION_ITEM_INT whose payload is packed once, for every time it is sent.

    pymavlink packs a message afresh at each send: the payload (one ``struct`` call, then its
    trailing zeros cut off, as MAVLink 2 allows), a new header object, the CRC through two
    small objects, the frame copied twice. An upload sends each item at least once and
    answers every repeated request with the same item, so the payload is packed here, at the
    upload's start, and :meth:`pack` only writes the 10-byte header (the sequence number
    changes with every frame) and the CRC. The bytes are pymavlink's own (a test compares
    them); a signed link, or a MAVLink 1 frame, is packed by pymavlink's message, since the
    signature carries the time.

    >>> from missions import MissionItem, to_item_int
    >>> mav = new_mavlink()
    >>> item = to_item_int(MissionItem(command=16, lat_deg=-35.36, lon_deg=149.16, alt_m=5.0), 3)
    >>> packed = PackedItem(item, 1, 1)
    >>> packed.pack(mav) == bytes(encode(SendItem(item=item), 1, 1).pack(mav))
    True
    """

    __slots__ = ("_frame_tail", "_item", "_length", "_message", "_payload", "_target")

    def __init__(self, item: ItemInt, target_system: int, target_component: int) -> None:
        self._item = item
        self._target = (target_system, target_component)
        self._message: Message | None = None
        payload = _ITEM_INT.unpacker.pack(
            item.param1,
            item.param2,
            item.param3,
            item.param4,
            item.x,
            item.y,
            item.z,
            item.seq,
            item.command,
            target_system,
            target_component,
            item.frame,
            item.current,
            item.autocontinue,
            item.mission_type,
        )
        self._payload = payload.rstrip(b"\0") or payload[:1]  # MAVLink 2: at least one byte
        self._length = len(self._payload)

    @property
    def item(self) -> ItemInt:
        return self._item

    @property
    def message(self) -> Message:
        """The same item as a pymavlink message (built on first use)."""
        if self._message is None:
            self._message = encode(SendItem(item=self._item), *self._target)
        return self._message

    def get_type(self) -> str:
        return "MISSION_ITEM_INT"

    def pack(self, mav: Any, force_mavlink1: bool = False) -> bytes:
        """The frame, with ``mav``'s sequence number and ids (pymavlink's ``pack``)."""
        if force_mavlink1 or mav.signing.sign_outgoing:
            return bytes(self.message.pack(mav, force_mavlink1=force_mavlink1))
        head = _V2_HEADER.pack(
            253, self._length, 0, 0, mav.seq, mav.srcSystem, mav.srcComponent, _ITEM_INT.id, 0
        )
        body: bytes = head + self._payload
        return body + frame_crc(body[1:], _ITEM_CRC_EXTRA).to_bytes(2, "little")


_ITEM_CRC_EXTRA = CRC_EXTRA[_ITEM_INT.id]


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
