"""MAVLink frames cut out of a byte stream, decoded only for the messages someone reads.

pymavlink's ``parse_buffer`` walks its buffer through a per-frame state machine and then
decodes every frame into a message object: about 30 us a frame on this machine, most of a
telemetry message's cost to ground control. Most of a rover's telemetry (ATTITUDE, VFR_HUD,
GPS_RAW_INT, SYSTEM_TIME: 60 % of the simulated rover's default stream) is read by no part of
ground control, only recorded. :class:`FrameReader` finds each frame by its header (MAVLink 1
or 2, with or without a signature), checks its CRC (pymavlink's own CRC-16/MCRF4XX, ``fastcrc``
when installed), and decodes with pymavlink only the message types in ``decode``; every other
frame is handed on as a :class:`RawFrame`: its header fields and its exact bytes, which is all
the mirror for the recorder needs.

Source: the MAVLink serialization spec (https://mavlink.io/en/guide/serialization.html): the
v2 header is magic 0xFD, payload length, incompat flags (0x01: signed, 13 more bytes), compat
flags, sequence, system, component and a 24-bit message id; v1 is 0xFE, length, sequence,
system, component and an 8-bit id; the CRC covers everything after the magic up to the CRC,
then the message's ``CRC_EXTRA`` byte.

When the parser has a signing key every frame is decoded, so that pymavlink checks every
signature: a frame that fails is dropped (and counted by ``logs.enable_signing``) and never
mirrored, whatever its type.
"""

from __future__ import annotations

import contextlib
import operator
import struct
from collections.abc import Callable, Collection
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2
from pymavlink.generator import mavcrc

Message = Any  # a pymavlink MAVLink_message, or a RawFrame

_V1, _V2 = 0xFE, 0xFD
_SIGNED = 0x01
_SIGNATURE_LEN = 13
_MAP: dict[int, Any] = mavlink2.mavlink_map


_V2_HEADER = struct.Struct("<BBBBBBBHB")  # magic, len, incompat, compat, seq, sys, comp, id
_V1_HEADER = struct.Struct("<BBBBBB")  # magic, len, seq, sys, comp, id
# Each known message's CRC_EXTRA, as the byte the CRC ends with (frame_crc's ``extra``).
CRC_EXTRA: dict[int, bytes] = {i: bytes((cls.crc_extra,)) for i, cls in _MAP.items()}
# Messages without arrays or chars decode in one unpack (most of what ground control reads:
# the mission protocol, HEARTBEAT, GLOBAL_POSITION_INT ...): (class, the unpacked values in
# the constructor's order, unpacker).


def _arrange(orders: list[int]) -> Callable[[tuple[Any, ...]], tuple[Any, ...]]:
    """The wire-ordered values in the constructor's order, by one C call (itemgetter)."""
    if len(orders) == 1:
        (only,) = orders
        return lambda values: (values[only],)
    return operator.itemgetter(*orders)


_PLAIN: dict[int, tuple[Any, Callable[[tuple[Any, ...]], tuple[Any, ...]], struct.Struct]] = {
    i: (cls, _arrange(cls.orders), cls.unpacker)
    for i, cls in _MAP.items()
    if sum(cls.lengths) == len(cls.lengths) and not any("char" in t for t in cls.fieldtypes)
}
_fast_crc = mavcrc.mcrf4xx  # fastcrc's CRC-16/MCRF4XX when installed, as pymavlink uses


def frame_crc(body: Any, extra: bytes) -> int:
    """The frame's CRC: over ``body`` (a bytes-like view), then the CRC_EXTRA byte."""
    if _fast_crc is not None:
        return int(_fast_crc(extra, _fast_crc(body)))
    crc = mavcrc.x25crc(bytes(body))
    crc.accumulate(extra)
    return int(crc.crc)


