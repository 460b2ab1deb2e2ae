"""The rover and the world over real Zenoh sessions on loopback: truth out, obstacles in."""

from __future__ import annotations

import json
import queue
import threading
import time
from collections.abc import Iterator
from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mav

from logs import SimClock, ZenohOptions, decode, free_tcp_endpoint, key, open_session
from missions import cell_to_latlon
from planners import Georef, Grid
from sitl_bridge import RoverConfig, RoverSim
from sitl_bridge._rover_process import run_rover
from tests.sitl_bridge.rover_client import Client

GEO = Georef(origin_lat_deg=-35.3632, origin_lon_deg=149.1652, cell_size_m=5.0)
SITE = "rovertest"


@pytest.fixture
def world() -> Iterator[tuple[RoverSim, Any, queue.Queue[dict[str, Any]]]]:
    endpoint = free_tcp_endpoint()
    grid = Grid.from_ascii("\n".join(["." * 8] * 8), georef=GEO)
    lat, lon = cell_to_latlon(GEO, (1, 1))
    config = RoverConfig(
        port=0, grid=grid, home_lat_deg=lat, home_lon_deg=lon, home_heading_deg=0.0,
        arming_delay_s=0.2,
    )  # fmt: skip
    stop = threading.Event()
    ready: queue.Queue[RoverSim] = queue.Queue()
    thread = threading.Thread(
        target=run_rover,
        args=(config, SimClock(speedup=10.0)),
        kwargs={
            "zenoh": ZenohOptions(site=SITE, listen=(endpoint,)),
            "stop": stop,
            "on_ready": ready.put,
        },
    )
    thread.start()
    truths: queue.Queue[dict[str, Any]] = queue.Queue()
    try:
        sim = ready.get(timeout=10)
        with open_session(ZenohOptions(site=SITE, connect=(endpoint,))) as session:

            def on_truth(sample: Any) -> None:
                truths.put(decode("sim/vehicles/1", sample.payload.to_bytes()))

            sub = session.declare_subscriber(key(SITE, "sim/vehicles/1"), on_truth)
            try:
                yield sim, session, truths
            finally:
                sub.undeclare()
    finally:
        stop.set()
        thread.join(timeout=10)
    assert not thread.is_alive()


def next_truth(truths: queue.Queue[dict[str, Any]], pred: Any, timeout: float = 5.0) -> Any:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            t = truths.get(timeout=0.1)
        except queue.Empty:
            continue
        if pred(t):
            return t
    return None


def test_ground_truth_is_published_and_follows_the_pump(world: Any) -> None:
    sim, _, truths = world
    first = next_truth(truths, lambda t: True)
    assert first is not None
    assert first["sysid"] == 1
    assert first["pump_on"] is False
    # Cell (1, 1) of 5 m cells: its centre is 7.5 m east and north of the corner.
    assert first["x_m"] == pytest.approx(7.5, abs=0.01)
    assert first["y_m"] == pytest.approx(7.5, abs=0.01)
    with Client(sim.port) as gcs:
        assert gcs.command(mav.MAV_CMD_DO_SET_SERVO, 9, 1900).result == mav.MAV_RESULT_ACCEPTED
        assert next_truth(truths, lambda t: t["pump_on"]) is not None
        gcs.command(mav.MAV_CMD_DO_SET_SERVO, 9, 1100)
        assert next_truth(truths, lambda t: not t["pump_on"]) is not None
        gcs.command(mav.MAV_CMD_DO_SET_RELAY, 0, 1)
        assert next_truth(truths, lambda t: t["pump_on"]) is not None


def test_an_obstacle_from_sim_world_stops_the_rover(world: Any) -> None:
    sim, session, truths = world
    world_msg = {
        "version": 1, "stamp_ns": time.time_ns(), "sim_s": 0.0, "width": 8, "height": 8,
        "burning": [], "blocked_added": [[1, 4]],
    }  # fmt: skip
    session.put(key(SITE, "sim/world"), json.dumps(world_msg).encode())
    # A malformed world message is ignored, not fatal.
    session.put(key(SITE, "sim/world"), b"{not json")
    with Client(sim.port) as gcs:
        gcs.wait_ready()
        assert gcs.command(mav.MAV_CMD_DO_SET_MODE, 1, 15).result == mav.MAV_RESULT_ACCEPTED
        assert gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_ACCEPTED
        lat, lon = cell_to_latlon(GEO, (1, 7))
        gcs.send(
            mav.MAVLink_set_position_target_global_int_message(
                0, 1, 1, mav.MAV_FRAME_GLOBAL_INT, 0b0000_1111_1111_1000,
                round(lat * 1e7), round(lon * 1e7), 0, 0, 0, 0, 0, 0, 0, 0, 0,
            )
        )  # fmt: skip
        text = gcs.recv("STATUSTEXT", where=lambda m: "Obstacle" in m.text, timeout=10)
        assert text is not None
        assert text.text == "Obstacle ahead at cell 1,4: stopped"
    stopped = next_truth(truths, lambda t: t["blocked"] and t["speed_m_s"] == 0.0)
    assert stopped is not None
    assert 17.0 < stopped["y_m"] < 20.0
