"""Links: the byte pipes between ground control and a vehicle.

A :class:`Link` sends and receives pymavlink messages. :class:`MavlinkLink` is the real one
(TCP, UDP or serial); :class:`FakeLink` is an in-memory pair for tests that still packs and
parses every message as MAVLink 2 bytes, so a test exercises the same encoding as the wire.

Blocking calls stay at the edge (STYLE rule 8): a :class:`MavlinkLink` has one reader thread
running the blocking ``recv``; it parses the bytes and hands each message to the event loop
with ``loop.call_soon_threadsafe(queue.put_nowait, msg)``. Sending happens on the loop (a
datagram, or a short ``sendall`` on a local socket).
"""

from __future__ import annotations

import asyncio
import contextlib
import random
import socket
import threading
from types import TracebackType
from typing import Any, Protocol, Self

from gcs._errors import LinkError
from gcs.link._codec import GCS_COMPONENT_ID, GCS_SYSTEM_ID, Message, new_mavlink
from gcs.link._connection import Connection, parse_connection
from logs import enable_signing, refresh_signing_clock

_READ_TIMEOUT_S = 0.2  # how often the reader thread looks at the stop flag
_RECONNECT_S = 0.5


class Link(Protocol):
    """A bidirectional MAVLink pipe. ``recv`` raises :class:`LinkError` once closed."""

    @property
    def name(self) -> str: ...

    def send(self, msg: Message) -> bytes:
        """Pack and send one message; returns the frame's bytes (for mirroring)."""
        ...

    async def recv(self) -> Message: ...

    def close(self) -> None: ...


class _Closed:
    """Put on a link's queue to wake a waiting ``recv`` when the link closes."""


_CLOSED = _Closed()


