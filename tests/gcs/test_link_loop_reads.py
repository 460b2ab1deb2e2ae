"""Socket links read on the event loop and hand each message straight to a receiver.

Real MAVLink bytes over real loopback sockets: a scripted vehicle on a thread, or the
simulated rover of sitl_bridge. What these pin down is why a clean-link upload is fast: no
reader thread between the socket and the mission state machine (the thread hop cost a wake-up
of a second thread for every item), nothing lost or reordered on the way, and the failure
modes the thread used to cover (a vehicle that stops reading, closing from another thread, a
failing callback) still behave.
"""

from __future__ import annotations

import asyncio
import socket
import threading
import time
from collections.abc import Iterator

import pytest
from pymavlink.dialects.v20 import ardupilotmega as m

from gcs._errors import LinkError
from gcs.link import FakeLink, MavlinkLink, MavlinkVehicle, connect
from gcs.link._link import MAX_WRITE_BUFFER_BYTES
from missions import Cmd, Frame, MissionItem, to_item_int
from sitl_bridge import RoverConfig, running_rover

HOME = (-35.363261, 149.165230)


def _heartbeat(mav: object, custom_mode: int = 4) -> bytes:
    return bytes(m.MAVLink_heartbeat_message(10, 3, 0, custom_mode, 4, 3).pack(mav))


class _Vehicle:
    """A TCP server on 127.0.0.1 that accepts one client and runs ``script(conn)``."""

    def __init__(self, script: object, *, rcvbuf: int | None = None) -> None:
        self.server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        if rcvbuf is not None:  # set before listen, so that the accepted socket inherits it
            self.server.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
        self.server.bind(("127.0.0.1", 0))
        self.server.listen(1)
        self.port = self.server.getsockname()[1]
        self.done = threading.Event()
        self.error: BaseException | None = None
        self._script = script
        self._thread = threading.Thread(target=self._run, name="scripted-vehicle")

    def _run(self) -> None:
        try:
            conn, _ = self.server.accept()
            with conn:
                self._script(conn, self.done)  # type: ignore[operator]
        except BaseException as exc:  # reported by the test
            self.error = exc

    def __enter__(self) -> _Vehicle:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.done.set()
        self._thread.join(timeout=10)
        self.server.close()


@pytest.fixture
def no_stray_threads() -> Iterator[None]:
    before = set(threading.enumerate())
    yield
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline:
        left = [t for t in set(threading.enumerate()) - before if t.name.startswith("mavlink")]
        if not left:
            return
        time.sleep(0.05)
    raise AssertionError(f"threads left behind: {left}")


def test_the_receiver_gets_every_message_in_order_then_none_once(no_stray_threads: None) -> None:
    def script(conn: socket.socket, done: threading.Event) -> None:
        mav = m.MAVLink(None, srcSystem=3, srcComponent=1)
        # In bursts, so that one read carries many frames (and some frames split over reads).
        data = b"".join(_heartbeat(mav, mode) for mode in range(200))
        for start in range(0, len(data), 333):
            conn.sendall(data[start : start + 333])
        done.wait(10)

    async def main(port: int) -> list[int | None]:
        got: list[int | None] = []
        arrived = asyncio.Event()

        def receive(msg: object) -> None:
            got.append(None if msg is None else msg.custom_mode)  # type: ignore[attr-defined]
            if len(got) == 200:
                arrived.set()

        link = await MavlinkLink(f"tcp:127.0.0.1:{port}").open()
        try:
            link.set_receiver(receive)
            async with asyncio.timeout(10):
                await arrived.wait()
        finally:
            link.close()
            link.close()
        await asyncio.sleep(0.05)
        with pytest.raises(LinkError, match="closed"):
            await link.recv()
        return got

    with _Vehicle(script) as vehicle:
        got = asyncio.run(main(vehicle.port))
    assert vehicle.error is None
    assert got == [*range(200), None]


@pytest.mark.parametrize("kind", ["tcp", "fake"])
def test_set_receiver_first_hands_over_what_recv_had_not_taken(
    kind: str, no_stray_threads: None
) -> None:
    def script(conn: socket.socket, done: threading.Event) -> None:
        mav = m.MAVLink(None, srcSystem=3, srcComponent=1)
        conn.sendall(b"".join(_heartbeat(mav, mode) for mode in range(5)))
        done.wait(10)

    async def main(port: int) -> list[int]:
        if kind == "tcp":
            link: MavlinkLink | FakeLink = await MavlinkLink(f"tcp:127.0.0.1:{port}").open()
        else:
            link, vehicle_end = FakeLink.pair()
            for mode in range(5):
                vehicle_end.send(m.MAVLink_heartbeat_message(10, 3, 0, mode, 4, 3))
        try:
            first = await asyncio.wait_for(link.recv(), 5)
            async with asyncio.timeout(5):
                while link._inbox._queue.qsize() < 4:
                    await asyncio.sleep(0.01)
            got = [first.custom_mode]
            link.set_receiver(lambda msg: got.append(msg.custom_mode) if msg else None)
            return got
        finally:
            link.close()

    if kind == "fake":
        assert asyncio.run(main(0)) == [0, 1, 2, 3, 4]
        return
    with _Vehicle(script) as vehicle:
        assert asyncio.run(main(vehicle.port)) == [0, 1, 2, 3, 4]


