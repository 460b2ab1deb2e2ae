"""Fireline's mission client against an independent vehicle-side implementation: MAVSDK 4's
``mission_raw_server`` (C++), on TCP loopback; and MAVSDK's client (``--via mavsdk``) against
the simulated rover."""

from __future__ import annotations

import asyncio
import socket

from gcs.link import MavsdkMissionRaw, connect
from missions import Cmd, MissionItem, MissionType, to_item_int
from sitl_bridge import RoverConfig, running_rover


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port: int = probe.getsockname()[1]
        return port


def test_upload_to_mavsdk_mission_raw_server() -> None:
    from mavsdk import log_subscribe
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.mission_raw_server import MissionRawServerAsync

    log_subscribe(lambda *_: True)
    items = [
        MissionItem(command=Cmd.NAV_WAYPOINT, lat_deg=-35.36 + i * 1e-5, lon_deg=149.16)
        for i in range(40)
    ]

    async def main() -> None:
        port = _free_port()
        config = Configuration.create_with_component_type(ComponentType.AUTOPILOT)
        async with Mavsdk(config) as autopilot:
            await autopilot.add_any_connection(f"tcpin://127.0.0.1:{port}")
            server = MissionRawServerAsync(await autopilot.server_component())
            incoming: list[tuple[str, int]] = []

            async def listen() -> None:
                async for result, plan in server.subscribe_incoming_mission():
                    incoming.append((result.name, len(plan.mission_items)))

            listener = asyncio.create_task(listen())
            try:
                async with connect(f"tcp:127.0.0.1:{port}", timeout_s=10) as vehicle:
                    await vehicle.upload(items)  # MAVSDK's server acks, then serves the read-back
                    back = await vehicle.download()
                    assert [round(b.lat_deg, 7) for b in back] == [
                        round(i.lat_deg, 7) for i in items
                    ]
                async with asyncio.timeout(5):
                    while not incoming:
                        await asyncio.sleep(0.02)
                assert incoming == [("SUCCESS", 40)]
            finally:
                listener.cancel()
                server.destroy()

    asyncio.run(asyncio.wait_for(main(), 60))


def test_mavsdk_client_uploads_and_downloads_on_the_rover() -> None:
    wire = [
        to_item_int(
            MissionItem(command=Cmd.NAV_WAYPOINT, lat_deg=-35.3632 + i * 1e-5, lon_deg=149.1652), i
        )
        for i in range(12)
    ]

    async def main() -> None:
        with running_rover(RoverConfig(port=0)) as sim:
            async with MavsdkMissionRaw(f"tcp:127.0.0.1:{sim.port}") as client:
                await client.upload(wire, MissionType.MISSION)
                back = await client.download(MissionType.MISSION)
                assert [(b.x, b.y) for b in back[1:]] == [(w.x, w.y) for w in wire[1:]]

    asyncio.run(asyncio.wait_for(main(), 60))