class MavlinkLink:
    """A link over a TCP, UDP or serial connection (see :func:`parse_connection`).

    Use as a context manager: ``async with MavlinkLink("tcp:127.0.0.1:5760") as link``.
    A TCP link reconnects by itself when the vehicle drops the connection.
    """

    def __init__(
        self,
        connection: str,
        *,
        signing_key: bytes | None = None,
        system: int = GCS_SYSTEM_ID,
        component: int = GCS_COMPONENT_ID,
    ) -> None:
        self.connection: Connection = parse_connection(connection)
        self._mav = new_mavlink(system=system, component=component)
        self._parser = new_mavlink(system=system, component=component)
        self.frames_refused: dict[str, int] = {}  # by reason, when signing is on
        if signing_key is not None:
            # With a key, only the vehicle's correctly signed, fresh frames are telemetry:
            # unsigned, badly signed and replayed frames are dropped and counted.
            enable_signing(self._mav, signing_key)
            enable_signing(self._parser, signing_key, on_reject=self._refused)
        self._queue: asyncio.Queue[Message | _Closed] = asyncio.Queue()
        self._loop: asyncio.AbstractEventLoop | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._sock: socket.socket | None = None
        self._serial: Any = None
        self._peer: tuple[str, int] | None = None  # where UDP frames go
        self._lock = threading.Lock()  # guards _sock between the reader (reconnects) and send
        self._closed = False
        self.bytes_sent = 0
        self.bytes_received = 0
        self.frames_dropped = 0  # sends while the link was down

    @property
    def name(self) -> str:
        return self.connection.text

    def _refused(self, reason: str) -> None:
        # The reader thread; a dict update under the GIL, read by tests and status.
        self.frames_refused[reason] = self.frames_refused.get(reason, 0) + 1

    async def open(self) -> Self:
        """Open the connection and start the reader thread; raises :class:`LinkError`."""
        self._loop = asyncio.get_running_loop()
        await asyncio.to_thread(self._open_blocking)
        self._thread = threading.Thread(
            target=self._read_forever, name=f"mavlink-reader {self.name}", daemon=True
        )
        self._thread.start()
        return self

    async def __aenter__(self) -> Self:
        return await self.open()

    async def __aexit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        await asyncio.to_thread(self.close)

    def _open_blocking(self) -> None:
        c = self.connection
        try:
            if c.kind == "tcp":
                self._sock = socket.create_connection((c.host, c.port), timeout=5.0)
                self._sock.settimeout(_READ_TIMEOUT_S)
                self._sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            elif c.kind == "udpin":
                self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                self._sock.bind((c.host, c.port))
                self._sock.settimeout(_READ_TIMEOUT_S)
            elif c.kind == "udpout":
                self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                self._sock.bind(("127.0.0.1" if c.host == "127.0.0.1" else "", 0))
                self._sock.settimeout(_READ_TIMEOUT_S)
                self._peer = (c.host, c.port)
            else:
                import serial

                self._serial = serial.Serial(c.device, c.baud, timeout=_READ_TIMEOUT_S)
        except (OSError, ValueError) as exc:
            raise LinkError(connection=c.text, reason=str(exc)) from None

    # -- the reader thread ---------------------------------------------------------------------

    def _read_forever(self) -> None:
        while not self._stop.is_set():
            data = self._read_once()
            if data:
                self.bytes_received += len(data)
                self._deliver(data)

    def _read_once(self) -> bytes:
        c = self.connection
        try:
            if self._serial is not None:
                # read(n) would wait for n bytes or the timeout: take one, then what is there.
                first = self._serial.read(1)
                return bytes(first + self._serial.read(self._serial.in_waiting)) if first else b""
            sock = self._sock
            if sock is None:
                self._reconnect()
                return b""
            if c.kind == "tcp":
                data = sock.recv(65536)
                if not data:
                    self._drop_tcp()
                return data
            data, addr = sock.recvfrom(65536)
            if c.kind == "udpin":
                self._peer = addr  # answer whoever spoke last, as pymavlink's udpin does
            return data
        except TimeoutError:
            return b""
        except OSError:
            if self._stop.is_set():
                return b""
            if c.kind == "tcp":
                self._drop_tcp()
            else:
                self._stop.wait(_READ_TIMEOUT_S)
            return b""

    def _drop_tcp(self) -> None:
        with self._lock:
            if self._sock is not None:
                self._sock.close()
            self._sock = None

    def _reconnect(self) -> None:
        if self._stop.wait(_RECONNECT_S):
            return
        c = self.connection
        try:
            sock = socket.create_connection((c.host, c.port), timeout=1.0)
        except OSError:
            return
        sock.settimeout(_READ_TIMEOUT_S)
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        with self._lock:
            self._sock = sock

    def _deliver(self, data: bytes) -> None:
        try:
            msgs = self._parser.parse_buffer(data) or []
        except Exception:  # pymavlink raises its bare MAVError on a frame it cannot decode
            return
        loop = self._loop
        if loop is None or loop.is_closed():
            return
        for msg in msgs:
            if msg.get_type() == "BAD_DATA":
                continue
            with contextlib.suppress(RuntimeError):  # the loop closed under us
                loop.call_soon_threadsafe(self._queue.put_nowait, msg)

    # -- the loop side -------------------------------------------------------------------------

    def send(self, msg: Message) -> bytes:
        refresh_signing_clock(self._mav)
        buf = bytes(msg.pack(self._mav))
        self._mav.seq = (self._mav.seq + 1) % 256
        try:
            if self._serial is not None:
                self._serial.write(buf)
            else:
                with self._lock:
                    sock = self._sock
                    if sock is None or (self.connection.kind != "tcp" and self._peer is None):
                        self.frames_dropped += 1
                        return buf
                    if self.connection.kind == "tcp":
                        sock.sendall(buf)
                    else:
                        assert self._peer is not None
                        sock.sendto(buf, self._peer)
        except OSError:
            self.frames_dropped += 1
            return buf
        self.bytes_sent += len(buf)
        return buf

    async def recv(self) -> Message:
        if self._closed:
            raise LinkError(connection=self.name, reason="the link is closed")
        msg = await self._queue.get()
        if isinstance(msg, _Closed):
            self._queue.put_nowait(msg)  # wake any other waiter too
            raise LinkError(connection=self.name, reason="the link is closed")
        return msg

    def close(self) -> None:
        """Stop the reader and close the connection. Safe to call more than once."""
        if self._closed:
            return
        self._closed = True
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        with self._lock:
            if self._sock is not None:
                self._sock.close()
                self._sock = None
        if self._serial is not None:
            self._serial.close()
        loop = self._loop
        if loop is not None and not loop.is_closed():
            with contextlib.suppress(RuntimeError):
                loop.call_soon_threadsafe(self._queue.put_nowait, _CLOSED)