class RawFrame:
    """A frame that was checked but not decoded: the header's fields and the frame's bytes.

    It answers the header questions a pymavlink message answers (``get_type``,
    ``get_srcSystem`` ...), so code that only routes or records messages need not know.

    >>> import pymavlink.dialects.v20.ardupilotmega as m
    >>> frame = bytes(m.MAVLink_attitude_message(1, 0, 0, 0, 0, 0, 0).pack(m.MAVLink(None, 3, 1)))
    >>> [msg.get_type() for msg in FrameReader(m.MAVLink(None), decode=()).feed(frame)]
    ['ATTITUDE']
    """

    __slots__ = ("_buf", "_component", "_msgid", "_name", "_seq", "_system")

    def __init__(
        self, buf: bytes, *, msgid: int, name: str, system: int, component: int, seq: int
    ) -> None:
        self._buf = buf
        self._msgid = msgid
        self._name = name
        self._system = system
        self._component = component
        self._seq = seq

    def get_type(self) -> str:
        return self._name

    def get_msgId(self) -> int:  # noqa: N802 (pymavlink's spelling)
        return self._msgid

    def get_srcSystem(self) -> int:  # noqa: N802
        return self._system

    def get_srcComponent(self) -> int:  # noqa: N802
        return self._component

    def get_seq(self) -> int:
        return self._seq

    def get_msgbuf(self) -> bytes:
        return self._buf

    def __repr__(self) -> str:
        return f"RawFrame({self._name}, system={self._system}, {len(self._buf)} bytes)"


class FrameReader:
    """Cut frames out of the bytes fed in, as they arrive in any pieces.

    ``parser`` is the link's pymavlink ``MAVLink`` object (with signing enabled on it, if the
    link is signed); ``decode`` names the message types to decode (``None``: all). Bytes that
    are not a frame with a valid CRC are skipped up to the next magic byte, so a corrupted
    length never swallows the frames after it. A frame of a message id the dialect does not
    know cannot be checked; it is passed on by its length as ``UNKNOWN_<id>``, as pymavlink
    does.
    """

    def __init__(self, parser: Any, *, decode: Collection[str] | None = None) -> None:
        self._parser = parser
        self._buf = bytearray()
        self._decode: frozenset[int] | None = None
        if decode is not None:
            names = frozenset(decode)
            self._decode = frozenset(i for i, cls in _MAP.items() if cls.msgname in names)

    @property
    def pending(self) -> int:
        """Bytes of a partial frame kept for the next :meth:`feed` (0 between whole frames)."""
        return len(self._buf)

    def feed(self, data: bytes | memoryview) -> list[Message]:
        """The messages completed by ``data``, in order; a partial frame waits for more."""
        buf = self._buf
        buf += data
        out: list[Message] = []
        end = len(buf)
        i = 0
        unsigned = self._parser.signing.secret_key is None
        wanted = self._decode if unsigned else None
        while i < end:
            magic = buf[i]
            if magic == _V2:
                if end - i < 10:
                    break
                _, length, flags, compat, seq, system, component, low, high = (
                    _V2_HEADER.unpack_from(buf, i)
                )
                msgid = low | high << 16
                header = 10
                size = 12 + length + (_SIGNATURE_LEN if flags & _SIGNED else 0)
            elif magic == _V1:
                if end - i < 6:
                    break
                _, length, seq, system, component, msgid = _V1_HEADER.unpack_from(buf, i)
                flags = compat = 0
                header = 6
                size = 8 + length
            else:
                i = _next_magic(buf, i + 1, end)
                continue
            if end - i < size:
                break
            extra = CRC_EXTRA.get(msgid)
            if extra is not None:
                crc_at = i + header + length
                crc = frame_crc(buf[i + 1 : crc_at], extra)
                if crc != buf[crc_at] | buf[crc_at + 1] << 8:
                    i += 1  # not a frame after all: look for the next one
                    continue
            start, i = i, i + size
            if extra is None:
                name = f"UNKNOWN_{msgid}"
            elif wanted is None or msgid in wanted:
                plain = _PLAIN.get(msgid) if unsigned else None
                if plain is not None:
                    out.append(
                        _decode_plain(
                            plain,
                            buf[start:i],
                            header,
                            length,
                            crc,
                            (msgid, flags, compat, length, seq, system, component),
                        )
                    )
                    continue
                # pymavlink raises its bare MAVError for a refused signature, say.
                with contextlib.suppress(Exception):
                    out.append(self._parser.decode(buf[start:i]))
                continue
            else:
                name = _MAP[msgid].msgname
            out.append(
                RawFrame(
                    bytes(buf[start:i]),
                    msgid=msgid,
                    name=name,
                    system=system,
                    component=component,
                    seq=seq,
                )
            )
        del buf[:i]
        return out


