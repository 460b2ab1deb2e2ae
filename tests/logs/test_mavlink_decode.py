"""Raw MAVLink frames -> one JSON message per frame, valid against the generated schema."""

from __future__ import annotations

import jsonschema
from pymavlink.dialects.v20 import ardupilotmega as mav

from logs._mavlink_decode import MavlinkStream, message_schema


def _frames() -> list[bytes]:
    link = mav.MAVLink(None, srcSystem=3, srcComponent=1)
    return [
        link.heartbeat_encode(10, 3, 0, 0, 0).pack(link),
        link.global_position_int_encode(1000, 455_000_000, 72_500_000, 0, 0, 1, -2, 0, 9000).pack(
            link
        ),
        link.command_long_encode(1, 1, 400, 0, float("nan"), 0, 0, 0, 0, 0, 0).pack(link),
        link.param_value_encode(b"WP_SPEED", 2.5, 9, 100, 3).pack(link),
    ]


def test_each_frame_decodes_to_json_that_fits_its_schema() -> None:
    stream = MavlinkStream()
    got = [f for frame in _frames() for f in stream.feed(frame)]
    assert [f.name for f in got] == [
        "HEARTBEAT",
        "GLOBAL_POSITION_INT",
        "COMMAND_LONG",
        "PARAM_VALUE",
    ]
    assert {(f.sysid, f.compid) for f in got} == {(3, 1)}
    assert got[1].fields["lat"] == 455_000_000
    assert got[2].fields["param1"] is None  # NaN has no JSON form
    assert got[3].fields["param_id"] == "WP_SPEED"
    for frame in got:
        jsonschema.validate(frame.as_json(), message_schema(frame.name))
    assert stream.bad_bytes == 0


def test_split_frames_and_noise() -> None:
    stream = MavlinkStream()
    a, b = _frames()[:2]
    assert stream.feed(a[:5]) == []
    assert [f.name for f in stream.feed(a[5:] + b"\x01\x02junk" + b)] == [
        "HEARTBEAT",
        "GLOBAL_POSITION_INT",
    ]
    assert stream.bad_bytes == 6
    corrupt = bytearray(a)
    corrupt[-1] ^= 0xFF  # bad CRC
    assert stream.feed(bytes(corrupt)) == []
    assert stream.bad_bytes > 6


def test_every_dialect_message_has_a_valid_schema() -> None:
    for cls in mav.mavlink_map.values():
        jsonschema.Draft202012Validator.check_schema(message_schema(cls.msgname))
