"""Hostile bytes on the rover's MAVLink port: random bytes, valid frames with bytes flipped, and
well-formed messages with nonsense fields, sent over real TCP to a running rover. It keeps
serving (heartbeats, answers, new connections), and its mission is exactly what was uploaded:
nothing half-received replaces it."""

from __future__ import annotations

import math
import socket
import threading
from collections.abc import Iterator
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import ardupilotmega as mav

from logs import SimClock
from sitl_bridge import RoverConfig, RoverSim, running_rover
from tests.sitl_bridge.rover_client import Client, waypoint
from tests.sitl_bridge.test_rover_lossy_link import download_with_retries

FIELDS = ("seq", "frame", "command", "param1", "param2", "x", "y", "z", "mission_type")
ITEMS = [waypoint(i, -35.36 + 1e-5 * i, 149.16 + 2e-5 * i, radius_m=1.0) for i in range(6)]


def _packed(msg: Any) -> bytes:
    return bytes(msg.pack(mav.MAVLink(None, srcSystem=255, srcComponent=190)))


VALID = [
    _packed(m)
    for m in (
        *ITEMS,
        mav.MAVLink_mission_count_message(1, 1, 3, 0),
        mav.MAVLink_mission_clear_all_message(1, 1, 0),
        mav.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0),
        mav.MAVLink_set_mode_message(1, 1, 0),
        mav.MAVLink_mission_request_list_message(1, 1, 0),
        mav.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3),
    )
]


@pytest.fixture(scope="module")
def rover() -> Iterator[tuple[RoverSim, Client]]:
    config = RoverConfig(port=0, arming_delay_s=0.5)
    with running_rover(config, SimClock(speedup=20.0)) as sim, Client(sim.port) as gcs:
        gcs.wait_ready()
        assert gcs.upload(ITEMS) == mav.MAV_MISSION_ACCEPTED
        yield sim, gcs


def _still_serving(sim: RoverSim, gcs: Client) -> None:
    assert gcs.recv("HEARTBEAT", timeout=3.0) is not None
    assert any(t.name == "rover-1" and t.is_alive() for t in threading.enumerate())
    # A garbage header can swallow the next real frame (its length field said so), as on a
    # noisy serial line: a ground station retries, and the rover must answer the retry.
    back = download_with_retries(gcs, deadline_s=10.0)
    # Item 0 is home, which the rover keeps itself (ArduPilot's convention).
    assert [[getattr(m, f) for f in FIELDS] for m in back[1:]] == [
        [getattr(m, f) for f in FIELDS] for m in ITEMS[1:]
    ]


def _send_raw(port: int, data: bytes) -> None:
    # A second, hostile ground station on its own connection.
    with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
        s.sendall(data)


@settings(max_examples=15, deadline=None)
@given(st.binary(min_size=1, max_size=512))
def test_random_bytes(rover: tuple[RoverSim, Client], data: bytes) -> None:
    sim, gcs = rover
    _send_raw(sim.port, data)
    gcs.sock.sendall(data)  # and in the middle of the trusted stream
    _still_serving(sim, gcs)


@settings(max_examples=15, deadline=None)
@given(
    st.sampled_from(VALID),
    st.lists(st.tuples(st.integers(0, 300), st.integers(0, 255)), min_size=1, max_size=4),
    st.integers(0, 3),
)
def test_valid_frames_with_bytes_flipped(
    rover: tuple[RoverSim, Client], frame: bytes, flips: list[tuple[int, int]], cut: int
) -> None:
    sim, gcs = rover
    data = bytearray(frame)
    for where, value in flips:
        i = where % len(data)
        if data[i] == value:
            value ^= 0xFF
        data[i] = value
    if data == bytearray(frame):
        return
    # A flipped frame fails its CRC (or is shortened by a flipped length): never applied.
    gcs.sock.sendall(
        bytes(data[: len(data) - cut]) + _packed(mav.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3))
    )
    _still_serving(sim, gcs)


NUM = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=32),
    st.integers(-(2**31), 2**31 - 1).map(float),
)


