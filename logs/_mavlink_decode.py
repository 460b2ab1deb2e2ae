"""Raw MAVLink frames -> one JSON object per message, for the record and for Foxglove.

Ground control publishes every frame it received or sent on ``gcs/mavlink/<sysid>/{rx,tx}``
as the exact bytes. The recorder keeps those bytes and also decodes them with pymavlink's
MAVLink 2 ``ardupilotmega`` parser (one parser per stream, so a frame split across two
payloads still parses). Each message becomes ``{"header": {...}, <fields>}`` on a channel
named after the message, with a JSON Schema generated from the dialect's field types.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cache
from typing import Any

_INTEGER_TYPES = {"int8_t", "uint8_t", "int16_t", "uint16_t", "int32_t", "uint32_t"}
_INTEGER_TYPES |= {"int64_t", "uint64_t", "uint8_t_mavlink_version"}


def _dialect() -> Any:
    from pymavlink.dialects.v20 import ardupilotmega

    return ardupilotmega


@dataclass(frozen=True, slots=True, kw_only=True)
class DecodedFrame:
    """One parsed MAVLink message: its name, header and fields (JSON-able)."""

    name: str
    msgid: int
    sysid: int
    compid: int
    seq: int
    fields: dict[str, Any]

    def as_json(self) -> dict[str, Any]:
        header = {"sysid": self.sysid, "compid": self.compid, "seq": self.seq, "msgid": self.msgid}
        return {"header": header, **self.fields}


@dataclass(slots=True, kw_only=True)
class MavlinkStream:
    """A MAVLink 2 parser for one direction of one vehicle's link.

    ``bad_bytes`` counts the bytes pymavlink could not parse (noise, a corrupt CRC); they are
    skipped, never raised, because the raw channel keeps them anyway.

    >>> from pymavlink.dialects.v20 import ardupilotmega as mav
    >>> frame = mav.MAVLink(None, srcSystem=1, srcComponent=1).heartbeat_encode(10, 3, 0, 0, 0)
    >>> out = MavlinkStream().feed(frame.pack(mav.MAVLink(None, srcSystem=1, srcComponent=1)))
    >>> out[0].name, out[0].fields["type"]
    ('HEARTBEAT', 10)
    """

    bad_bytes: int = 0
    _parser: Any = field(default=None, repr=False)

    def feed(self, data: bytes) -> list[DecodedFrame]:
        if self._parser is None:
            self._parser = _dialect().MAVLink(None)
            self._parser.robust_parsing = True
        try:
            messages = self._parser.parse_buffer(data) or []
        except Exception:  # pymavlink raises bare MAVError (and worse) on hostile bytes
            self.bad_bytes += len(data)
            return []
        out: list[DecodedFrame] = []
        for msg in messages:
            name = msg.get_type()
            if name == "BAD_DATA":
                self.bad_bytes += len(msg.data)
                continue
            fields = {k: _jsonable(v) for k, v in msg.to_dict().items() if k != "mavpackettype"}
            out.append(
                DecodedFrame(
                    name=name,
                    msgid=msg.get_msgId(),
                    sysid=msg.get_srcSystem(),
                    compid=msg.get_srcComponent(),
                    seq=msg.get_seq(),
                    fields=fields,
                )
            )
        return out


def _jsonable(value: Any) -> Any:
    if isinstance(value, bytes | bytearray):
        return list(value)
    if isinstance(value, list):
        return [_jsonable(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        # JSON has no NaN; MAVLink uses NaN for "unset" (e.g. COMMAND_LONG params).
        return None
    return value


def _field_schema(ftype: str, length: int) -> dict[str, Any]:
    if ftype == "char":
        return {"type": "string"}
    base: dict[str, Any] = (
        {"type": "integer"} if ftype in _INTEGER_TYPES else {"type": ["number", "null"]}
    )
    return {"type": "array", "items": base} if length else base


@cache
def message_schema(name: str) -> dict[str, Any]:
    """The JSON Schema of a decoded message (``header`` plus the dialect's fields).

    >>> message_schema("HEARTBEAT")["properties"]["custom_mode"]
    {'type': 'integer'}
    """
    cls = next(c for c in _dialect().mavlink_map.values() if c.msgname == name)
    props: dict[str, Any] = {
        "header": {
            "type": "object",
            "properties": {k: {"type": "integer"} for k in ("sysid", "compid", "seq", "msgid")},
        }
    }
    # array_lengths follows the wire order (ordered_fieldnames), fieldtypes the XML order.
    lengths = dict(zip(cls.ordered_fieldnames, cls.array_lengths, strict=True))
    for fname, ftype in zip(cls.fieldnames, cls.fieldtypes, strict=True):
        props[fname] = _field_schema(ftype, lengths[fname])
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": f"mavlink.{name}",
        "description": f"MAVLink 2 {name} (ardupilotmega dialect), decoded by the recorder",
        "type": "object",
        "properties": props,
        "required": ["header", *cls.fieldnames],
    }
