"""FrameReader: the frames pymavlink would find, in any pieces, decoded only when asked."""

from __future__ import annotations

import random

import pytest
from pymavlink.dialects.v20 import ardupilotmega as m

from gcs.link import RawFrame
from gcs.link._codec import new_mavlink
from gcs.link._frames import FrameReader
from logs import enable_signing

KEY = bytes(range(32))


def _stream(seed: int, count: int = 120) -> list[bytes]:
    """Frames of the types a rover sends, v2 and some v1, from two systems."""
    rng = random.Random(seed)
    packers = {1: m.MAVLink(None, 1, 1), 2: m.MAVLink(None, 2, 1)}
    out = []
    for i in range(count):
        sysid = rng.choice((1, 2))
        msg = rng.choice(
            [
                m.MAVLink_heartbeat_message(10, 3, 129, 10, 4, 3),
                m.MAVLink_attitude_message(i, 0.1, -0.2, 0.3, 0.0, 0.0, 0.0),
                m.MAVLink_global_position_int_message(
                    i, -353632610 + i, 1491652300, 5, 5, 1, 2, 0, 900
                ),
                m.MAVLink_statustext_message(4, f"text {i}".encode()),
                m.MAVLink_vfr_hud_message(1.0, 1.0, 90, 30, 584.0, 0.0),
            ]
        )
        frame = msg.pack(packers[sysid], force_mavlink1=rng.random() < 0.2)
        packers[sysid].seq = (packers[sysid].seq + 1) % 256
        out.append(bytes(frame))
    return out


def _pieces(data: bytes, rng: random.Random) -> list[bytes]:
    out, i = [], 0
    while i < len(data):
        n = rng.randint(1, 40)
        out.append(data[i : i + n])
        i += n
    return out


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_frames_and_messages_are_pymavlink_s_in_any_pieces(seed: int) -> None:
    frames = _stream(seed)
    expected = new_mavlink().parse_buffer(b"".join(frames))
    reader = FrameReader(new_mavlink())
    got = [
        msg
        for piece in _pieces(b"".join(frames), random.Random(seed))
        for msg in reader.feed(piece)
    ]
    assert [bytes(msg.get_msgbuf()) for msg in got] == frames
    assert [msg.to_dict() for msg in got] == [msg.to_dict() for msg in expected]
    assert [(msg.get_srcSystem(), msg.get_seq()) for msg in got] == [
        (msg.get_srcSystem(), msg.get_seq()) for msg in expected
    ]


def test_only_the_named_types_are_decoded_and_the_rest_keep_header_and_bytes() -> None:
    frames = _stream(3)
    reader = FrameReader(new_mavlink(), decode={"HEARTBEAT", "STATUSTEXT"})
    got = reader.feed(b"".join(frames))
    assert [bytes(msg.get_msgbuf()) for msg in got] == frames
    reference = new_mavlink().parse_buffer(b"".join(frames))
    for msg, ref in zip(got, reference, strict=True):
        assert msg.get_type() == ref.get_type()
        assert msg.get_srcSystem() == ref.get_srcSystem()
        assert msg.get_srcComponent() == ref.get_srcComponent()
        assert msg.get_seq() == ref.get_seq()
        assert msg.get_msgId() == ref.get_msgId()
        if ref.get_type() in ("HEARTBEAT", "STATUSTEXT"):
            assert msg.to_dict() == ref.to_dict()
        else:
            assert isinstance(msg, RawFrame)


def test_garbage_and_a_corrupted_frame_lose_only_themselves() -> None:
    frames = _stream(4, count=30)
    broken = bytearray(frames[5])
    broken[1] = 200  # a length byte hit by noise: the frame would swallow the ones after it
    reader = FrameReader(new_mavlink(), decode=())
    got = reader.feed(b"\x00\xfe\x01junk" + b"".join(frames[:5]) + bytes(broken))
    # Until 212 bytes are there, the broken frame may still be one; then its CRC fails.
    got += reader.feed(b"".join(frames[6:]))
    assert [bytes(msg.get_msgbuf()) for msg in got] == frames[:5] + frames[6:]
    # A bad CRC too.
    bad = bytearray(frames[2])
    bad[-1] ^= 0xFF
    got = FrameReader(new_mavlink()).feed(b"".join(frames[:2]) + bytes(bad) + frames[3])
    assert [bytes(msg.get_msgbuf()) for msg in got] == [*frames[:2], frames[3]]


def test_a_message_the_dialect_does_not_know_is_passed_on_by_its_length() -> None:
    hb = bytes(m.MAVLink_heartbeat_message(10, 3, 0, 0, 4, 3).pack(m.MAVLink(None, 1, 1)))
    unknown = bytes([0xFD, 3, 0, 0, 7, 1, 1, 0x39, 0x30, 0x00, 1, 2, 3, 0xAA, 0xBB])  # id 12345
    got = FrameReader(new_mavlink(), decode=()).feed(unknown + hb)
    assert [msg.get_type() for msg in got] == ["UNKNOWN_12345", "HEARTBEAT"]
    assert got[0].get_msgbuf() == unknown


def test_a_signed_link_checks_every_frame_whatever_its_type() -> None:
    vehicle = m.MAVLink(None, 1, 1)
    enable_signing(vehicle, KEY)
    signed = bytes(m.MAVLink_attitude_message(1, 0, 0, 0, 0, 0, 0).pack(vehicle))
    unsigned = bytes(m.MAVLink_attitude_message(2, 0, 0, 0, 0, 0, 0).pack(m.MAVLink(None, 1, 1)))
    forged = bytearray(signed)
    forged[-1] ^= 1  # the signature no longer matches
    parser = new_mavlink()
    refused: list[str] = []
    enable_signing(parser, KEY, on_reject=refused.append)
    got = FrameReader(parser, decode={"HEARTBEAT"}).feed(unsigned + bytes(forged) + signed)
    assert [(msg.get_type(), msg.time_boot_ms) for msg in got] == [("ATTITUDE", 1)]
    assert len(refused) == 2
