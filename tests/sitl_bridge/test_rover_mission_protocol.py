"""The rover's mission protocol over a real TCP socket, message by message (pymavlink)."""

from __future__ import annotations

import itertools
import time
from collections.abc import Iterator

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mav

from logs import SimClock
from sitl_bridge import RoverConfig, RoverSim, running_rover
from tests.sitl_bridge.rover_client import Client, item, waypoint

SPEEDUP = 10.0
LAT, LON = -35.3632621, 149.1652374


@pytest.fixture
def rover() -> Iterator[RoverSim]:
    with running_rover(RoverConfig(port=0, arming_delay_s=0.5), SimClock(speedup=SPEEDUP)) as sim:
        yield sim


@pytest.fixture
def gcs(rover: RoverSim) -> Iterator[Client]:
    with Client(rover.port) as client:
        assert client.recv("HEARTBEAT") is not None
        yield client


def fence_vertex(seq: int, lat: float, lon: float) -> object:
    return mav.MAVLink_mission_item_int_message(
        1, 1, seq, mav.MAV_FRAME_GLOBAL_INT, mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
        0, 1, 4.0, 0, 0, 0, round(lat * 1e7), round(lon * 1e7), 0.0, 1,
    )  # fmt: skip


def rally_point(seq: int, lat: float, lon: float) -> object:
    return mav.MAVLink_mission_item_int_message(
        1, 1, seq, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mav.MAV_CMD_NAV_RALLY_POINT,
        0, 1, 0, 0, 0, 0, round(lat * 1e7), round(lon * 1e7), 0.0, 2,
    )  # fmt: skip


def square(n: int = 4) -> list[object]:
    return [waypoint(i, LAT + 1e-4 * i, LON + 2e-4 * i) for i in range(n)]


def test_heartbeat_is_mavlink2_from_a_rover_autopilot(gcs: Client) -> None:
    hb = gcs.recv("HEARTBEAT")
    assert (hb.type, hb.autopilot) == (mav.MAV_TYPE_GROUND_ROVER, mav.MAV_AUTOPILOT_ARDUPILOTMEGA)
    assert hb.custom_mode == 4  # HOLD
    assert hb.base_mode & mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert not hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED
    # Byte level: the first frame is MAVLink 2 (0xFD), system 1, component 1, HEARTBEAT (id 0).
    raw = bytes(gcs.raw)
    assert raw[0] == 0xFD
    assert (raw[5], raw[6]) == (1, 1)
    assert raw[7:10] == b"\x00\x00\x00"


def test_upload_requests_with_legacy_mission_request_by_default(gcs: Client) -> None:
    items = square(3)
    gcs.send(mav.MAVLink_mission_count_message(1, 1, 3, 0))
    kinds = []
    for _ in range(3):
        req = gcs.recv(["MISSION_REQUEST", "MISSION_REQUEST_INT"])
        assert (req.target_system, req.target_component, req.mission_type) == (255, 190, 0)
        kinds.append(req.get_type())
        gcs.send(items[req.seq])
    ack = gcs.recv("MISSION_ACK")
    assert kinds == ["MISSION_REQUEST"] * 3
    assert (ack.type, ack.target_system, ack.target_component) == (0, 255, 190)


def test_mission_request_int_when_selected() -> None:
    config = RoverConfig(port=0, request_int=True)
    with running_rover(config, SimClock(speedup=SPEEDUP)) as sim, Client(sim.port) as gcs:
        gcs.send(mav.MAVLink_mission_count_message(1, 1, 2, 0))
        assert gcs.recv(["MISSION_REQUEST", "MISSION_REQUEST_INT"]).get_type() == (
            "MISSION_REQUEST_INT"
        )


def test_wrong_sequence_gets_invalid_sequence_and_the_upload_goes_on(gcs: Client) -> None:
    items = square(3)
    gcs.send(mav.MAVLink_mission_count_message(1, 1, 3, 0))
    req = gcs.recv("MISSION_REQUEST")
    assert req.seq == 0
    gcs.send(items[2])
    ack = gcs.recv("MISSION_ACK")
    assert ack.type == mav.MAV_MISSION_INVALID_SEQUENCE
    gcs.send(items[0])
    for seq in (1, 2):
        req = gcs.recv("MISSION_REQUEST", where=lambda m, s=seq: m.seq == s)
        assert req is not None
        gcs.send(items[seq])
    assert gcs.recv("MISSION_ACK").type == mav.MAV_MISSION_ACCEPTED


