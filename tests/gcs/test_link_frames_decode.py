"""FrameReader's one-unpack decode builds, for every message type it decodes that way, the very
object pymavlink's own ``decode`` builds: every attribute, the header's included."""

from __future__ import annotations

import math
import random
import struct
from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as m

from gcs.link._codec import new_mavlink
from gcs.link._frames import _PLAIN, FrameReader

_INT_RANGES = {
    "int8_t": (-(2**7), 2**7 - 1),
    "uint8_t": (0, 2**8 - 1),
    "int16_t": (-(2**15), 2**15 - 1),
    "uint16_t": (0, 2**16 - 1),
    "int32_t": (-(2**31), 2**31 - 1),
    "uint32_t": (0, 2**32 - 1),
    "int64_t": (-(2**63), 2**63 - 1),
    "uint64_t": (0, 2**64 - 1),
}


def _value(kind: str, rng: random.Random) -> Any:
    if rng.random() < 0.3:
        return 0  # trailing zeros are cut from MAVLink 2 payloads: every length occurs
    if kind in ("float", "double"):
        value = rng.choice([rng.uniform(-1e6, 1e6), math.inf, -0.0, 1e-30])
        # The float32 the wire carries, so that pymavlink's object and ours hold the same.
        return struct.unpack("<f", struct.pack("<f", value))[0] if kind == "float" else value
    low, high = _INT_RANGES[kind.replace("_mavlink_version", "")]
    return rng.randint(low, high)


def _fields(attrs: dict[str, Any]) -> dict[str, Any]:
    out = dict(attrs)
    out["_header"] = vars(out["_header"])
    return out


@pytest.mark.parametrize("version", [1, 2])
def test_every_plain_message_decodes_to_pymavlinks_object(version: int) -> None:
    rng = random.Random(version)
    sender = m.MAVLink(None, 7, 3)
    checked = 0
    for msgid, (cls, *_rest) in sorted(_PLAIN.items()):
        if version == 1 and msgid > 255:
            continue
        for _ in range(3):
            values = [_value(t, rng) for t in cls.fieldtypes]
            frame = bytes(cls(*values).pack(sender, force_mavlink1=version == 1))
            sender.seq = (sender.seq + 1) % 256
            (ours,) = FrameReader(new_mavlink()).feed(frame)
            theirs = new_mavlink().decode(bytearray(frame))
            assert type(ours) is type(theirs)
            assert _fields(vars(ours)) == _fields(vars(theirs)), cls.msgname
            assert ours.to_dict() == theirs.to_dict()
            assert bytes(ours.get_msgbuf()) == frame
            checked += 1
    assert checked > 300 if version == 2 else checked > 100
