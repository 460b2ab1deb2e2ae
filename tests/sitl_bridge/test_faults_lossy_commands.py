"""Lossy, duplicating, reordering, 200 ms links: a mission still uploads exactly (read back and
compared), commands are retried until acknowledged, and a command that arrives twice (a retry
after a lost ACK, or the radio duplicating a frame) is acknowledged again but not applied again:
a rover already on its way is not sent back to its first waypoint."""

from __future__ import annotations

import asyncio
import time
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mav

from gcs.link import connect
from logs import SimClock
from missions import Cmd, MissionItem
from sitl_bridge import Impairment, RoverConfig, running_rover
from tests.sitl_bridge.rover_client import Client, waypoint

HOME = (-35.36, 149.16)


def _current(gcs: Client, *, timeout: float = 3.0) -> int:
    msg = gcs.recv("MISSION_CURRENT", timeout=timeout)
    assert msg is not None
    return int(msg.seq)


def _ack(gcs: Client, command: int) -> Any:
    msg = gcs.recv("COMMAND_ACK", timeout=3.0, where=lambda m: m.command == command)
    assert msg is not None, f"no COMMAND_ACK for {command}"
    return msg


def test_a_repeated_mission_start_does_not_restart_the_mission() -> None:
    config = RoverConfig(port=0, arming_delay_s=0.5)
    items = [waypoint(0, *HOME)] + [
        waypoint(i, HOME[0] + 8e-5 * i, HOME[1]) for i in range(1, 7)
    ]  # about 9 m apart
    with running_rover(config, SimClock(speedup=20.0)) as sim, Client(sim.port) as gcs:
        gcs.wait_ready()
        assert gcs.upload(items) == mav.MAV_MISSION_ACCEPTED
        assert _ack_of(gcs, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1.0).result == 0
        start = mav.MAVLink_command_long_message(
            1, 1, mav.MAV_CMD_MISSION_START, 0, 0, 0, 0, 0, 0, 0, 0
        )
        gcs.send(start)
        assert _ack(gcs, mav.MAV_CMD_MISSION_START).result == 0
        deadline = time.monotonic() + 20
        while _current(gcs) < 3:
            assert time.monotonic() < deadline, "the rover never got to waypoint 3"
        # The ACK was "lost": the ground station retries with confirmation 1.
        retry = mav.MAVLink_command_long_message(
            1, 1, mav.MAV_CMD_MISSION_START, 1, 0, 0, 0, 0, 0, 0, 0
        )
        gcs.send(retry)
        assert _ack(gcs, mav.MAV_CMD_MISSION_START).result == 0
        # The radio delivers the first frame again, byte for byte.
        gcs.sock.sendall(bytes(start.get_msgbuf()))
        assert _ack(gcs, mav.MAV_CMD_MISSION_START).result == 0
        seen = [_current(gcs) for _ in range(8)]
        assert min(seen) >= 3, f"the repeat sent the rover back: {seen}"
        assert sim.rover.current_seq >= 3
        # A new start (confirmation 0, a new frame) is a new command, and is applied.
        gcs.send(
            mav.MAVLink_command_long_message(
                1, 1, mav.MAV_CMD_MISSION_START, 0, 0, 0, 0, 0, 0, 0, 0
            )
        )
        assert _ack(gcs, mav.MAV_CMD_MISSION_START).result == 0
        assert sim.rover.current_seq <= 2


def _ack_of(gcs: Client, command: int, *params: float) -> Any:
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        ack = gcs.command(command, *params)
        if ack is not None and ack.result == 0:
            return ack
        time.sleep(0.1)
    raise AssertionError(f"command {command} never accepted")


def test_the_link_uploads_and_commands_exactly_through_a_bad_radio() -> None:
    # 30 % loss, 30 % duplicated, 30 % reordered, 200 ms each way: a poor radio.
    bad = Impairment(drop=0.3, duplicate=0.3, reorder=0.3, latency_s=0.2, seed=5)
    config = RoverConfig(port=0, arming_delay_s=0.5, impairment=bad)
    route = [MissionItem(command=Cmd.NAV_WAYPOINT, lat_deg=HOME[0], lon_deg=HOME[1])] + [
        MissionItem(
            command=Cmd.NAV_WAYPOINT, lat_deg=HOME[0] + 5e-5 * i, lon_deg=HOME[1] + 1e-5 * i
        )
        for i in range(1, 6)
    ]

    async def main() -> None:
        with running_rover(config, SimClock(speedup=5.0)) as sim:
            async with connect(f"tcp:127.0.0.1:{sim.port}") as vehicle:
                await vehicle.upload(route)
                back = await vehicle.download()
                assert [(round(b.lat_deg, 7), round(b.lon_deg, 7)) for b in back[1:]] == [
                    (round(i.lat_deg, 7), round(i.lon_deg, 7)) for i in route[1:]
                ]
                # And what the rover itself holds (no item twice, none shifted).
                assert [it.x for it in sim.rover.mission[1:]] == [
                    round(i.lat_deg * 1e7) for i in route[1:]
                ]
                await vehicle.set_mode("AUTO")
                await vehicle.arm(deadline_s=20)
                await vehicle.start_mission()
                assert sim.rover.armed and sim.rover.mode.name == "AUTO"
                # Retries and duplicates of every command above reached the rover; none sent
                # it back: the mission index only moves forward.
                seen = []
                end = time.monotonic() + 6
                while time.monotonic() < end:
                    seen.append(sim.rover.current_seq)
                    await asyncio.sleep(0.05)
                assert seen == sorted(seen), seen
                assert seen[0] >= 1

    asyncio.run(asyncio.wait_for(main(), 90))
