"""The transports: connection strings, TCP reconnection, UDP in and out, serial (a pty),
the Zenoh frame mirror, and the package's exports."""

from __future__ import annotations

import asyncio
import os
import socket
import threading
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as m

import gcs.link
from gcs._errors import LinkError
from gcs._vehicle import VehicleState
from gcs.link import (
    FakeLink,
    MavlinkLink,
    MavlinkVehicle,
    ZenohMirror,
    mavsdk_url,
    parse_connection,
)
from logs import ZenohOptions, decode, free_tcp_endpoint, open_session


def test_exports_are_sorted_and_complete() -> None:
    # Sorted as ruff's RUF022 sorts: CONSTANTS, then Classes, then functions.
    def order(name: str) -> tuple[int, str]:
        return (0 if name.isupper() else 1 if name[0].isupper() else 2, name)

    assert gcs.link.__all__ == sorted(gcs.link.__all__, key=order)
    public = {n for n in vars(gcs.link) if not n.startswith("_")}
    assert public - {"annotations"} >= set(gcs.link.__all__)
    for name in gcs.link.__all__:
        assert hasattr(gcs.link, name), name


@pytest.mark.parametrize(
    ("text", "kind", "where"),
    [
        ("tcp:127.0.0.1:5760", "tcp", ("127.0.0.1", 5760)),
        ("udp:127.0.0.1:14550", "udpin", ("127.0.0.1", 14550)),
        ("udpin:127.0.0.1:14550", "udpin", ("127.0.0.1", 14550)),
        ("udpout:127.0.0.1:14551", "udpout", ("127.0.0.1", 14551)),
        ("serial:/dev/ttyUSB0:115200", "serial", ("/dev/ttyUSB0", 115200)),
        ("/dev/ttyACM0", "serial", ("/dev/ttyACM0", 57600)),
    ],
)
def test_connection_strings(text: str, kind: str, where: tuple[object, object]) -> None:
    c = parse_connection(text)
    assert c.kind == kind
    assert ((c.device, c.baud) if kind == "serial" else (c.host, c.port)) == where


@pytest.mark.parametrize(
    "text",
    ["", "tcp:", "tcp:127.0.0.1", "tcp:127.0.0.1:0", "tcp:127.0.0.1:x", "http://a:1", "serial:"],
)
def test_bad_connection_strings_say_what_is_expected(text: str) -> None:
    with pytest.raises(LinkError, match=r"expected|no serial device"):
        parse_connection(text)


def test_mavsdk_spelling() -> None:
    assert mavsdk_url("udpout:127.0.0.1:14551") == "udpout://127.0.0.1:14551"
    assert mavsdk_url("serial:/dev/ttyUSB0:115200") == "serial:///dev/ttyUSB0:115200"


def _heartbeat(mav: object) -> bytes:
    return bytes(m.MAVLink_heartbeat_message(10, 3, 0, 4, 4, 3).pack(mav))


def test_udp_in_answers_whoever_spoke_last() -> None:
    async def main() -> None:
        probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
        probe.close()
        vehicle = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        vehicle.bind(("127.0.0.1", 0))
        vehicle.settimeout(2.0)
        mav = m.MAVLink(None, srcSystem=7, srcComponent=1)
        try:
            async with MavlinkLink(f"udpin:127.0.0.1:{port}") as link:
                vehicle.sendto(_heartbeat(mav), ("127.0.0.1", port))
                msg = await asyncio.wait_for(link.recv(), 2.0)
                assert msg.get_type() == "HEARTBEAT"
                assert msg.get_srcSystem() == 7
                link.send(m.MAVLink_mission_request_list_message(7, 1, 0))
                data, _ = await asyncio.to_thread(vehicle.recvfrom, 1024)
                parser = m.MAVLink(None)
                (got,) = parser.parse_buffer(data)
                assert got.get_type() == "MISSION_REQUEST_LIST"
                assert (got.get_srcSystem(), got.get_srcComponent()) == (255, 190)
        finally:
            vehicle.close()

    asyncio.run(main())


def test_udp_out_sends_first() -> None:
    async def main() -> None:
        vehicle = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        vehicle.bind(("127.0.0.1", 0))
        vehicle.settimeout(2.0)
        port = vehicle.getsockname()[1]
        mav = m.MAVLink(None, srcSystem=3, srcComponent=1)
        try:
            async with MavlinkLink(f"udpout:127.0.0.1:{port}") as link:
                link.send(m.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3))
                data, addr = await asyncio.to_thread(vehicle.recvfrom, 1024)
                assert data[0] == 0xFD  # MAVLink 2
                vehicle.sendto(_heartbeat(mav), addr)
                msg = await asyncio.wait_for(link.recv(), 2.0)
                assert msg.get_srcSystem() == 3
        finally:
            vehicle.close()

    asyncio.run(main())


def test_serial_over_a_pty() -> None:
    async def main() -> None:
        controller, device = os.openpty()
        name = os.ttyname(device)
        mav = m.MAVLink(None, srcSystem=2, srcComponent=1)
        try:
            async with MavlinkLink(f"serial:{name}:115200") as link:
                os.write(controller, _heartbeat(mav))
                msg = await asyncio.wait_for(link.recv(), 2.0)
                assert msg.get_srcSystem() == 2
                link.send(m.MAVLink_mission_clear_all_message(2, 1, 0))
                data = await asyncio.to_thread(os.read, controller, 1024)
                (got,) = m.MAVLink(None).parse_buffer(data)
                assert got.get_type() == "MISSION_CLEAR_ALL"
        finally:
            os.close(controller)
            os.close(device)

    asyncio.run(main())


