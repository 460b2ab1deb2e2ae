"""MAVSDK, a MAVLink implementation that is not pymavlink, flies a mission on the rover."""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from typing import Any

import pytest

from logs import SimClock
from missions import grid_m_to_latlon
from sitl_bridge import RoverConfig, RoverSim, running_rover

mavsdk = pytest.importorskip("mavsdk")
from mavsdk.plugins.action import Action  # noqa: E402
from mavsdk.plugins.mission_raw import MissionItem, MissionRaw  # noqa: E402
from mavsdk.plugins.telemetry import FlightMode, Telemetry  # noqa: E402

SPEEDUP = 10.0
POINTS_M = [(0.0, 0.0), (0.0, 20.0), (20.0, 20.0), (20.0, 0.0)]


@pytest.fixture
def rover() -> Iterator[RoverSim]:
    with running_rover(RoverConfig(port=0, arming_delay_s=1.0), SimClock(speedup=SPEEDUP)) as sim:
        yield sim


@pytest.fixture
def system(rover: RoverSim) -> Iterator[Any]:
    config = mavsdk.Configuration.create_with_component_type(mavsdk.ComponentType.GROUND_STATION)
    sdk = mavsdk.Mavsdk(config)
    try:
        result = sdk.add_any_connection(f"tcpout://127.0.0.1:{rover.port}")
        assert result == mavsdk.ConnectionResult.SUCCESS
        found = sdk.first_autopilot(5.0)
        assert found is not None, "MAVSDK did not discover the rover"
        yield found
    finally:
        sdk.destroy()
        config.destroy()


def mission(rover: RoverSim) -> list[Any]:
    out = []
    for seq, (x, y) in enumerate(POINTS_M):
        lat, lon = grid_m_to_latlon(rover.georef, x, y)
        out.append(
            MissionItem(
                seq=seq,
                frame=6,  # MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
                command=16,  # MAV_CMD_NAV_WAYPOINT
                current=1 if seq == 0 else 0,
                autocontinue=1,
                param2=2.0,
                x=round(lat * 1e7),
                y=round(lon * 1e7),
                z=0.0,
                mission_type=0,
            )
        )
    return out


def test_mavsdk_uploads_downloads_arms_and_follows_the_mission(
    rover: RoverSim, system: Any
) -> None:
    assert system.get_system_id() == 1
    raw = MissionRaw(system)
    action = Action(system)
    telemetry = Telemetry(system)
    items = mission(rover)
    raw.upload_mission(items)
    back = raw.download_mission()
    assert [(i.seq, i.command) for i in back] == [(i.seq, i.command) for i in items]
    assert [(i.x, i.y, i.param2) for i in back[1:]] == [(i.x, i.y, i.param2) for i in items[1:]]

    # Arming is refused until the position estimate is ready; MAVSDK sees the refusal.
    deadline = time.monotonic() + 10
    while True:
        try:
            action.arm()
            break
        except mavsdk.MavsdkError:
            assert time.monotonic() < deadline, "the rover never armed"
            time.sleep(0.1)

    raw.start_mission()
    progress_seen = []
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline:
        progress = raw.mission_progress()
        progress_seen.append(progress.current)
        if progress.total > 0 and progress.current == progress.total:
            break
        time.sleep(0.05)
    assert progress.total == len(POINTS_M)
    assert progress.current == progress.total
    # Progress only goes forward, through every waypoint.
    assert progress_seen == sorted(progress_seen)
    assert {1, 2, 3, 4} <= set(progress_seen)
    assert telemetry.armed()
    assert telemetry.flight_mode() == FlightMode.MISSION
    # MAVSDK's own reading of the position: at the last waypoint.
    pos = telemetry.position()
    lat, lon = grid_m_to_latlon(rover.georef, *POINTS_M[-1])
    north_m = (pos.latitude_deg - lat) * 111_320.0
    east_m = (pos.longitude_deg - lon) * 111_320.0 * math.cos(math.radians(lat))
    assert math.hypot(north_m, east_m) < 3.0
