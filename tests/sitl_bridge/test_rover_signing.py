"""MAVLink 2 signing on the simulated rover: forged, wrongly signed and replayed frames from a
third socket change nothing; the ground station holding the key is obeyed."""

from __future__ import annotations

import socket
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mav

from logs import SimClock, enable_signing, generate_key_file, read_key_file
from missions import MissionType
from sitl_bridge import RoverConfig, RoverConfigError, RoverSim, running_rover
from sitl_bridge._rover import Mode
from tests.sitl_bridge.rover_client import Client, waypoint

SPEEDUP = 10.0
HOME_LAT, HOME_LON = -35.363261, 149.165230


@pytest.fixture
def key(tmp_path: Path) -> bytes:
    return read_key_file(generate_key_file(tmp_path / "fleet.key"))


@pytest.fixture
def rover(key: bytes) -> Iterator[RoverSim]:
    config = RoverConfig(port=0, arming_delay_s=0.2, signing_key=key)
    with running_rover(config, SimClock(speedup=SPEEDUP)) as sim:
        yield sim


@pytest.fixture
def gcs(rover: RoverSim, key: bytes) -> Iterator[Client]:
    with Client(rover.port) as client:
        enable_signing(client.mav, key)
        client.wait_ready()
        yield client


class Raw:
    """A third socket on the rover's port that writes whatever bytes it is given."""

    def __init__(self, port: int, *, key: bytes | None = None) -> None:
        self.sock = socket.create_connection(("127.0.0.1", port), timeout=2)
        self.mav = mav.MAVLink(None, srcSystem=255, srcComponent=190)
        if key is not None:
            enable_signing(self.mav, key)

    def frame(self, msg: Any) -> bytes:
        return bytes(msg.pack(self.mav))

    def send(self, *msgs: Any) -> None:
        for msg in msgs:
            self.sock.sendall(self.frame(msg))

    def close(self) -> None:
        self.sock.close()


def attacks() -> list[Any]:
    """Everything an attacker would like the rover to do: arm, drive, replace the mission."""
    items = [waypoint(s, HOME_LAT + s * 1e-4, HOME_LON) for s in range(3)]
    return [
        mav.MAVLink_command_long_message(
            1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 21196, 0, 0, 0, 0, 0
        ),
        mav.MAVLink_set_mode_message(1, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, Mode.GUIDED),
        mav.MAVLink_command_long_message(
            1, 1, mav.MAV_CMD_DO_SET_MODE, 0, 1, Mode.AUTO, 0, 0, 0, 0, 0
        ),
        mav.MAVLink_mission_clear_all_message(1, 1, 0),
        mav.MAVLink_mission_count_message(1, 1, len(items), 0),
        *items,
    ]


def settle(client: Client) -> None:
    """Let the rover's loop run over everything sent so far (a round trip on the real link)."""
    client.send(mav.MAVLink_command_long_message(1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0,
                                                 mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION,
                                                 0, 0, 0, 0, 0, 0))  # fmt: skip
    assert client.recv("AUTOPILOT_VERSION", timeout=3) is not None


def wait_for(done: Any, timeout_s: float = 3.0) -> None:
    """Until ``done()``: frames from another socket reach the rover's loop in their own time."""
    deadline = time.monotonic() + timeout_s
    while not done() and time.monotonic() < deadline:
        time.sleep(0.02)


def mission_lats(sim: RoverSim) -> list[int]:
    return [item.x for item in sim.missions.items(MissionType.MISSION)]


def test_the_key_holder_uploads_arms_and_drives(rover: RoverSim, gcs: Client) -> None:
    items = [waypoint(s, HOME_LAT + s * 1e-4, HOME_LON) for s in range(3)]
    assert gcs.upload(items) == mav.MAV_MISSION_ACCEPTED
    assert gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_ACCEPTED
    assert rover.rover.armed
    assert len(mission_lats(rover)) == 3
    # Telemetry is signed too: the client's parser has a key and accepts nothing unsigned.
    assert gcs.recv("HEARTBEAT", timeout=2) is not None
    assert gcs.mav.signing.goodsig_count > 0
    assert rover.frames_refused == {}