def test_tcp_reconnects_when_the_vehicle_comes_back() -> None:
    """A vehicle that restarts (its TCP server closes and reopens on the same port) is heard
    again without the caller doing anything."""

    def serve_once(server: socket.socket, sysid: int, stop: threading.Event) -> None:
        conn, _ = server.accept()
        mav = m.MAVLink(None, srcSystem=sysid, srcComponent=1)
        with conn:
            while not stop.is_set():
                conn.sendall(_heartbeat(mav))
                time.sleep(0.05)

    async def main() -> None:
        server = socket.create_server(("127.0.0.1", 0))
        port = server.getsockname()[1]
        stop = threading.Event()
        first = threading.Thread(target=serve_once, args=(server, 1, stop))
        first.start()
        try:
            async with MavlinkLink(f"tcp:127.0.0.1:{port}") as link:
                assert (await asyncio.wait_for(link.recv(), 2.0)).get_srcSystem() == 1
                stop.set()
                first.join()
                stop.clear()
                second = threading.Thread(target=serve_once, args=(server, 9, stop))
                second.start()
                try:
                    async with asyncio.timeout(5.0):
                        while (await link.recv()).get_srcSystem() != 9:
                            pass
                finally:
                    stop.set()
                    second.join()
        finally:
            server.close()

    asyncio.run(main())


def test_closing_twice_is_safe_and_recv_then_fails() -> None:
    async def main() -> None:
        ground, _ = FakeLink.pair()
        ground.close()
        ground.close()
        with pytest.raises(LinkError, match="closed"):
            await ground.recv()

    asyncio.run(main())


def test_frames_are_mirrored_on_zenoh() -> None:
    endpoint = free_tcp_endpoint()
    listener = ZenohOptions(listen=(endpoint,), connect=())
    talker = ZenohOptions(listen=(), connect=(endpoint,))

    async def main(session: object, received: list[tuple[str, bytes]]) -> None:
        mirror = ZenohMirror(session, site="t1")
        ground, vehicle_end = FakeLink.pair(vehicle_system=4)
        try:
            async with MavlinkVehicle(ground, on_frame=mirror, heartbeat_period_s=0.05):
                vehicle_end.send(m.MAVLink_heartbeat_message(10, 3, 0, 4, 4, 3))
                async with asyncio.timeout(5.0):
                    while not {k for k, _ in received} >= {
                        "fireline/t1/gcs/mavlink/4/rx",
                        "fireline/t1/gcs/mavlink/4/tx",
                    }:
                        await asyncio.sleep(0.02)
                mirror.publish_state(VehicleState(sysid=4, link="ok", mode="HOLD"), stamp_ns=1)
                async with asyncio.timeout(5.0):
                    while not any(k == "fireline/t1/gcs/vehicles/4" for k, _ in received):
                        await asyncio.sleep(0.02)
        finally:
            mirror.close()
            mirror.close()

    received: list[tuple[str, bytes]] = []
    lock = threading.Lock()

    def on_sample(sample: object) -> None:
        with lock:
            received.append((str(sample.key_expr), bytes(sample.payload.to_bytes())))  # type: ignore[attr-defined]

    with open_session(listener) as sub_session, open_session(talker) as pub_session:
        sub = sub_session.declare_subscriber("fireline/t1/**", on_sample)
        try:
            time.sleep(0.3)  # let the two peers find each other
            asyncio.run(main(pub_session, received))
        finally:
            sub.undeclare()
    rx = next(data for k, data in received if k.endswith("/4/rx"))
    (frame,) = m.MAVLink(None).parse_buffer(rx)
    assert frame.get_type() == "HEARTBEAT"  # the exact bytes the vehicle sent
    state = next(data for k, data in received if k.endswith("vehicles/4"))
    assert decode("gcs/vehicles/4", state)["mode"] == "HOLD"


def test_a_signed_link_drops_frames_signed_with_another_key() -> None:
    async def main() -> None:
        vehicle = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        vehicle.bind(("127.0.0.1", 0))
        vehicle.settimeout(2.0)
        port = vehicle.getsockname()[1]

        def signer(key: bytes, ahead: int) -> object:
            mav = m.MAVLink(None, srcSystem=5, srcComponent=1)
            mav.signing.secret_key = key
            mav.signing.sign_outgoing = True
            now = int((time.time() - 1420070400) * 100_000)  # 10 us units since 2015
            mav.signing.timestamp = now + ahead
            return mav

        # pymavlink records a stream's timestamp before it checks the signature, so the
        # genuine frame must carry a later timestamp than the forged one to be taken.
        bad, good = signer(b"x" * 32, 0), signer(b"k" * 32, 1000)
        try:
            async with MavlinkLink(f"udpout:127.0.0.1:{port}", signing_key=b"k" * 32) as link:
                link.send(m.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3))
                data, addr = await asyncio.to_thread(vehicle.recvfrom, 1024)
                assert data[2] & 0x01  # our frames are signed
                vehicle.sendto(_heartbeat(bad), addr)  # forged: another key
                vehicle.sendto(_heartbeat(good), addr)
                msg = await asyncio.wait_for(link.recv(), 2.0)
                assert msg.get_signed()  # the forged one never reached the loop
                with pytest.raises(TimeoutError):
                    await asyncio.wait_for(link.recv(), 0.3)
        finally:
            vehicle.close()

    asyncio.run(main())