def test_replies_to_a_burst_go_out_in_one_write(no_stray_threads: None) -> None:
    """Eight requests read at once (as a download's items arrive): the eight replies sent
    while they are handled leave in one TCP write, in order."""

    def script(conn: socket.socket, done: threading.Event) -> None:
        mav = m.MAVLink(None, srcSystem=3, srcComponent=1)
        conn.sendall(
            b"".join(
                bytes(m.MAVLink_mission_request_int_message(255, 190, seq, 0).pack(mav))
                for seq in range(8)
            )
        )
        done.wait(10)

    async def main(port: int) -> tuple[list[bytes], list[int]]:
        link = await MavlinkLink(f"tcp:127.0.0.1:{port}").open()
        writes: list[bytes] = []
        transport = link._transport
        assert isinstance(transport, asyncio.WriteTransport)
        real_write = transport.write
        transport.write = lambda data: (writes.append(bytes(data)), real_write(data))[1]  # type: ignore[method-assign]
        answered = asyncio.Event()
        seqs: list[int] = []

        def receive(msg: object) -> None:
            if msg is not None and msg.get_type() == "MISSION_REQUEST_INT":  # type: ignore[attr-defined]
                seqs.append(msg.seq)  # type: ignore[attr-defined]
                link.send(m.MAVLink_mission_ack_message(3, 1, 0, 0))
                if len(seqs) == 8:
                    answered.set()

        try:
            link.set_receiver(receive)
            async with asyncio.timeout(5):
                await answered.wait()
        finally:
            link.close()
        return writes, seqs

    with _Vehicle(script) as vehicle:
        writes, seqs = asyncio.run(main(vehicle.port))
    assert seqs == list(range(8))
    assert len(writes) == 1
    frames = m.MAVLink(None).parse_buffer(writes[0])
    assert [f.get_type() for f in frames] == ["MISSION_ACK"] * 8
    assert [f.get_seq() for f in frames] == list(range(8))


def test_a_vehicle_that_stops_reading_costs_dropped_frames_not_memory(
    no_stray_threads: None,
) -> None:
    def script(conn: socket.socket, done: threading.Event) -> None:
        done.wait(10)  # never reads

    async def main(port: int) -> tuple[int, int, int]:
        async with MavlinkLink(f"tcp:127.0.0.1:{port}") as link:
            transport = link._transport
            assert isinstance(transport, asyncio.WriteTransport)
            # Small kernel buffers both ends, so the backlog builds up in the link.
            transport.get_extra_info("socket").setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 4096)
            frame = m.MAVLink_statustext_message(4, b"x" * 50, 0, 0)
            for i in range(20_000):  # about 1.2 MB, far more than the socket buffers hold
                link.send(frame)
                if i % 500 == 0:
                    await asyncio.sleep(0)  # let the transport try to write
            return link.frames_dropped, transport.get_write_buffer_size(), link.bytes_sent

    with _Vehicle(script, rcvbuf=4096) as vehicle:
        dropped, buffered, sent = asyncio.run(main(vehicle.port))
    assert dropped > 0
    assert buffered <= MAX_WRITE_BUFFER_BYTES + 100
    assert sent < 20_000 * 70


def test_closing_from_another_thread_ends_the_connection(no_stray_threads: None) -> None:
    def script(conn: socket.socket, done: threading.Event) -> None:
        conn.settimeout(5)
        while conn.recv(4096):  # until the client closes: b"" is its FIN
            pass
        done.set()

    async def main(port: int) -> None:
        link = await MavlinkLink(f"tcp:127.0.0.1:{port}").open()
        link.send(m.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3))
        await asyncio.to_thread(link.close)
        with pytest.raises(LinkError, match="closed"):
            await asyncio.wait_for(link.recv(), 2)
        await asyncio.sleep(0.05)

    with _Vehicle(script) as vehicle:
        asyncio.run(main(vehicle.port))
        assert vehicle.done.wait(5), "the vehicle never saw the connection close"
    assert vehicle.error is None


def test_a_failing_frame_callback_fails_the_vehicle_loudly() -> None:
    def on_frame(direction: str, sysid: int, data: bytes) -> None:
        if direction == "rx":
            raise RuntimeError("the mirror broke")

    async def main() -> None:
        ground, vehicle_end = FakeLink.pair()
        async with MavlinkVehicle(ground, on_frame=on_frame, heartbeat_period_s=0.05):
            vehicle_end.send(m.MAVLink_heartbeat_message(10, 3, 0, 4, 4, 3))
            await asyncio.sleep(1)  # the receive task fails meanwhile

    with pytest.raises(ExceptionGroup) as info:
        asyncio.run(main())
    assert info.group_contains(RuntimeError, match="the mirror broke")


def test_an_upload_over_tcp_runs_without_a_reader_thread(no_stray_threads: None) -> None:
    """The rover asks item by item; each request is answered from the loop callback that read
    it, with nothing sent twice on a clean link and no thread between socket and machine."""
    items = [
        MissionItem(command=Cmd.NAV_WAYPOINT, frame=Frame.GLOBAL, lat_deg=HOME[0], lon_deg=HOME[1])
    ] + [
        MissionItem(command=Cmd.NAV_WAYPOINT, lat_deg=HOME[0] + i * 1e-5, lon_deg=HOME[1])
        for i in range(1, 120)
    ]
    wire = [to_item_int(it, seq) for seq, it in enumerate(items)]

    async def main(port: int) -> tuple[int, int, list[str], int]:
        async with connect(f"tcp:127.0.0.1:{port}") as vehicle:
            readers = [t.name for t in threading.enumerate() if t.name.startswith("mavlink")]
            machine = await vehicle.upload_only(wire)
            back = await vehicle.download_raw()
            return machine.sent, machine.timeouts, readers, len(back)

    with running_rover(RoverConfig(port=0)) as sim:
        sent, timeouts, readers, stored = asyncio.run(asyncio.wait_for(main(sim.port), 60))
    assert readers == []
    assert (sent, timeouts) == (len(wire) + 1, 0)  # the count, then each item exactly once
    assert stored == len(wire)