def test_unsigned_and_wrongly_signed_frames_change_nothing(
    rover: RoverSim, gcs: Client, key: bytes
) -> None:
    items = [waypoint(s, HOME_LAT - s * 1e-4, HOME_LON) for s in range(2)]
    assert gcs.upload(items) == mav.MAV_MISSION_ACCEPTED
    before = mission_lats(rover)
    wrong = bytes(b ^ 0xFF for b in key)
    unsigned, forger = Raw(rover.port), Raw(rover.port, key=wrong)
    # The forger also pushes its timestamp far ahead: with pymavlink's own check this would
    # lock the real ground station out as a "replay" of the future.
    forger.mav.signing.timestamp += 10**12
    try:
        for attacker in (unsigned, forger):
            attacker.send(*attacks())
        n = len(attacks())
        refused = rover.frames_refused
        wait_for(lambda: refused.get("unsigned", 0) >= n and refused.get("bad signature", 0) >= n)
        settle(gcs)
        assert not rover.rover.armed
        assert rover.rover.mode == Mode.HOLD
        assert mission_lats(rover) == before
        assert refused["unsigned"] >= n
        assert refused["bad signature"] >= n
        # The key holder is still obeyed after the flood.
        assert gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mav.MAV_RESULT_ACCEPTED
    finally:
        unsigned.close()
        forger.close()


def test_replayed_signed_frames_are_refused(rover: RoverSim, gcs: Client) -> None:
    arm = mav.MAVLink_command_long_message(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1,
                                           0, 0, 0, 0, 0, 0)  # fmt: skip
    guided = mav.MAVLink_set_mode_message(1, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, Mode.GUIDED)
    clear = mav.MAVLink_mission_clear_all_message(1, 1, 0)
    # The genuine station sends each, and an eavesdropper keeps the signed bytes.
    captured = []
    for msg in (arm, guided, clear):
        frame = bytes(msg.pack(gcs.mav))
        captured.append(frame)
        gcs.sock.sendall(frame)
    assert gcs.recv("COMMAND_ACK", where=lambda m: m.command == mav.MAV_CMD_COMPONENT_ARM_DISARM)
    settle(gcs)
    assert rover.rover.armed and rover.rover.mode == Mode.GUIDED
    # Then the station disarms, holds and uploads a mission.
    items = [waypoint(s, HOME_LAT + s * 2e-4, HOME_LON) for s in range(3)]
    assert gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 0).result == mav.MAV_RESULT_ACCEPTED
    gcs.send(mav.MAVLink_set_mode_message(1, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, Mode.HOLD))
    assert gcs.upload(items) == mav.MAV_MISSION_ACCEPTED
    settle(gcs)
    mission = mission_lats(rover)
    # The captured frames, replayed on the station's own connection and on a new one.
    replayer = Raw(rover.port)
    try:
        for frame in captured:
            gcs.sock.sendall(frame)
            replayer.sock.sendall(frame)
        wait_for(lambda: rover.frames_refused.get("replayed", 0) >= 2 * len(captured))
        settle(gcs)
    finally:
        replayer.close()
    assert not rover.rover.armed
    assert rover.rover.mode == Mode.HOLD
    assert mission_lats(rover) == mission
    assert rover.frames_refused["replayed"] == 2 * len(captured)


def test_a_stale_frame_on_a_new_stream_is_refused(rover: RoverSim, key: bytes) -> None:
    stale = Raw(rover.port, key=key)
    stale.mav.srcSystem = 250  # a stream the rover has never seen, signed two minutes ago
    stale.mav.signing.timestamp -= 120 * 100_000
    try:
        stale.send(mav.MAVLink_command_long_message(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                                    1, 21196, 0, 0, 0, 0, 0))  # fmt: skip
        wait_for(lambda: "replayed" in rover.frames_refused)
    finally:
        stale.close()
    assert rover.frames_refused == {"replayed": 1}
    assert not rover.rover.armed


def test_a_signing_key_must_be_32_bytes() -> None:
    with pytest.raises(RoverConfigError, match="32 bytes"):
        RoverConfig(port=0, signing_key=b"short")


def test_the_key_never_shows_in_the_config_repr(key: bytes) -> None:
    text = repr(RoverConfig(port=0, signing_key=key))
    assert key.hex() not in text and key.hex().upper() not in text
    assert repr(key) not in text
