"""What ground control's link receives, fuzzed: a proxy between the real simulated rover and
``gcs.link`` splices random bytes and corrupted copies of real frames (bytes flipped, cut short)
into the vehicle's stream. The link keeps its vehicle, a mission still uploads exactly (read
back and compared), and commands are still acknowledged: nothing crashes, nothing hangs."""

from __future__ import annotations

import asyncio
import contextlib
import random

import pytest

from gcs.link import connect
from logs import SimClock
from missions import Cmd, MissionItem
from sitl_bridge import RoverConfig, running_rover

HOME = (-35.36, 149.16)


async def _pump(reader: asyncio.StreamReader, writer: asyncio.StreamWriter,
                rng: random.Random | None) -> None:  # fmt: skip
    with contextlib.suppress(ConnectionError, asyncio.CancelledError):
        while data := await reader.read(4096):
            if rng is not None:
                out = bytearray()
                if rng.random() < 0.5:
                    out += rng.randbytes(rng.randint(1, 64))  # line noise
                out += data
                if rng.random() < 0.5:
                    bad = bytearray(data)
                    for _ in range(rng.randint(1, 3)):
                        bad[rng.randrange(len(bad))] = rng.randrange(256)
                    out += bad[: rng.randint(1, len(bad))]  # a corrupted, maybe cut, copy
                data = bytes(out)
            writer.write(data)
            await writer.drain()
    writer.close()


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_the_link_survives_a_noisy_vehicle_stream(seed: int) -> None:
    rng = random.Random(seed)
    route = [MissionItem(command=Cmd.NAV_WAYPOINT, lat_deg=HOME[0], lon_deg=HOME[1])] + [
        MissionItem(command=Cmd.NAV_WAYPOINT, lat_deg=HOME[0] + 3e-5 * i, lon_deg=HOME[1])
        for i in range(1, 21)
    ]

    async def main() -> None:
        with running_rover(RoverConfig(port=0, arming_delay_s=0.5), SimClock(speedup=10.0)) as sim:
            tasks: set[asyncio.Task[None]] = set()

            async def on_client(r: asyncio.StreamReader, w: asyncio.StreamWriter) -> None:
                vr, vw = await asyncio.open_connection("127.0.0.1", sim.port)
                tasks.add(asyncio.create_task(_pump(r, vw, None)))
                tasks.add(asyncio.create_task(_pump(vr, w, rng)))

            server = await asyncio.start_server(on_client, "127.0.0.1", 0)
            port = server.sockets[0].getsockname()[1]
            try:
                async with connect(f"tcp:127.0.0.1:{port}") as vehicle:
                    await vehicle.upload(route)
                    back = await vehicle.download()
                    assert [round(b.lat_deg, 7) for b in back[1:]] == [
                        round(i.lat_deg, 7) for i in route[1:]
                    ]
                    await vehicle.set_mode("AUTO")
                    await vehicle.arm(deadline_s=20)
                    await vehicle.start_mission()
                    assert sim.rover.armed
                    assert vehicle.state.sysid == 1
            finally:
                server.close()
                for t in tasks:
                    t.cancel()
                await asyncio.gather(*tasks, return_exceptions=True)
                await server.wait_closed()

    asyncio.run(asyncio.wait_for(main(), 90))
