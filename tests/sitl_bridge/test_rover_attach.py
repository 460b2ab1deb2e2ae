"""The SITL attach bridge, against the simulated rover standing in for ArduPilot Rover SITL
(it speaks the same MAVLink on the same port; nothing of ArduPilot is installed)."""

from __future__ import annotations

import queue
import socket
import threading
import time
from collections.abc import Iterator
from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mav

from logs import SimClock, ZenohOptions, decode, free_tcp_endpoint, key, open_session
from missions import grid_m_to_latlon
from planners import Georef
from sitl_bridge import (
    AttachError,
    Obstacles,
    RoverConfig,
    RoverSim,
    SitlAttach,
    running_rover,
)
from sitl_bridge._rover_process import run_attach
from sitl_bridge._sitl_attach import parse_connection
from tests.sitl_bridge.rover_client import Client

SPEEDUP = 10.0


@pytest.fixture
def vehicle() -> Iterator[RoverSim]:
    with running_rover(RoverConfig(port=0, arming_delay_s=0.3), SimClock(speedup=SPEEDUP)) as sim:
        yield sim


def wait_for(truths: queue.Queue[dict[str, Any]], pred: Any, timeout: float = 5.0) -> Any:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            t = truths.get(timeout=0.1)
        except queue.Empty:
            continue
        if pred(t):
            return t
    return None


def test_attach_follows_the_vehicle_and_its_pump(vehicle: RoverSim) -> None:
    truths: queue.Queue[dict[str, Any]] = queue.Queue()
    stop = threading.Event()
    attach = SitlAttach(
        f"tcp:127.0.0.1:{vehicle.port}",
        georef=vehicle.georef,
        obstacles=Obstacles(None),
        clock=SimClock(speedup=SPEEDUP),
        publish=truths.put,
    )
    thread = threading.Thread(target=attach.run, args=(stop,))
    thread.start()
    try:
        with Client(vehicle.port) as gcs:
            gcs.wait_ready()
            first = wait_for(truths, lambda t: True)
            assert first["sysid"] == 1
            assert first["pump_on"] is False
            gcs.command(mav.MAV_CMD_DO_SET_SERVO, 9, 1900)
            assert wait_for(truths, lambda t: t["pump_on"]) is not None
            gcs.command(mav.MAV_CMD_DO_SET_SERVO, 9, 1000)
            assert wait_for(truths, lambda t: not t["pump_on"]) is not None
            gcs.command(mav.MAV_CMD_DO_SET_RELAY, 0, 1)
            assert wait_for(truths, lambda t: t["pump_on"]) is not None
            # Drive it 30 m north in GUIDED; the bridge's truth follows.
            gcs.command(mav.MAV_CMD_DO_SET_MODE, 1, 15)
            gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
            lat, lon = grid_m_to_latlon(vehicle.georef, 0.0, 30.0)
            gcs.send(
                mav.MAVLink_set_position_target_global_int_message(
                    0, 1, 1, mav.MAV_FRAME_GLOBAL_INT, 0b0000_1111_1111_1000,
                    round(lat * 1e7), round(lon * 1e7), 0, 0, 0, 0, 0, 0, 0, 0, 0,
                )
            )  # fmt: skip
            moving = wait_for(truths, lambda t: t["speed_m_s"] > 1.0 and t["armed"])
            assert moving is not None
            assert moving["mode"] == "GUIDED"
            there = wait_for(truths, lambda t: t["y_m"] > 29.0, timeout=10)
            assert there is not None
            assert abs(there["x_m"]) < 0.5
            assert there["y_m"] == pytest.approx(vehicle.rover.y_m, abs=1.0)
    finally:
        stop.set()
        thread.join(timeout=5)
        attach.close()


def test_attach_publishes_on_zenoh(vehicle: RoverSim) -> None:
    endpoint = free_tcp_endpoint()
    stop = threading.Event()
    errors: list[BaseException] = []

    def bridge() -> None:
        try:
            run_attach(
                f"tcp:127.0.0.1:{vehicle.port}",
                grid=None,
                georef=vehicle.georef,
                clock=SimClock(speedup=SPEEDUP),
                zenoh=ZenohOptions(site="attachtest", listen=(endpoint,)),
                stop=stop,
            )
        except BaseException as exc:  # surfaced by the assertion below
            errors.append(exc)

    thread = threading.Thread(target=bridge)
    thread.start()
    truths: queue.Queue[dict[str, Any]] = queue.Queue()
    try:
        with open_session(ZenohOptions(site="attachtest", connect=(endpoint,))) as session:
            sub = session.declare_subscriber(
                key("attachtest", "sim/vehicles/1"),
                lambda s: truths.put(decode("sim/vehicles/1", s.payload.to_bytes())),
            )
            try:
                got = wait_for(truths, lambda t: t["sysid"] == 1, timeout=10)
            finally:
                sub.undeclare()
    finally:
        stop.set()
        thread.join(timeout=10)
    assert errors == []
    assert got is not None
    assert got["x_m"] == pytest.approx(0.0, abs=0.1)


def test_nobody_listening_is_an_attach_error() -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(AttachError, match=r"SITL vehicle at tcp:127\.0\.0\.1"):
        SitlAttach(
            f"tcp:127.0.0.1:{port}",
            georef=Georef(),
            obstacles=Obstacles(None),
            clock=SimClock(),
            publish=lambda t: None,
        )


def test_a_silent_vehicle_is_an_attach_error() -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with (
        SitlAttach(
            f"udp:127.0.0.1:{port}",
            georef=Georef(),
            obstacles=Obstacles(None),
            clock=SimClock(),
            publish=lambda t: None,
        ) as attach,
        pytest.raises(AttachError, match="silent"),
    ):
        attach.run(threading.Event(), silence_s=0.3)


@pytest.mark.parametrize("text", ["tcp:10.0.0.1:5760", "serial:/dev/ttyUSB0", "tcp:127.0.0.1:x"])
def test_bad_connection_strings(text: str) -> None:
    with pytest.raises(AttachError):
        parse_connection(text)