def test_lost_item_is_requested_again_every_second() -> None:
    # A slower clock than the other tests: the gaps are measured on the wall clock here.
    speedup = 4.0
    with (
        running_rover(RoverConfig(port=0), SimClock(speedup=speedup)) as sim,
        Client(sim.port) as gcs,
    ):
        gcs.send(mav.MAVLink_mission_count_message(1, 1, 2, 0))
        stamps = []
        deadline = time.monotonic() + 4.5 / speedup
        while time.monotonic() < deadline:
            req = gcs.recv("MISSION_REQUEST", timeout=0.01)
            if req is not None:
                assert req.seq == 0
                stamps.append(time.monotonic())
    gaps = sorted((b - a) * speedup for a, b in itertools.pairwise(stamps))
    assert len(gaps) >= 3
    # Wall-clock gaps stretch and bunch on a loaded machine; their median stays near 1 s of
    # vehicle time, and none is a burst or the 8 s cancel.
    assert 0.8 <= gaps[len(gaps) // 2] <= 1.5, gaps
    assert all(0.3 <= g <= 3.0 for g in gaps), gaps


def test_silence_cancels_the_upload_after_8_seconds(gcs: Client, rover: RoverSim) -> None:
    gcs.send(mav.MAVLink_mission_count_message(1, 1, 2, 0))
    began = time.monotonic()
    ack = gcs.recv("MISSION_ACK", timeout=20 / SPEEDUP)
    waited_s = (time.monotonic() - began) * SPEEDUP
    assert ack.type == mav.MAV_MISSION_OPERATION_CANCELLED
    # Never before 8 s; the upper bound allows a loaded machine's delays.
    assert 7.9 <= waited_s <= 12.0
    # The rover is free again: another ground station may upload.
    with Client(rover.port, sysid=250) as other:
        assert other.upload(square(2)) == mav.MAV_MISSION_ACCEPTED


def test_second_uploader_is_denied_mid_transfer(gcs: Client, rover: RoverSim) -> None:
    items = square(3)
    gcs.send(mav.MAVLink_mission_count_message(1, 1, 3, 0))
    first = gcs.recv("MISSION_REQUEST")
    with Client(rover.port, sysid=250) as other:
        other.send(mav.MAVLink_mission_count_message(1, 1, 2, 0))
        denied = other.recv("MISSION_ACK")
        assert (denied.type, denied.target_system) == (mav.MAV_MISSION_DENIED, 250)
        other.send(mav.MAVLink_mission_request_list_message(1, 1, 0))
        assert other.recv("MISSION_ACK").type == mav.MAV_MISSION_DENIED
    gcs.send(items[first.seq])
    for seq in (1, 2):
        gcs.recv("MISSION_REQUEST", where=lambda m, s=seq: m.seq == s)
        gcs.send(items[seq])
    assert gcs.recv("MISSION_ACK").type == mav.MAV_MISSION_ACCEPTED


def test_more_than_655_items_get_no_space(gcs: Client) -> None:
    gcs.send(mav.MAVLink_mission_count_message(1, 1, 656, 0))
    assert gcs.recv("MISSION_ACK").type == mav.MAV_MISSION_NO_SPACE
    gcs.send(mav.MAVLink_mission_count_message(1, 1, 655, 0))
    assert gcs.recv("MISSION_REQUEST").seq == 0


def test_item_0_is_overwritten_with_home(gcs: Client) -> None:
    gcs.wait_ready()
    ack = gcs.command(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_HOME_POSITION)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    home = gcs.recv("HOME_POSITION")
    items = [waypoint(0, 10.0, 20.0), *square(4)[1:]]
    assert gcs.upload(items) == mav.MAV_MISSION_ACCEPTED
    got = gcs.download()
    assert len(got) == 4
    assert (got[0].x, got[0].y, got[0].command) == (home.latitude, home.longitude, 16)
    for sent, back in zip(items[1:], got[1:], strict=True):
        fields = ("seq", "frame", "command", "autocontinue", "param1", "param2", "x", "y", "z")
        assert [getattr(back, f) for f in fields] == [getattr(sent, f) for f in fields]


def test_mission_current_total_is_the_last_sequence_number(gcs: Client) -> None:
    assert gcs.upload(square(5)) == mav.MAV_MISSION_ACCEPTED
    current = gcs.recv("MISSION_CURRENT", where=lambda m: m.total != 0)
    assert (current.seq, current.total) == (1, 4)


@pytest.mark.parametrize(
    ("bad", "result"),
    [
        (item(1, 31010), mav.MAV_MISSION_UNSUPPORTED),
        (mav.MAVLink_mission_item_int_message(
            1, 1, 1, mav.MAV_FRAME_LOCAL_NED, 16, 0, 1, 0, 0, 0, 0, 10, 10, 0, 0
        ), mav.MAV_MISSION_UNSUPPORTED_FRAME),
        (waypoint(1, 91.0, LON), mav.MAV_MISSION_INVALID_PARAM5_X),
    ],
    ids=["unknown-command", "local-frame", "latitude"],
)  # fmt: skip
def test_an_item_the_rover_cannot_fly_ends_the_upload(
    gcs: Client, bad: object, result: int
) -> None:
    gcs.send(mav.MAVLink_mission_count_message(1, 1, 3, 0))
    gcs.recv("MISSION_REQUEST", where=lambda m: m.seq == 0)
    gcs.send(waypoint(0, LAT, LON))
    gcs.recv("MISSION_REQUEST", where=lambda m: m.seq == 1)
    gcs.send(bad)
    assert gcs.recv("MISSION_ACK").type == result
    # The upload is over: a further item is an error, and no request follows.
    gcs.send(waypoint(2, LAT, LON))
    assert gcs.recv("MISSION_ACK").type == mav.MAV_MISSION_ERROR
    assert gcs.recv("MISSION_REQUEST", timeout=2.0 / SPEEDUP) is None


def test_legacy_mission_request_is_answered_with_mission_item(gcs: Client) -> None:
    gcs.wait_ready()
    assert gcs.upload(square(3)) == mav.MAV_MISSION_ACCEPTED
    gcs.send(mav.MAVLink_mission_request_message(1, 1, 2, 0))
    got = gcs.recv(["MISSION_ITEM", "MISSION_ITEM_INT"])
    assert got.get_type() == "MISSION_ITEM"
    assert got.seq == 2
    assert got.x == pytest.approx(LAT + 2e-4, abs=5e-6)  # float32: why MISSION_ITEM_INT exists
    assert got.y == pytest.approx(LON + 4e-4, abs=5e-6)  # float32: why MISSION_ITEM_INT exists


def test_request_beyond_the_mission_tells_the_count_and_refuses(gcs: Client) -> None:
    assert gcs.upload(square(3)) == mav.MAV_MISSION_ACCEPTED
    gcs.send(mav.MAVLink_mission_request_int_message(1, 1, 7, 0))
    count = gcs.recv("MISSION_COUNT")
    assert count.count == 3
    assert gcs.recv("MISSION_ACK").type == mav.MAV_MISSION_INVALID_SEQUENCE


def test_clear_all_leaves_only_home(gcs: Client) -> None:
    assert gcs.upload(square(3)) == mav.MAV_MISSION_ACCEPTED
    gcs.send(mav.MAVLink_mission_clear_all_message(1, 1, 0))
    assert gcs.recv("MISSION_ACK").type == mav.MAV_MISSION_ACCEPTED
    assert len(gcs.download()) == 1


def test_fence_and_rally_are_stored_apart_from_the_mission(gcs: Client) -> None:
    corners = [(0, 0), (0, 1e-3), (1e-3, 1e-3), (1e-3, 0)]
    fence = [fence_vertex(i, LAT + dy, LON + dx) for i, (dx, dy) in enumerate(corners)]
    rally = [rally_point(0, LAT, LON)]
    assert gcs.upload(square(3)) == mav.MAV_MISSION_ACCEPTED
    assert gcs.upload(fence, mission_type=1) == mav.MAV_MISSION_ACCEPTED
    assert gcs.upload(rally, mission_type=2) == mav.MAV_MISSION_ACCEPTED
    assert [(m.x, m.y) for m in gcs.download(mission_type=1)] == [(m.x, m.y) for m in fence]
    back = gcs.download(mission_type=2)
    assert [(m.command, m.mission_type) for m in back] == [(5100, 2)]
    assert len(gcs.download(mission_type=0)) == 3
    # A waypoint is not a fence item; an item of a type not being uploaded is an error.
    wp = waypoint(0, LAT, LON)
    assert gcs.upload([wp], mission_type=1) == mav.MAV_MISSION_ERROR
    wp.mission_type = 1
    assert gcs.upload([wp], mission_type=1) == mav.MAV_MISSION_UNSUPPORTED


def test_set_current_is_confirmed_by_mission_current(gcs: Client) -> None:
    assert gcs.upload(square(4)) == mav.MAV_MISSION_ACCEPTED
    gcs.send(mav.MAVLink_mission_set_current_message(1, 1, 3))
    assert gcs.recv("MISSION_CURRENT", where=lambda m: m.seq == 3) is not None


def test_messages_for_another_system_are_ignored(gcs: Client) -> None:
    gcs.send(mav.MAVLink_mission_count_message(7, 1, 3, 0))
    assert gcs.recv(["MISSION_REQUEST", "MISSION_ACK"], timeout=0.3) is None
