"""The link end to end against the simulated rover of sitl_bridge (the ArduPilot Rover SITL
stand-in): real MAVLink bytes over TCP on loopback, the rover's own impairment for loss."""

from __future__ import annotations

import asyncio
import time

import pytest

from gcs._errors import CommandError, MissionTransferError
from gcs.link import connect, respond_to_fire
from logs import SimClock
from missions import Cmd, Frame, MissionItem, MissionType, RelayPump
from sitl_bridge import Impairment, RoverConfig, running_rover

HOME = (-35.363261, 149.165230)


def route(n: int, step_deg: float = 1e-5) -> list[MissionItem]:
    """Item 0 is home (ArduPilot's convention), then ``n`` waypoints north of it."""
    home = MissionItem(
        command=Cmd.NAV_WAYPOINT, frame=Frame.GLOBAL, lat_deg=HOME[0], lon_deg=HOME[1]
    )
    return [home] + [
        MissionItem(command=Cmd.NAV_WAYPOINT, lat_deg=HOME[0] + (i + 1) * step_deg, lon_deg=HOME[1])
        for i in range(n)
    ]


def test_two_hundred_items_at_thirty_percent_loss_both_ways() -> None:
    config = RoverConfig(port=0, impairment=Impairment(drop=0.30, seed=11))

    async def main() -> float:
        with running_rover(config) as sim:
            async with connect(f"tcp:127.0.0.1:{sim.port}") as vehicle:
                items = route(199)
                began = time.perf_counter()
                await vehicle.upload(items)  # done on the ACK, then verified by reading back
                took = time.perf_counter() - began
                # Read back once more, independently of the upload's own verification.
                back = await vehicle.download()
                assert len(back) == 200
                assert [round(b.lat_deg, 7) for b in back[1:]] == [
                    round(i.lat_deg, 7) for i in items[1:]
                ]
                return took

    took = asyncio.run(asyncio.wait_for(main(), 120))
    assert took < 60


@pytest.mark.parametrize("kind", [MissionType.FENCE, MissionType.RALLY])
def test_fence_and_rally_round_trip(kind: MissionType) -> None:
    if kind is MissionType.FENCE:
        items = [
            MissionItem(
                command=Cmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                frame=Frame.GLOBAL,
                param1=4.0,
                lat_deg=HOME[0] + dy,
                lon_deg=HOME[1] + dx,
                mission_type=kind,
            )
            for dy, dx in ((-1e-3, -1e-3), (-1e-3, 1e-3), (1e-3, 1e-3), (1e-3, -1e-3))
        ]
    else:
        items = [
            MissionItem(
                command=Cmd.NAV_RALLY_POINT,
                lat_deg=HOME[0] + 1e-4,
                lon_deg=HOME[1],
                mission_type=kind,
            )
        ]

    async def main() -> None:
        with running_rover(RoverConfig(port=0)) as sim:
            async with connect(f"tcp:127.0.0.1:{sim.port}") as vehicle:
                await vehicle.upload(items, kind)
                back = await vehicle.download(kind)
                assert [(b.command, round(b.lat_deg, 7)) for b in back] == [
                    (i.command, round(i.lat_deg, 7)) for i in items
                ]
                await vehicle.clear(kind)
                assert await vehicle.download(kind) == []

    asyncio.run(asyncio.wait_for(main(), 60))


def test_the_rover_refuses_what_it_cannot_hold_by_name() -> None:
    async def main() -> None:
        with running_rover(RoverConfig(port=0)) as sim:
            async with connect(f"tcp:127.0.0.1:{sim.port}") as vehicle:
                with pytest.raises(MissionTransferError) as caught:
                    await vehicle.upload(route(700))
                assert caught.value.result == "NO_SPACE"
                bad = [*route(2), MissionItem(command=31000, lat_deg=HOME[0], lon_deg=HOME[1])]
                with pytest.raises(MissionTransferError) as caught:
                    await vehicle.upload(bad)
                assert caught.value.result == "UNSUPPORTED"
                with pytest.raises(CommandError) as refused:
                    await vehicle.start_mission()  # disarmed
                assert refused.value.result in ("FAILED", "DENIED", "TEMPORARILY_REJECTED")

    asyncio.run(asyncio.wait_for(main(), 60))


def test_the_fire_response_sequence_drives_to_the_end() -> None:
    config = RoverConfig(port=0, arming_delay_s=1.0)
    items = [
        *route(3, step_deg=2e-5),
        RelayPump(relay=0).item(True),
        MissionItem(
            command=Cmd.NAV_LOITER_TIME, param1=1.0, lat_deg=HOME[0] + 6e-5, lon_deg=HOME[1]
        ),
        RelayPump(relay=0).item(False),
    ]

    async def main() -> None:
        with running_rover(config, clock=SimClock(speedup=5.0)) as sim:
            async with connect(f"tcp:127.0.0.1:{sim.port}") as vehicle:
                progress: list[tuple[int, int]] = []
                report = await respond_to_fire(
                    vehicle,
                    items,
                    arm_deadline_s=20,
                    drive_timeout_s=60,
                    on_progress=lambda seq, last: progress.append((seq, last)),
                )
                assert report.completed
                assert report.returned
                assert report.reached[-1] == 5  # the loiter at the fire, the last driven item
                assert progress[-1] == (5, 5)
                assert vehicle.state.mode == "RTL"
                assert any(t.startswith("Reached waypoint") for t in report.statustexts)

    asyncio.run(asyncio.wait_for(main(), 90))
