"""MavlinkVehicle against a simulated ArduPilot-like vehicle: over real TCP sockets on loopback,
and over the in-memory FakeLink where a test needs to make the vehicle misbehave."""

from __future__ import annotations

import asyncio
import importlib.util
import sys
from collections.abc import AsyncIterator
from pathlib import Path

import pytest

from gcs._errors import CommandError, LinkError, MissionTransferError
from gcs._vehicle import ItemReached, StateChanged, StatusText
from gcs.link import FakeLink, MavlinkVehicle, connect, respond_to_fire
from missions import Cmd, MissionItem, MissionType, ServoPump


def _load_sim() -> object:
    path = Path(__file__).with_name("_link_vehicle.py")
    spec = importlib.util.spec_from_file_location("_link_vehicle", path)
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["_link_vehicle"] = module
    spec.loader.exec_module(module)
    return module


sim_mod = _load_sim()
SimVehicle = sim_mod.SimVehicle  # type: ignore[attr-defined]
on_tcp = sim_mod.on_tcp  # type: ignore[attr-defined]
on_fake_link = sim_mod.on_fake_link  # type: ignore[attr-defined]


def waypoints(n: int, kind: MissionType = MissionType.MISSION) -> list[MissionItem]:
    command = {
        MissionType.MISSION: Cmd.NAV_WAYPOINT,
        MissionType.FENCE: Cmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION,
        MissionType.RALLY: Cmd.NAV_RALLY_POINT,
    }[kind]
    return [
        MissionItem(
            command=command,
            lat_deg=-35.3632621 + i * 1e-5,
            lon_deg=149.1652374 - i * 1e-5,
            alt_m=float(i % 7),
            param1=4.0 if kind is MissionType.FENCE else 0.0,
            mission_type=kind,
        )
        for i in range(n)
    ]


async def _fake(sim: object, **vehicle_kw: object) -> AsyncIterator[MavlinkVehicle]:
    ground, end = FakeLink.pair()
    async with on_fake_link(sim, end), MavlinkVehicle(ground, **vehicle_kw) as vehicle:  # type: ignore[arg-type]
        await vehicle.wait_heartbeat(5.0)
        yield vehicle


def run(coro: object) -> object:
    return asyncio.run(asyncio.wait_for(coro, 60))  # type: ignore[arg-type]


# -- over TCP ----------------------------------------------------------------------------------


@pytest.mark.parametrize("kind", list(MissionType))
def test_upload_verify_download_clear_over_tcp(kind: MissionType) -> None:
    async def main() -> None:
        sim = SimVehicle()
        async with on_tcp(sim) as port, connect(f"tcp:127.0.0.1:{port}") as vehicle:
            items = waypoints(12, kind)
            await vehicle.upload(items, kind)
            assert len(sim.stores[kind]) == 12
            assert all(m.get_type() == "MISSION_ITEM_INT" for m in sim.stores[kind])
            back = await vehicle.download(kind)
            assert [(b.lat_deg, b.lon_deg, b.command) for b in back] == [
                (round(i.lat_deg, 7), round(i.lon_deg, 7), i.command) for i in items
            ]
            await vehicle.clear(kind)
            assert sim.stores[kind] == []
            assert await vehicle.download(kind) == []

    run(main())


def test_tracking_mode_armed_position_battery_and_commands_over_tcp() -> None:
    async def main() -> None:
        sim = SimVehicle(drive=True)
        async with on_tcp(sim) as port, connect(f"tcp:127.0.0.1:{port}") as vehicle:
            state = vehicle.state
            assert state.sysid == 1
            assert state.link == "ok"
            assert state.mode == "MANUAL"
            assert state.lat_deg == pytest.approx(-35.3632621)
            assert state.lon_deg == pytest.approx(149.1652374)
            assert state.battery_pct == 87.0
            assert state.heading_deg == 90.0
            await vehicle.upload(waypoints(4))
            assert vehicle.state.mission_total == 4
            events = vehicle.events()
            await vehicle.set_mode("AUTO")
            assert vehicle.state.mode == "AUTO"
            await vehicle.arm(deadline_s=5)
            assert sim.armed
            await vehicle.start_mission()
            reached = []
            async with asyncio.timeout(5):
                async for event in events:
                    if isinstance(event, ItemReached):
                        reached.append(event.seq)
                        if event.seq == 3:
                            break
            await events.aclose()
            assert reached == [1, 2, 3]
            assert vehicle.state.mission_seq == 3
            await vehicle.set_pump(True)
            assert sim.relay == {0: 1}
            await vehicle.set_pump(False)
            assert sim.relay == {0: 0}
            await vehicle.return_to_launch()
            assert sim.mode == 11
            assert vehicle.state.mode == "RTL"
            await vehicle.disarm()
            assert not sim.armed
            await vehicle.set_current(2)
            assert sim.current == 2

    run(main())