@settings(max_examples=8, deadline=None)
@given(
    st.integers(0, 65535),
    st.lists(NUM, min_size=7, max_size=7),
    st.integers(0, 255),
)
def test_nonsense_commands_and_stray_mission_messages(
    rover: tuple[RoverSim, Client], command: int, params: list[float], seq: int
) -> None:
    sim, gcs = rover
    # Well-formed frames with out-of-range fields. Commands that legitimately change the mission
    # are not sent (that is not a fault); every other command leaves it alone.
    if command in {mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, mav.MAV_CMD_MISSION_START}:
        command = 0
    for msg in (
        mav.MAVLink_command_long_message(1, 1, command, 0, *params),
        mav.MAVLink_command_int_message(
            1,
            1,
            6,
            command,
            0,
            0,
            *params[:4],
            int(params[4]) if math.isfinite(params[4]) and abs(params[4]) < 2**31 else 0,
            0,
            params[6],
        ),
        mav.MAVLink_mission_item_int_message(1, 1, seq, 6, 16, 0, 1, *params[:4], 0, 0, 0.0, 0),
        mav.MAVLink_mission_request_int_message(1, 1, seq, 0),
        mav.MAVLink_mission_ack_message(1, 1, seq % 16, 0),
        mav.MAVLink_set_mode_message(1, 1, seq),
    ):
        gcs.send(msg)
    # An upload begun and abandoned half-way (a count, one item, then silence): the rover
    # times it out and keeps the old mission, never a mix.
    gcs.send(mav.MAVLink_mission_count_message(1, 1, 2 + seq % 5, 0))
    gcs.recv(["MISSION_REQUEST_INT", "MISSION_REQUEST"], timeout=1.0)
    gcs.send(ITEMS[0])
    _wait_upload_abandoned(gcs)
    _still_serving(sim, gcs)


def test_a_position_off_the_map_is_refused_not_fatal(rover: tuple[RoverSim, Client]) -> None:
    # Found by the test above (a fresh seed): a DO_REPOSITION to 0.0000367 S, 0 E, the other
    # side of the Earth from the map, raised in the rover's loop and stopped the vehicle.
    sim, gcs = rover
    reposition = mav.MAV_CMD_DO_REPOSITION
    gcs.send(mav.MAVLink_command_int_message(1, 1, 6, reposition, 0, 0, -1, 0, 0, 0, -367, 0, 0))
    ack = gcs.recv("COMMAND_ACK", timeout=2.0, where=lambda m: m.command == reposition)
    assert ack.result == mav.MAV_RESULT_DENIED
    # Nor does a position target there in GUIDED, which has no answer of its own.
    set_mode = mav.MAV_CMD_DO_SET_MODE
    gcs.send(mav.MAVLink_command_long_message(1, 1, set_mode, 0, 1, 15, 0, 0, 0, 0, 0))
    ack = gcs.recv("COMMAND_ACK", timeout=2.0, where=lambda m: m.command == set_mode)
    assert ack.result == mav.MAV_RESULT_ACCEPTED  # GUIDED
    gcs.send(mav.MAVLink_set_position_target_global_int_message(
        0, 1, 1, 6, 0b110111111000, 10**9, 10**9, 0, 0, 0, 0, 0, 0, 0, 0, 0))  # fmt: skip
    _still_serving(sim, gcs)


def test_values_the_wire_cannot_carry_are_refused_not_fatal(rover: tuple[RoverSim, Client]) -> None:
    # Found by the fuzz test above (a fresh seed): a DO_SET_HOME 3,000,000 km up was taken, and
    # the HOME_POSITION announcing it (millimetres in 32 bits) could not be packed: the rover's
    # loop stopped.
    sim, gcs = rover
    set_home = mav.MAV_CMD_DO_SET_HOME
    for alt_m in (3e9, -3e9, math.nan, math.inf):
        gcs.send(mav.MAVLink_command_long_message(
            1, 1, set_home, 0, 0, 0, 0, 0, -35.3632, 149.1652, alt_m))  # fmt: skip
        ack = gcs.recv("COMMAND_ACK", timeout=2.0, where=lambda m: m.command == set_home)
        assert ack.result == mav.MAV_RESULT_DENIED, alt_m
    # Nor a pump PWM beyond SERVO_OUTPUT_RAW's 16 bits, asked for at once.
    set_servo, interval = mav.MAV_CMD_DO_SET_SERVO, mav.MAV_CMD_SET_MESSAGE_INTERVAL
    servo_raw = mav.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW
    gcs.send(mav.MAVLink_command_long_message(1, 1, interval, 0, servo_raw, 2e5, 0, 0, 0, 0, 0))
    gcs.send(mav.MAVLink_command_long_message(1, 1, set_servo, 0, 9, 70000, 0, 0, 0, 0, 0))
    ack = gcs.recv("COMMAND_ACK", timeout=2.0, where=lambda m: m.command == set_servo)
    assert ack.result == mav.MAV_RESULT_DENIED
    assert gcs.recv("SERVO_OUTPUT_RAW", timeout=2.0).servo9_raw != 70000 % 65536
    _still_serving(sim, gcs)


def _wait_upload_abandoned(gcs: Client) -> None:
    # The rover re-requests, then gives up with OPERATION_CANCELLED; a download before then
    # would be refused as "busy".
    gcs.recv("MISSION_ACK", timeout=5.0, where=lambda m: m.type != mav.MAV_MISSION_ACCEPTED)
