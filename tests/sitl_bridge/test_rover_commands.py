"""Commands, modes and telemetry of the rover over a real TCP socket (pymavlink)."""

from __future__ import annotations

import socket
import time
from collections.abc import Iterator
from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mav

from logs import SimClock
from missions import grid_m_to_latlon
from sitl_bridge import RoverConfig, RoverSim, running_rover
from tests.sitl_bridge.rover_client import Client, waypoint

SPEEDUP = 10.0
AUTO, HOLD, GUIDED = 10, 4, 15


@pytest.fixture
def rover() -> Iterator[RoverSim]:
    with running_rover(RoverConfig(port=0, arming_delay_s=0.5), SimClock(speedup=SPEEDUP)) as sim:
        yield sim


@pytest.fixture
def gcs(rover: RoverSim) -> Iterator[Client]:
    with Client(rover.port) as client:
        yield client


def set_mode(gcs: Client, mode: int) -> None:
    gcs.send(mav.MAVLink_set_mode_message(1, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, mode))


def test_arming_is_refused_until_the_position_estimate_is_ready() -> None:
    config = RoverConfig(port=0, arming_delay_s=20.0)
    with running_rover(config, SimClock(speedup=SPEEDUP)) as sim, Client(sim.port) as gcs:
        ack = gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        assert ack.result == mav.MAV_RESULT_FAILED
        text = gcs.recv("STATUSTEXT", where=lambda m: "PreArm" in m.text)
        assert text.text == "PreArm: Need Position Estimate"
        assert text.severity == mav.MAV_SEVERITY_WARNING
        gps = gcs.recv("GPS_RAW_INT")
        assert gps.fix_type < 3
        # Ready after 20 s of vehicle time (2 s of wall time at 10x).
        gcs.wait_ready(timeout=3.0)
        assert gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_ACCEPTED
        hb = gcs.recv("HEARTBEAT", where=lambda m: m.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)
        assert hb.system_status == mav.MAV_STATE_ACTIVE


def test_set_mode_is_confirmed_only_by_the_heartbeat(gcs: Client) -> None:
    set_mode(gcs, GUIDED)
    hb = gcs.recv("HEARTBEAT", where=lambda m: m.custom_mode == GUIDED, timeout=2.0)
    assert hb is not None
    assert gcs.recv("COMMAND_ACK", timeout=0.3) is None


def test_do_set_mode_command_is_acknowledged(gcs: Client) -> None:
    ack = gcs.command(mav.MAV_CMD_DO_SET_MODE, 1, GUIDED)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    assert gcs.recv("HEARTBEAT", where=lambda m: m.custom_mode == GUIDED) is not None


def test_auto_without_a_mission_is_refused(gcs: Client) -> None:
    set_mode(gcs, AUTO)
    text = gcs.recv("STATUSTEXT", where=lambda m: "Flight mode change failed" in m.text)
    assert text is not None
    beats = gcs.collect("HEARTBEAT", 0.4)
    assert beats
    assert all(b.custom_mode == HOLD for b in beats)
    assert gcs.command(mav.MAV_CMD_DO_SET_MODE, 1, AUTO).result == mav.MAV_RESULT_FAILED
    assert gcs.command(mav.MAV_CMD_MISSION_START).result == mav.MAV_RESULT_FAILED


def test_unknown_commands_are_unsupported(gcs: Client) -> None:
    ack = gcs.command(mav.MAV_CMD_NAV_TAKEOFF)
    assert ack.result == mav.MAV_RESULT_UNSUPPORTED
    assert (ack.target_system, ack.target_component) == (255, 190)
    assert gcs.command(mav.MAV_CMD_DO_FLIGHTTERMINATION, 1).result == mav.MAV_RESULT_UNSUPPORTED


def test_command_int_is_handled_like_command_long(gcs: Client, rover: RoverSim) -> None:
    gcs.wait_ready()
    lat, lon = -35.36, 149.17
    gcs.send(
        mav.MAVLink_command_int_message(
            1, 1, mav.MAV_FRAME_GLOBAL, mav.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0, 0, 0,
            round(lat * 1e7), round(lon * 1e7), 600.0,
        )
    )  # fmt: skip
    ack = gcs.recv("COMMAND_ACK", where=lambda m: m.command == mav.MAV_CMD_DO_SET_HOME)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    home = gcs.recv("HOME_POSITION")
    assert (home.latitude, home.longitude) == (round(lat * 1e7), round(lon * 1e7))
    # And item 0 of the mission follows home.
    assert gcs.download()[0].x == round(lat * 1e7)


def _rate_hz(messages: list[Any]) -> float:
    """Messages per second of the vehicle's own clock (``time_boot_ms``), which a loaded
    machine slows down together with the rover: a wall-clock count would not be."""
    stamps = [m.time_boot_ms for m in messages]
    assert len(stamps) >= 6, stamps
    return (len(stamps) - 1) / ((stamps[-1] - stamps[0]) / 1000)