def _decode_plain(
    plain: tuple[Any, Callable[[tuple[Any, ...]], tuple[Any, ...]], struct.Struct],
    frame: bytearray,
    header: int,
    length: int,
    crc: int,
    fields: tuple[int, int, int, int, int, int, int],
) -> Message:
    """What pymavlink's ``MAVLink.decode`` makes of a checked, unsigned frame, without its
    second header parse, second CRC and signing checks."""
    cls, arrange, unpacker = plain
    payload = bytes(frame[header : header + length])
    if len(payload) != unpacker.size:  # MAVLink 2 drops trailing zeros; extensions may be new
        payload = payload[: unpacker.size].ljust(unpacker.size, b"\0")
    msg = cls(*arrange(unpacker.unpack(payload)))
    signature = len(frame) - header - length - 2
    msg._signed = False
    msg._msgbuf = frame
    msg._payload = frame[6 : len(frame) - 2 - signature]  # sic: pymavlink's own slice
    msg._crc = crc
    msg._header = mavlink2.MAVLink_header(*fields)
    return msg


_REQUEST_INT_ID, _REQUEST_ID = 51, 40  # MISSION_REQUEST_INT, the legacy MISSION_REQUEST
_REQUEST_INT_EXTRA, _REQUEST_EXTRA = CRC_EXTRA[_REQUEST_INT_ID], CRC_EXTRA[_REQUEST_ID]
# Both payloads: seq (uint16), target system, target component, then the extension
# mission_type; MAVLink 2 cuts trailing zero bytes, so 1 to 5 bytes arrive (a frame of 1, a
# request for item 0 to nobody, is left to FrameReader).
_REQUEST_MIN, _REQUEST_MAX = 12 + 2, 12 + 5


def read_mission_request(data: bytes | memoryview) -> tuple[int, int, int] | None:
    """``(system, seq, mission_type)`` if ``data`` is exactly one unsigned MAVLink 2
    MISSION_REQUEST_INT or MISSION_REQUEST frame with a valid CRC, else ``None``.

    The fixed-offset reading of the one frame a mission upload answers (see the spec's v2
    layout in the module docstring): no buffer, no loop over frames, no message object. Any
    other bytes, a frame among others included, are :class:`FrameReader`'s to parse.

    >>> import pymavlink.dialects.v20.ardupilotmega as m
    >>> frame = m.MAVLink_mission_request_message(255, 190, 7, 2).pack(m.MAVLink(None, 1, 1))
    >>> read_mission_request(bytes(frame))
    (1, 7, 2)
    >>> read_mission_request(bytes(frame)[:-1]) is None
    True
    """
    end = len(data)
    if not _REQUEST_MIN <= end <= _REQUEST_MAX or data[0] != _V2 or data[2] != 0:
        return None
    length = data[1]
    if end != 12 + length or data[8] or data[9]:  # one whole frame, a message id below 256
        return None
    msgid = data[7]
    if msgid == _REQUEST_INT_ID:
        extra = _REQUEST_INT_EXTRA
    elif msgid == _REQUEST_ID:
        extra = _REQUEST_EXTRA
    else:
        return None
    if frame_crc(data[1 : end - 2], extra) != data[end - 2] | data[end - 1] << 8:
        return None
    return data[5], data[10] | data[11] << 8, data[14] if length == 5 else 0


def _next_magic(buf: bytearray, start: int, end: int) -> int:
    v2, v1 = buf.find(_V2, start), buf.find(_V1, start)
    found = [at for at in (v2, v1) if at >= 0]
    return min(found) if found else end
