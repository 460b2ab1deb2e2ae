"""The short way for a running upload's requests (``read_mission_request`` and the link's tap):
a MISSION_REQUEST(_INT) that arrives alone in a read is read at fixed offsets and fed to the
Upload machine without a message object; anything else takes the parser. Both ways answer the
same, mirror every frame byte for byte, and a signed link never takes the short way. Real
MAVLink bytes from pymavlink, over real TCP on loopback, the simulated vehicles of the tests
and the simulated rover of sitl_bridge."""

from __future__ import annotations

import asyncio
import importlib.util
import random
import sys
from collections.abc import Awaitable, Callable
from pathlib import Path
from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as m

from gcs.link import FakeLink, MavlinkVehicle, connect
from gcs.link._frames import read_mission_request
from gcs.link._messages import GotAck, GotRequest, MissionResult
from gcs.link._mission_protocol import Upload
from logs import enable_signing
from missions import Cmd, MissionItem, MissionType, to_item_int
from sitl_bridge import Impairment, RoverConfig, running_rover


def _load_sim() -> Any:
    path = Path(__file__).with_name("_link_vehicle.py")
    spec = importlib.util.spec_from_file_location("_link_vehicle", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["_link_vehicle"] = module
    spec.loader.exec_module(module)
    return module


sim_mod = _load_sim()


def items(n: int, kind: MissionType = MissionType.MISSION) -> list[Any]:
    command = Cmd.NAV_WAYPOINT if kind is MissionType.MISSION else Cmd.NAV_RALLY_POINT
    return [
        to_item_int(
            MissionItem(
                command=command,
                lat_deg=-35.36 + s * 1e-5,
                lon_deg=149.16,
                mission_type=kind,
            ),
            s,
        )
        for s in range(n)
    ]


# -- the fixed-offset reading ------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(4))
def test_read_mission_request_reads_what_pymavlink_decodes(seed: int) -> None:
    rng = random.Random(seed)
    for _ in range(300):
        legacy = rng.random() < 0.5
        cls = m.MAVLink_mission_request_message if legacy else m.MAVLink_mission_request_int_message
        # Zeros in the last fields make MAVLink 2 cut the payload short: every length occurs.
        seq = rng.choice([0, 1, 255, 256, 65535, rng.randrange(65536)])
        target = (rng.choice([0, 255]), rng.choice([0, 190]))
        kind = rng.choice([0, 0, 1, 2])
        mav = m.MAVLink(None, rng.randrange(1, 256), 1)
        mav.seq = rng.randrange(256)
        frame = bytes(cls(*target, seq, kind).pack(mav))
        parser = m.MAVLink(None)
        expected = parser.decode(bytearray(frame))
        got = read_mission_request(frame)
        if len(frame) < 14:  # a one-byte payload: left to the parser
            assert got is None
            continue
        assert got == (expected.get_srcSystem(), expected.seq, expected.mission_type)
        assert read_mission_request(memoryview(bytearray(frame))) == got


def test_read_mission_request_refuses_anything_but_one_whole_unsigned_request() -> None:
    mav = m.MAVLink(None, 1, 1)
    frame = bytes(m.MAVLink_mission_request_int_message(255, 190, 7, 0).pack(mav))
    assert read_mission_request(frame) == (1, 7, 0)
    corrupt = bytearray(frame)
    corrupt[10] ^= 0x01  # the seq's low byte: the CRC no longer matches
    ack = bytes(m.MAVLink_mission_ack_message(255, 190, 0, 0).pack(mav))
    signer = m.MAVLink(None, 1, 1)
    enable_signing(signer, bytes(range(32)))
    signed = bytes(m.MAVLink_mission_request_int_message(255, 190, 7, 0).pack(signer))
    v1 = bytes(m.MAVLink_mission_request_int_message(255, 190, 7, 0).pack(mav, force_mavlink1=True))
    for data in (
        b"",
        frame[:-1],  # not yet whole
        frame + frame,  # two frames in one read
        frame + b"\x00",
        bytes(corrupt),
        ack,
        signed,
        v1,
    ):
        assert read_mission_request(data) is None, data.hex()


# -- the machine: a request taken without its message value, as on_message takes it -----------


@pytest.mark.parametrize("seed", range(3))
def test_upload_on_request_answers_and_moves_exactly_as_on_message(seed: int) -> None:
    rng = random.Random(seed)
    wire = items(20)
    by_message, by_request = (Upload(wire, MissionType.MISSION) for _ in range(2))
    now = 0.0
    assert by_message.start(now) == by_request.start(now)
    for _ in range(200):
        now += rng.choice([0.001, 0.01, 0.3])  # some requests come after a timeout
        if by_message.finished:
            break
        if now >= (by_message.deadline or now + 1):
            assert by_message.on_timeout(now) == by_request.on_timeout(now)
        # Repeats, stale and out-of-range requests, and another mission type's.
        seq = rng.choice([rng.randrange(-1, 22), by_message._highest + 1])
        kind = rng.choice([0, 0, 0, 0, 1])
        legacy = rng.random() < 0.5
        got = GotRequest(seq=seq, mission_type=kind, legacy=legacy)
        assert by_message.on_message(got, now) == by_request.on_request(seq, kind, now)
        if rng.random() < 0.05:
            ack = GotAck(result=MissionResult.ACCEPTED, mission_type=0)
            assert by_message.on_message(ack, now) == by_request.on_message(ack, now)
        state = ("phase", "finished", "deadline", "requests", "retries", "sent", "confirmed")
        assert [getattr(by_message, a) for a in state] == [getattr(by_request, a) for a in state]
        assert by_message.rtt.stats() == by_request.rtt.stats()
    with pytest.raises(RuntimeError):  # as on_message: nothing is taken before the start
        Upload(wire, MissionType.MISSION).on_request(0, 0, now)


# -- over TCP: the short way and the long way answer alike ------------------------------------

# How the vehicle writes each request: alone in its write (the short way), in one write with a
# HEARTBEAT, or split over two writes (both the parser's). Repeats and a stale request included.
SCRIPT = (
    ("alone", 0),
    ("alone", 0),
    ("alone", 1),
    ("with heartbeat", 2),
    ("split", 3),
    ("alone", 1),
    ("alone", 4),
    ("alone", 5),
)
COUNT = 6

Writer = Callable[[bytes], Awaitable[None]]


async def scripted_vehicle(
    script: tuple[tuple[str, int], ...],
    *,
    on_command: Callable[[Any, Callable[[Any], Awaitable[None]]], Awaitable[None]] | None = None,
) -> tuple[Any, dict[str, Any]]:
    """A TCP vehicle that asks for the items as ``script`` says and then ACKs; returns the
    server and what it saw (``got``: items in order, ``written``: every byte it sent,
    ``read``: every byte it received)."""
    seen: dict[str, Any] = {"got": [], "written": bytearray(), "read": bytearray()}
    seen["acked"] = asyncio.Event()

    async def vehicle(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        mav = m.MAVLink(None, 1, 1)
        parser = m.MAVLink(None, 1, 1)

        async def write(data: bytes) -> None:
            seen["written"].extend(data)
            writer.write(data)
            await writer.drain()

        async def emit(*msgs: Any) -> None:
            data = b""
            for msg in msgs:
                data += bytes(msg.pack(mav))
                mav.seq = (mav.seq + 1) % 256
            await write(data)

        async def ask(how: str, seq: int) -> None:
            request = m.MAVLink_mission_request_message(255, 190, seq, 0)
            if how == "alone":
                await emit(request)
            elif how == "with heartbeat":
                await emit(request, m.MAVLink_heartbeat_message(10, 3, 0, 0, 4, 3))
            else:
                frame = bytes(request.pack(mav))
                mav.seq = (mav.seq + 1) % 256
                await write(frame[:5])
                await asyncio.sleep(0.02)
                await write(frame[5:])

        await emit(m.MAVLink_heartbeat_message(10, 3, 0, 0, 4, 3))
        steps = iter(script)
        try:
            while data := await reader.read(4096):
                seen["read"].extend(data)
                for msg in parser.parse_buffer(data) or []:
                    kind = msg.get_type()
                    if kind == "TIMESYNC" and msg.tc1 == 0:
                        await emit(m.MAVLink_timesync_message(1, msg.ts1))
                    elif kind == "COMMAND_LONG" and on_command is not None:
                        await on_command(msg, emit)
                    elif kind in ("MISSION_COUNT", "MISSION_ITEM_INT"):
                        if kind == "MISSION_ITEM_INT":
                            seen["got"].append(msg.seq)
                        step = next(steps, None)
                        if step is None:
                            await emit(m.MAVLink_mission_ack_message(255, 190, 0, 0))
                            seen["acked"].set()
                        else:
                            await ask(*step)
        finally:
            writer.close()

    server = await asyncio.start_server(vehicle, "127.0.0.1", 0)
    return server, seen


def test_requests_alone_take_the_short_way_and_every_request_is_answered_alike() -> None:
    async def main() -> None:
        server, seen = await scripted_vehicle(SCRIPT)
        port = server.sockets[0].getsockname()[1]
        mirrored: dict[str, list[bytes]] = {"rx": [], "tx": []}
        try:
            async with connect(
                f"tcp:127.0.0.1:{port}",
                on_frame=lambda d, _sysid, data: mirrored[d].append(data),
                timeout_s=5,
            ) as vehicle:
                tapped_before = vehicle.link.frames_tapped  # type: ignore[attr-defined]
                machine = await asyncio.wait_for(vehicle.upload_only(items(COUNT)), 5)
                tapped = vehicle.link.frames_tapped - tapped_before  # type: ignore[attr-defined]
                assert machine.confirmed
                assert machine.requests == len(SCRIPT)
                await asyncio.sleep(0.05)  # the vehicle's last bytes read, ours written
        finally:
            server.close()
            await server.wait_closed()
        # Each request answered with the item asked for, whichever way it came.
        assert seen["got"] == [seq for _, seq in SCRIPT]
        assert tapped == sum(how == "alone" for how, _ in SCRIPT)
        # Every frame mirrored as the bytes on the wire, in order, both ways.
        assert b"".join(mirrored["rx"]) == bytes(seen["written"])
        assert b"".join(mirrored["tx"]) == bytes(seen["read"])

    asyncio.run(main())


def test_a_request_goes_the_long_way_while_someone_else_reads_every_message() -> None:
    """A command waiting for its COMMAND_ACK reads every message the vehicle sends: while it
    waits, requests reach it too (the parser's way), and the upload is answered all the same."""

    async def main() -> None:
        commands: list[int] = []

        async def on_command(msg: Any, emit: Callable[[Any], Awaitable[None]]) -> None:
            commands.append(msg.confirmation)
            if seen["acked"].is_set():
                await emit(m.MAVLink_command_ack_message(msg.command, 0))

        server, seen = await scripted_vehicle(SCRIPT[:3] + SCRIPT[5:], on_command=on_command)
        port = server.sockets[0].getsockname()[1]
        try:
            async with connect(f"tcp:127.0.0.1:{port}", timeout_s=5) as vehicle:
                command = asyncio.create_task(vehicle.command("test", 31000))
                await asyncio.sleep(0.05)  # the command is waiting for its ACK
                tapped_before = vehicle.link.frames_tapped  # type: ignore[attr-defined]
                machine = await asyncio.wait_for(vehicle.upload_only(items(COUNT)), 5)
                assert vehicle.link.frames_tapped == tapped_before  # type: ignore[attr-defined]
                assert machine.confirmed
                await asyncio.wait_for(command, 5)  # ACKed at its next try
        finally:
            server.close()
            await server.wait_closed()
        assert seen["got"] == [seq for _, seq in SCRIPT[:3] + SCRIPT[5:]]
        assert len(commands) >= 2

    asyncio.run(main())


# -- the simulated rover: clean, lossy, signed --------------------------------------------------


@pytest.mark.parametrize(("drop", "signed"), [(0.0, False), (0.3, False), (0.0, True)])
def test_uploads_to_the_rover_are_intact_and_a_signed_link_never_takes_the_short_way(
    drop: float, signed: bool
) -> None:
    key = bytes(range(32)) if signed else None
    config = RoverConfig(port=0, impairment=Impairment(drop=drop, seed=3), signing_key=key)

    async def main() -> tuple[int, int]:
        with running_rover(config) as sim:
            async with connect(f"tcp:127.0.0.1:{sim.port}", signing_key=key) as vehicle:
                wire = items(60)
                machine = await vehicle.upload_only(wire)
                back = await vehicle.download_raw()
                assert [(b.x, b.y) for b in back[1:]] == [(w.x, w.y) for w in wire[1:]]
                return vehicle.link.frames_tapped, machine.requests  # type: ignore[attr-defined]

    tapped, requests = asyncio.run(asyncio.wait_for(main(), 60))
    if signed:
        assert tapped == 0
    else:
        # Telemetry shares some of the rover's writes with a request; most come alone.
        assert tapped >= requests // 2


# -- FakeLink: the same short way, with loss and duplicates ------------------------------------


@pytest.mark.parametrize("legacy", [True, False])
def test_a_fake_link_with_loss_and_duplicates_takes_the_short_way_too(legacy: bool) -> None:
    async def main() -> tuple[int, int]:
        sim = sim_mod.SimVehicle(loss=0.2, seed=5, legacy_requests=legacy)
        ground, end = FakeLink.pair(duplicate=0.2, seed=5)
        async with (
            sim_mod.on_fake_link(sim, end),
            MavlinkVehicle(ground) as vehicle,
        ):
            await vehicle.wait_heartbeat(5.0)
            wire = items(40, MissionType.RALLY)
            machine = await vehicle.upload_only(wire, MissionType.RALLY)
            back = await vehicle.download_raw(MissionType.RALLY)
            assert [(b.x, b.y, b.command) for b in back] == [(w.x, w.y, w.command) for w in wire]
            assert machine.timeouts > 0  # the loss was felt
            return ground.frames_tapped, machine.requests

    tapped, requests = asyncio.run(asyncio.wait_for(main(), 60))
    # Every frame arrives whole and alone on a FakeLink: each request reached the machine by
    # the tap (a late copy after the upload ended is tapped too, and ignored as the parser's
    # way ignores it).
    assert tapped >= requests > 0