def test_no_vehicle_is_a_link_error() -> None:
    async def main() -> None:
        async def mute(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
            await reader.read()  # accepts the connection, never speaks
            writer.close()
            await writer.wait_closed()

        server = await asyncio.start_server(mute, "127.0.0.1", 0)
        port = server.sockets[0].getsockname()[1]
        try:
            with pytest.raises(LinkError, match="no vehicle HEARTBEAT"):
                async with connect(f"tcp:127.0.0.1:{port}", timeout_s=0.5):
                    pass
        finally:
            server.close()
            await server.wait_closed()
            await asyncio.sleep(0.05)  # let the handler see the EOF and close its end

    run(main())


def test_refused_connection_is_a_link_error() -> None:
    async def main() -> None:
        server = await asyncio.start_server(lambda r, w: None, "127.0.0.1", 0)
        port = server.sockets[0].getsockname()[1]
        server.close()
        await server.wait_closed()
        with pytest.raises(LinkError, match=f"tcp:127.0.0.1:{port}"):
            async with connect(f"tcp:127.0.0.1:{port}", timeout_s=0.5):
                pass

    run(main())


# -- misbehaving vehicles (FakeLink) -----------------------------------------------------------


def test_no_space_is_reported_by_name() -> None:
    async def main() -> None:
        gen = _fake(SimVehicle(capacity=10))
        vehicle = await anext(gen)
        try:
            with pytest.raises(MissionTransferError) as caught:
                await vehicle.upload(waypoints(11))
            assert caught.value.result == "NO_SPACE"
            assert caught.value.operation == "upload"
        finally:
            await gen.aclose()

    run(main())


def test_a_read_back_that_differs_fails_the_verification() -> None:
    async def main() -> None:
        sim = SimVehicle()
        original = sim._on_mission_item_int

        def corrupting(msg: object) -> None:
            if getattr(msg, "seq", None) == 2:
                msg.x += 10  # type: ignore[attr-defined]
            original(msg)

        sim._on_mission_item_int = corrupting
        gen = _fake(sim)
        vehicle = await anext(gen)
        try:
            with pytest.raises(MissionTransferError) as caught:
                await vehicle.upload(waypoints(4))
            assert caught.value.result == "MISMATCH"
            assert caught.value.operation == "verify"
            assert "item 2: x" in caught.value.detail
        finally:
            await gen.aclose()

    run(main())


def test_a_lost_last_ack_is_recovered_by_resending_the_last_item() -> None:
    async def main() -> None:
        sim = SimVehicle()
        send = sim.send
        dropped = []

        def drop_first_final_ack(msg: object) -> None:
            if msg.get_type() == "MISSION_ACK" and msg.type == 0 and not dropped:  # type: ignore[attr-defined]
                dropped.append(msg)
                return
            send(msg)

        sim.send = drop_first_final_ack
        gen = _fake(sim)
        vehicle = await anext(gen)
        try:
            await vehicle.upload(waypoints(3))
            assert dropped
        finally:
            await gen.aclose()

    run(main())


def test_arming_is_retried_while_the_position_estimate_is_not_ready() -> None:
    async def main() -> None:
        sim = SimVehicle(arm_refusal_s=1.5)
        gen = _fake(sim)
        vehicle = await anext(gen)
        try:
            texts = []
            events = vehicle.events()

            async def collect() -> None:
                async for event in events:
                    if isinstance(event, StatusText):
                        texts.append(event.text)

            collector = asyncio.create_task(collect())
            await vehicle.arm(deadline_s=10)
            collector.cancel()
            assert sim.armed
            assert "PreArm: Need Position Estimate" in texts
        finally:
            await gen.aclose()

    run(main())


def test_arming_gives_up_at_its_deadline_with_the_reason() -> None:
    async def main() -> None:
        gen = _fake(SimVehicle(arm_refusal_s=100))
        vehicle = await anext(gen)
        try:
            with pytest.raises(CommandError) as caught:
                await vehicle.arm(deadline_s=1.2)
            assert caught.value.result == "FAILED"
            assert "Need Position Estimate" in caught.value.detail
        finally:
            await gen.aclose()

    run(main())


def test_refused_commands_name_the_result() -> None:
    async def main() -> None:
        gen = _fake(SimVehicle())
        vehicle = await anext(gen)
        try:
            with pytest.raises(CommandError) as caught:
                await vehicle.start_mission()  # no mission, not armed
            assert caught.value.result == "FAILED"
            assert caught.value.command == "mission start"
            with pytest.raises(CommandError) as caught:
                await vehicle.set_mode("ACRO")  # the simulated vehicle refuses it
            assert caught.value.result == "FAILED"
            with pytest.raises(CommandError) as caught:
                await vehicle.set_mode("WARP")
            assert caught.value.result == "UNKNOWN_MODE"
        finally:
            await gen.aclose()

    run(main())


def test_servo_pump() -> None:
    async def main() -> None:
        gen = _fake(SimVehicle(), pump=ServoPump(servo=9))
        vehicle = await anext(gen)
        try:
            with pytest.raises(CommandError) as caught:
                await vehicle.set_pump(True)  # the simulated vehicle has no servo outputs
            assert caught.value.result == "UNSUPPORTED"
        finally:
            await gen.aclose()

    run(main())


def test_a_silent_vehicle_is_lost_and_comes_back_by_itself() -> None:
    async def main() -> None:
        sim = SimVehicle(heartbeat_s=0.05)
        gen = _fake(sim, lost_after_s=0.3)
        vehicle = await anext(gen)
        try:
            seen = []
            events = vehicle.events()

            async def collect() -> None:
                async for event in events:
                    if isinstance(event, StateChanged):
                        seen.append(event.state.link)

            collector = asyncio.create_task(collect())
            sim.silent = True
            await asyncio.sleep(0.8)
            assert vehicle.state.link == "lost"
            sim.silent = False
            await asyncio.sleep(0.2)  # the next HEARTBEAT
            assert vehicle.state.link == "ok"
            collector.cancel()
            assert "lost" in seen
            assert seen[-1] == "ok"
        finally:
            await gen.aclose()

    run(main())


def test_every_frame_reaches_the_callback() -> None:
    async def main() -> None:
        frames: list[tuple[str, int, bytes]] = []
        gen = _fake(SimVehicle(), on_frame=lambda d, s, b: frames.append((d, s, b)))
        vehicle = await anext(gen)
        try:
            await vehicle.upload(waypoints(3))
        finally:
            await gen.aclose()
        tx = [f for f in frames if f[0] == "tx"]
        rx = [f for f in frames if f[0] == "rx"]
        assert tx
        assert rx
        assert all(b[0] == 0xFD for _, _, b in frames)  # MAVLink 2 frames, raw
        assert {s for _, s, _ in rx} == {1}
        assert {s for _, s, _ in tx} <= {0, 1}
        assert any(b[7:10] == bytes([73, 0, 0]) for _, _, b in tx)  # MISSION_ITEM_INT (73)

    run(main())


def test_fire_response_reports_a_mission_stopped_short() -> None:
    async def main() -> None:
        gen = _fake(SimVehicle(drive=True, stop_after=2, heartbeat_s=0.1))
        vehicle = await anext(gen)
        try:
            report = await respond_to_fire(vehicle, waypoints(6), drive_timeout_s=10)
            assert not report.completed
            assert not report.returned  # no RTL for a mission someone else stopped
            assert report.reached == (1, 2)
            assert "HOLD" in report.end_reason
        finally:
            await gen.aclose()

    run(main())


def test_fire_response_fails_with_the_arming_refusal() -> None:
    async def main() -> None:
        gen = _fake(SimVehicle(drive=True, arm_refusal_s=100))
        vehicle = await anext(gen)
        try:
            with pytest.raises(CommandError) as caught:
                await respond_to_fire(vehicle, waypoints(3), arm_deadline_s=1.0)
            assert caught.value.command == "arm"
            assert "Need Position Estimate" in caught.value.detail
        finally:
            await gen.aclose()

    run(main())