def _interval_us(client: Client, msg_id: int) -> int:
    client.send(mav.MAVLink_command_long_message(1, 1, mav.MAV_CMD_GET_MESSAGE_INTERVAL, 0,
                                                 msg_id, 0, 0, 0, 0, 0, 0))  # fmt: skip
    return int(client.recv("MESSAGE_INTERVAL").interval_us)


def test_message_interval_is_set_per_link(gcs: Client, rover: RoverSim) -> None:
    msg_id = mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT
    # 1 Hz of vehicle time on this link; the default is 4 Hz. (Slow rates: a starved rover
    # falls behind a fast one, and the bounds must hold on a loaded machine.)
    ack = gcs.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1_000_000)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    assert _interval_us(gcs, msg_id) == 1_000_000
    gcs.collect("GLOBAL_POSITION_INT", 0.1)
    assert 0.6 <= _rate_hz(gcs.collect("GLOBAL_POSITION_INT", 1.0)) <= 1.5
    with Client(rover.port, sysid=250) as other:
        # The other link keeps the default.
        assert _interval_us(other, msg_id) == 250_000
        other.collect("GLOBAL_POSITION_INT", 0.1)
        assert 2.5 <= _rate_hz(other.collect("GLOBAL_POSITION_INT", 1.0)) <= 5.5
    ack = gcs.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, -1)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    gcs.collect("GLOBAL_POSITION_INT", 0.1)
    assert gcs.collect("GLOBAL_POSITION_INT", 0.5) == []
    assert gcs.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, 9999, 1000).result == (
        mav.MAV_RESULT_FAILED
    )


def test_request_data_stream_starts_and_stops_a_stream(gcs: Client) -> None:
    gcs.send(mav.MAVLink_request_data_stream_message(1, 1, mav.MAV_DATA_STREAM_EXTRA1, 0, 0))
    gcs.collect("ATTITUDE", 0.1)
    assert gcs.collect("ATTITUDE", 0.4) == []
    gcs.send(mav.MAVLink_request_data_stream_message(1, 1, mav.MAV_DATA_STREAM_EXTRA1, 2, 1))
    gcs.collect("ATTITUDE", 0.1)
    # 2 Hz of vehicle time, within loose bounds (see _rate_hz).
    assert 1.2 <= _rate_hz(gcs.collect("ATTITUDE", 1.0)) <= 3.0


def test_every_client_sees_the_whole_stream(gcs: Client, rover: RoverSim) -> None:
    with Client(rover.port, sysid=250) as other, Client(rover.port, sysid=251) as third:
        for client in (gcs, other, third):
            for kind in ("HEARTBEAT", "SYS_STATUS", "GPS_RAW_INT", "GLOBAL_POSITION_INT",
                         "ATTITUDE", "VFR_HUD", "MISSION_CURRENT"):  # fmt: skip
                assert client.recv(kind) is not None, kind
        # A STATUSTEXT caused by one client reaches all of them.
        gcs.command(mav.MAV_CMD_DO_SET_RELAY, 0, 1)
        for client in (gcs, other, third):
            assert client.recv("STATUSTEXT", where=lambda m: m.text == "Pump on") is not None


def test_sys_status_reports_the_battery(gcs: Client) -> None:
    status = gcs.recv("SYS_STATUS")
    assert 11_000 <= status.voltage_battery <= 12_600
    assert 0 < status.battery_remaining <= 100


def test_mission_runs_to_mission_complete_and_stops_in_auto_armed(
    gcs: Client, rover: RoverSim
) -> None:
    gcs.wait_ready()
    g = rover.georef
    points = [(0.0, 0.0), (0.0, 15.0), (15.0, 15.0)]
    items = [waypoint(i, *grid_m_to_latlon(g, x, y)) for i, (x, y) in enumerate(points)]
    assert gcs.upload(items) == mav.MAV_MISSION_ACCEPTED
    assert gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_ACCEPTED
    assert gcs.command(mav.MAV_CMD_MISSION_START).result == mav.MAV_RESULT_ACCEPTED
    reached = []
    deadline = time.monotonic() + 10
    done = None
    while time.monotonic() < deadline and done is None:
        msg = gcs.recv(["MISSION_ITEM_REACHED", "STATUSTEXT"], timeout=0.5)
        if msg is None:
            continue
        if msg.get_type() == "MISSION_ITEM_REACHED":
            reached.append(msg.seq)
        elif msg.text == "Mission Complete":
            done = msg
    assert done is not None
    assert reached == [1, 2]
    current = gcs.recv("MISSION_CURRENT")
    assert (current.seq, current.total, current.mission_state) == (2, 2, mav.MISSION_STATE_COMPLETE)
    gcs.collect("VFR_HUD", 0.5)
    hud = gcs.recv("VFR_HUD")
    hb = gcs.recv("HEARTBEAT")
    assert hb.custom_mode == AUTO
    assert hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED
    assert hud.groundspeed < 0.05


def test_rover_closes_cleanly_with_a_client_connected(rover: RoverSim) -> None:
    with Client(rover.port) as gcs:
        assert gcs.recv("HEARTBEAT") is not None
    # A client that vanishes mid-stream leaves the rover serving the others.
    raw = socket.create_connection(("127.0.0.1", rover.port))
    raw.close()
    with Client(rover.port) as again:
        assert again.recv("HEARTBEAT") is not None


