"""Telemetry over a real TCP socket: every frame mirrored, state changes coalesced per burst,
events in the order the vehicle sent them."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as m

from gcs._vehicle import ItemReached, StateChanged, VehicleEvent
from gcs.link import MavlinkLink, MavlinkVehicle
from gcs.link._vehicle_link import DECODED_MESSAGES

LAT0 = -353632610


class Rover:
    """A TCP server on loopback that sends what the test writes, as vehicle 1."""

    def __init__(self) -> None:
        self.mav = m.MAVLink(None, 1, 1)
        self.writer: asyncio.StreamWriter | None = None
        self.connected = asyncio.Event()
        self.hung_up = asyncio.Event()

    def pack(self, msg: Any) -> bytes:
        frame = bytes(msg.pack(self.mav))
        self.mav.seq = (self.mav.seq + 1) % 256
        return frame

    def heartbeat(self) -> bytes:
        return self.pack(m.MAVLink_heartbeat_message(10, 3, 129, 10, 4, 3))

    def position(self, i: int) -> bytes:
        return self.pack(
            m.MAVLink_global_position_int_message(i, LAT0 + i, 1491652300, 0, 0, 100, 0, 0, 900)
        )

    def write(self, frames: list[bytes]) -> None:
        assert self.writer is not None
        self.writer.write(b"".join(frames))  # one write: one burst for the reader


@asynccontextmanager
async def vehicle_on_tcp(
    on_frame: Callable[[str, int, bytes], None] | None = None,
) -> AsyncIterator[tuple[Rover, MavlinkVehicle]]:
    rover = Rover()

    async def client(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        rover.writer = writer
        rover.connected.set()
        try:
            while await reader.read(4096):
                pass
        finally:
            writer.close()
            await writer.wait_closed()
            rover.hung_up.set()

    server = await asyncio.start_server(client, "127.0.0.1", 0)
    port = server.sockets[0].getsockname()[1]
    try:
        async with (
            MavlinkLink(f"tcp:127.0.0.1:{port}", decode=DECODED_MESSAGES) as link,
            MavlinkVehicle(link, on_frame=on_frame) as vehicle,
        ):
            await asyncio.wait_for(rover.connected.wait(), 5)
            rover.write([rover.heartbeat()])
            await vehicle.wait_heartbeat(5)
            yield rover, vehicle
        await asyncio.wait_for(rover.hung_up.wait(), 5)
    finally:
        server.close()
        await server.wait_closed()


async def _until(check: Callable[[], bool]) -> None:
    async with asyncio.timeout(5):
        while not check():
            await asyncio.sleep(0.01)


def test_every_frame_reaches_the_mirror_decoded_or_not() -> None:
    async def main() -> None:
        rx: list[bytes] = []

        def on_frame(direction: str, sysid: int, frame: bytes) -> None:
            if direction == "rx":
                assert sysid == 1
                rx.append(frame)

        async with vehicle_on_tcp(on_frame) as (rover, vehicle):
            sent = []
            for i in range(50):
                sent += [
                    rover.position(i),
                    rover.pack(m.MAVLink_attitude_message(i, 0.1, 0.2, 0.3, 0, 0, 0)),
                    rover.pack(m.MAVLink_vfr_hud_message(1.0, 1.0, 90, 30, 584.0, 0.0)),
                ]
            rover.write(sent)
            await _until(lambda: len(rx) >= len(sent) + 1)
            assert rx[1:] == sent  # after the first HEARTBEAT, byte for byte
            assert vehicle.state.lat_deg == (LAT0 + 49) / 1e7

    asyncio.run(main())


def _collecting(vehicle: MavlinkVehicle) -> tuple[list[VehicleEvent], asyncio.Task[None]]:
    """The vehicle's events as they come, into a list, by a task the caller cancels."""
    events = vehicle.events()
    seen: list[VehicleEvent] = []

    async def collect() -> None:
        async for event in events:
            seen.append(event)

    return seen, asyncio.create_task(collect())


def test_a_burst_of_positions_is_one_state_change_with_the_last() -> None:
    async def main() -> None:
        async with vehicle_on_tcp() as (rover, vehicle):
            seen, task = _collecting(vehicle)
            rover.write([rover.position(i) for i in range(1, 21)])
            await _until(lambda: vehicle.state.lat_deg == (LAT0 + 20) / 1e7)
            await asyncio.sleep(0.1)
            task.cancel()
            changes = [e for e in seen if isinstance(e, StateChanged)]
            # Twenty positions, read in one or a few socket reads: far fewer announcements,
            # the last one with the last position.
            assert 1 <= len(changes) <= 5
            assert changes[-1].state.lat_deg == (LAT0 + 20) / 1e7
            assert changes[-1].state.speed_m_s == 1.0

    asyncio.run(main())


def test_events_keep_the_order_the_vehicle_sent_them_in() -> None:
    async def main() -> None:
        async with vehicle_on_tcp() as (rover, vehicle):
            seen, task = _collecting(vehicle)
            rover.write(
                [
                    rover.position(1),
                    rover.pack(m.MAVLink_mission_item_reached_message(3)),
                    rover.position(2),
                ]
            )
            await _until(lambda: len(seen) >= 3)
            await asyncio.sleep(0.05)
            task.cancel()
            assert isinstance(seen[0], StateChanged)
            assert seen[0].state.lat_deg == (LAT0 + 1) / 1e7
            assert seen[1] == ItemReached(sysid=1, seq=3)
            assert isinstance(seen[2], StateChanged)
            assert seen[2].state.lat_deg == (LAT0 + 2) / 1e7
            assert len(seen) == 3

    asyncio.run(main())