class FakeLink:
    """One end of an in-memory link pair (:meth:`pair`). Every message is packed to MAVLink 2
    bytes on send and parsed on the other end; ``loss`` drops whole frames, drawn from the
    seeded ``rng``, and ``duplicate`` delivers some twice."""

    def __init__(
        self,
        *,
        name: str,
        system: int,
        component: int,
        loss: float = 0.0,
        duplicate: float = 0.0,
        rng: random.Random | None = None,
    ) -> None:
        if not (0.0 <= loss < 1.0 and 0.0 <= duplicate < 1.0):
            raise ValueError(f"loss and duplicate must be in [0, 1), got {loss}, {duplicate}")
        self._name = name
        self._mav = new_mavlink(system=system, component=component)
        self._parser = new_mavlink(system=system, component=component)
        self._queue: asyncio.Queue[Message | _Closed] = asyncio.Queue()
        self._peer: FakeLink | None = None
        self._loss, self._duplicate = loss, duplicate
        self._rng = rng if rng is not None else random.Random(0)
        self._closed = False
        self.sent = 0
        self.dropped = 0

    @classmethod
    def pair(
        cls,
        *,
        vehicle_system: int = 1,
        loss_up: float = 0.0,
        loss_down: float = 0.0,
        duplicate: float = 0.0,
        seed: int = 0,
    ) -> tuple[FakeLink, FakeLink]:
        """``(ground, vehicle)``: ground control's end (255/190) and the vehicle's
        (``vehicle_system``/1). ``loss_up`` drops frames towards the vehicle, ``loss_down``
        towards ground control."""
        rng = random.Random(seed)
        ground = cls(
            name="fake:ground",
            system=GCS_SYSTEM_ID,
            component=GCS_COMPONENT_ID,
            loss=loss_up,
            duplicate=duplicate,
            rng=rng,
        )
        vehicle = cls(
            name="fake:vehicle",
            system=vehicle_system,
            component=1,
            loss=loss_down,
            duplicate=duplicate,
            rng=rng,
        )
        ground._peer, vehicle._peer = vehicle, ground
        return ground, vehicle

    @property
    def name(self) -> str:
        return self._name

    def send(self, msg: Message) -> bytes:
        buf = bytes(msg.pack(self._mav))
        self._mav.seq = (self._mav.seq + 1) % 256
        self.sent += 1
        peer = self._peer
        if self._closed or peer is None or peer._closed:
            return buf
        if self._rng.random() < self._loss:
            self.dropped += 1
            return buf
        copies = 2 if self._rng.random() < self._duplicate else 1
        for _ in range(copies):
            for parsed in peer._parser.parse_buffer(buf) or []:
                peer._queue.put_nowait(parsed)
        return buf

    async def recv(self) -> Message:
        if self._closed:
            raise LinkError(connection=self.name, reason="the link is closed")
        msg = await self._queue.get()
        if isinstance(msg, _Closed):
            self._queue.put_nowait(msg)
            raise LinkError(connection=self.name, reason="the link is closed")
        return msg

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._queue.put_nowait(_CLOSED)