def test_nonsense_parameters_are_refused_and_the_rover_goes_on(gcs: Client) -> None:
    nan = float("nan")
    assert gcs.command(mav.MAV_CMD_DO_SET_SERVO, 9, nan).result == mav.MAV_RESULT_DENIED
    assert gcs.command(mav.MAV_CMD_REQUEST_MESSAGE, float("inf")).result == mav.MAV_RESULT_DENIED
    gcs.send(mav.MAVLink_mission_count_message(1, 1, 1, 0))
    gcs.recv("MISSION_REQUEST")
    gcs.send(mav.MAVLink_mission_item_message(1, 1, 0, 3, 16, 0, 1, 0, 0, 0, 0, nan, nan, 0, 0))
    assert gcs.recv("MISSION_ACK").type == mav.MAV_MISSION_INVALID
    assert gcs.command(mav.MAV_CMD_DO_SET_MODE, 1, GUIDED).result == mav.MAV_RESULT_ACCEPTED


def test_arming_in_auto_with_the_mission_cleared_says_why(gcs: Client, rover: RoverSim) -> None:
    gcs.wait_ready()
    g = rover.georef
    items = [waypoint(i, *grid_m_to_latlon(g, 0.0, 10.0 * i)) for i in range(3)]
    assert gcs.upload(items) == mav.MAV_MISSION_ACCEPTED
    assert gcs.command(mav.MAV_CMD_DO_SET_MODE, 1, AUTO).result == mav.MAV_RESULT_ACCEPTED
    gcs.send(mav.MAVLink_mission_clear_all_message(1, 1, 0))
    assert gcs.recv("MISSION_ACK").type == mav.MAV_MISSION_ACCEPTED
    assert gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_FAILED
    text = gcs.recv("STATUSTEXT", where=lambda m: m.text.startswith("PreArm"))
    assert text.text == "PreArm: No mission loaded in AUTO"


def test_udp_out_sends_telemetry_and_takes_commands() -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as gcs_udp:
        gcs_udp.bind(("127.0.0.1", 0))
        gcs_udp.settimeout(3.0)
        out = gcs_udp.getsockname()
        config = RoverConfig(port=0, out_udp=out)
        with running_rover(config, SimClock(speedup=SPEEDUP)):
            parser = mav.MAVLink(None, srcSystem=255, srcComponent=190)
            data, rover_addr = gcs_udp.recvfrom(65536)
            msgs = parser.parse_buffer(data) or []
            assert any(m.get_type() == "HEARTBEAT" for m in msgs)
            cmd = mav.MAVLink_command_long_message(
                1, 1, mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0, 0
            )
            gcs_udp.sendto(cmd.pack(parser), rover_addr)
            deadline = time.monotonic() + 3
            acks = []
            while not acks and time.monotonic() < deadline:
                data, _ = gcs_udp.recvfrom(65536)
                acks = [m for m in parser.parse_buffer(data) or [] if m.get_type() == "COMMAND_ACK"]
            assert acks
            assert acks[0].result == mav.MAV_RESULT_UNSUPPORTED


def test_a_stream_turned_off_costs_no_cpu(gcs: Client, rover: RoverSim) -> None:
    for msg_id in (
        mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
        mav.MAVLINK_MSG_ID_ATTITUDE,
        mav.MAVLINK_MSG_ID_VFR_HUD,
    ):
        assert gcs.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, -1).result == 0
    began_cpu = time.thread_time()
    began = time.process_time()
    time.sleep(1.0)
    # The rover's thread shares this process: with no busy loop it stays well under a core.
    used = time.process_time() - began - (time.thread_time() - began_cpu)
    assert used < 0.5


def test_do_reposition_drives_there_in_guided(gcs: Client, rover: RoverSim) -> None:
    gcs.wait_ready()
    assert gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_ACCEPTED
    lat, lon = grid_m_to_latlon(rover.georef, 10.0, 0.0)
    gcs.send(
        mav.MAVLink_command_int_message(
            1, 1, mav.MAV_FRAME_GLOBAL, mav.MAV_CMD_DO_REPOSITION, 0, 0, -1, 0, 0, 0,
            round(lat * 1e7), round(lon * 1e7), 0.0,
        )
    )  # fmt: skip
    ack = gcs.recv("COMMAND_ACK", where=lambda m: m.command == mav.MAV_CMD_DO_REPOSITION)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    assert gcs.recv("HEARTBEAT", where=lambda m: m.custom_mode == GUIDED) is not None
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline and abs(rover.rover.x_m - 10.0) > 0.6:
        time.sleep(0.05)
    assert abs(rover.rover.x_m - 10.0) <= 0.6
    # As COMMAND_LONG it is not taken, as on ArduPilot.
    assert gcs.command(mav.MAV_CMD_DO_REPOSITION, -1, 0, 0, 0, lat, lon).result == (
        mav.MAV_RESULT_UNSUPPORTED
    )
