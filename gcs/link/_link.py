"""Links: the byte pipes between ground control and a vehicle.

A :class:`Link` sends and receives pymavlink messages. :class:`MavlinkLink` is the real one
(TCP, UDP or serial); :class:`FakeLink` is an in-memory pair for tests that still packs and
parses every message as MAVLink 2 bytes, so a test exercises the same encoding as the wire.

Sockets are read by the event loop itself (asyncio transports): the bytes of a vehicle's
MISSION_REQUEST are parsed, answered and the reply handed to the kernel in one wake-up of one
thread. A reader thread that blocks in ``recv`` and passes each message on with
``loop.call_soon_threadsafe`` (STYLE rule 8) costs a second wake-up per message, of a second
thread that must take the GIL back; on a clean link that hop was most of the client's share of
a mission upload's round trip, and on a loaded machine each wake-up waits for a core (see
``BENCHMARKS.md``, "Mission upload"). A serial port has no socket the loop can watch portably,
so it keeps the reader thread, which is what rule 8 is for: the blocking call stays at the edge.
"""

from __future__ import annotations

import asyncio
import contextlib
import random
import threading
from collections.abc import Callable, Collection
from types import TracebackType
from typing import Any, Protocol, Self

from gcs._errors import LinkError
from gcs.link._codec import GCS_COMPONENT_ID, GCS_SYSTEM_ID, Message, new_mavlink
from gcs.link._connection import Connection, parse_connection
from gcs.link._frames import FrameReader
from logs import enable_signing, refresh_signing_clock

_READ_TIMEOUT_S = 0.2  # how often the serial reader thread looks at the stop flag
# A TCP read's buffer: below glibc's mmap threshold (128 KiB), far above a burst of frames.
_READ_BYTES = 64 * 1024
_RECONNECT_S = 0.5
_CONNECT_TIMEOUT_S = 5.0
_RECONNECT_TIMEOUT_S = 1.0
# A vehicle that stops reading: beyond this much unsent data, frames are dropped and counted
# (as a blocking send that timed out used to drop them) instead of piling up without bound.
MAX_WRITE_BUFFER_BYTES = 256 * 1024


Receiver = Callable[[Message | None], None]
"""Called on the loop thread with each message received, and with ``None`` once the link
closes. It must not raise."""


Tap = Callable[[bytes | memoryview], bool]
"""Offered the bytes of each socket read (or datagram) that starts on a frame boundary, on the
loop thread, before they are parsed; returns True if it took them, which then reach neither
the parser nor the receiver. The bytes may be a view of the link's read buffer: copy what is
kept. It must not raise."""


class Link(Protocol):
    """A bidirectional MAVLink pipe. ``recv`` raises :class:`LinkError` once closed."""

    @property
    def name(self) -> str: ...

    def send(self, msg: Message) -> bytes:
        """Pack and send one message; returns the frame's bytes (for mirroring)."""
        ...

    async def recv(self) -> Message: ...

    def set_receiver(self, receiver: Receiver | None) -> None:
        """Hand every message from now on to ``receiver`` instead of :meth:`recv` (those
        already waiting first); ``None`` goes back to :meth:`recv`."""
        ...

    def set_tap(self, tap: Tap | None) -> None:
        """Offer received bytes to ``tap`` first (see :data:`Tap`); ``None``: no tap. A
        signed link never offers them: each frame's signature is the parser's to check."""
        ...

    def close(self) -> None: ...


class _Closed:
    """Put on a link's queue to wake a waiting ``recv`` when the link closes."""


_CLOSED = _Closed()


class _Inbox:
    """Where a link's received messages go: the queue :meth:`get` reads, or the receiver.

    A receiver is called as each message is parsed, in the same loop callback that read the
    bytes (``defer=False``, a socket's), or from a loop callback of its own (``defer=True``:
    a :class:`FakeLink` delivers inside its peer's ``send``, where a reply sent at once would
    re-enter the sender).
    """

    def __init__(self, name: str, *, defer: bool) -> None:
        self._name = name
        self._defer = defer
        self._queue: asyncio.Queue[Message | _Closed] = asyncio.Queue()
        self._receiver: Receiver | None = None
        self._loop: asyncio.AbstractEventLoop | None = None

    def put(self, msg: Message, *, now: bool = False) -> None:
        """Deliver ``msg``; ``now``: never deferred (the caller is a loop callback already)."""
        receiver = self._receiver
        if receiver is None:
            self._queue.put_nowait(msg)
        elif self._defer and not now and self._loop is not None:
            self._loop.call_soon(receiver, msg)
        else:
            receiver(msg)

    def later(self, callback: Callable[[bytes], None], data: bytes) -> bool:
        """Run ``callback(data)`` from a loop callback of its own, in order with deferred
        messages; False if there is no receiver's loop to run it on."""
        if self._receiver is None or self._loop is None:
            return False
        self._loop.call_soon(callback, data)
        return True

    def close(self) -> None:
        self._queue.put_nowait(_CLOSED)
        receiver = self._receiver
        if receiver is not None:
            if self._defer and self._loop is not None:
                self._loop.call_soon(receiver, None)
            else:
                receiver(None)

    def set_receiver(self, receiver: Receiver | None) -> None:
        self._receiver = receiver
        if receiver is None:
            return
        self._loop = asyncio.get_running_loop()
        while not self._queue.empty():
            msg = self._queue.get_nowait()
            if isinstance(msg, _Closed):
                self._queue.put_nowait(msg)  # recv() keeps failing
                receiver(None)
                return
            receiver(msg)

    async def get(self) -> Message:
        msg = await self._queue.get()
        if isinstance(msg, _Closed):
            self._queue.put_nowait(msg)  # wake any other waiter too
            raise LinkError(connection=self._name, reason="the link is closed")
        return msg


class _Stream(asyncio.BufferedProtocol):
    """The TCP connection's callbacks, on the loop thread.

    A buffered protocol: the transport reads into one buffer kept for the connection's life.
    A plain :class:`asyncio.Protocol` gets each read as a new ``bytes`` that asyncio's
    selector transport allocates at 256 KiB and shrinks to what arrived; glibc serves an
    allocation that large with ``mmap``, so every read cost ``mmap``, ``mremap`` and ``munmap``
    besides the ``recv`` (strace), about 10 us per read here, more than the rest of the reply
    to a MISSION_REQUEST (``BENCHMARKS.md``, "Mission upload").
    """

    def __init__(self, link: MavlinkLink) -> None:
        self._link = link
        self._view = memoryview(bytearray(_READ_BYTES))

    def get_buffer(self, sizehint: int) -> memoryview:
        return self._view

    def buffer_updated(self, nbytes: int) -> None:
        # FrameReader copies what it keeps: a view of the buffer is enough (no bytes made).
        self._link._received(self._view[:nbytes])

    def connection_lost(self, exc: Exception | None) -> None:
        self._link._lost(self)


class _Datagrams(asyncio.DatagramProtocol):
    """The UDP socket's callbacks, on the loop thread."""

    def __init__(self, link: MavlinkLink) -> None:
        self._link = link

    def datagram_received(self, data: bytes, addr: tuple[str | Any, int]) -> None:
        if self._link.connection.kind == "udpin":
            self._link._peer = addr  # answer whoever spoke last, as pymavlink's udpin does
        self._link._received(data)

    def error_received(self, exc: Exception) -> None:
        # ICMP port unreachable for a udpout vehicle that is not up yet: keep sending.
        pass


class MavlinkLink:
    """A link over a TCP, UDP or serial connection (see :func:`parse_connection`).

    Use as a context manager: ``async with MavlinkLink("tcp:127.0.0.1:5760") as link``.
    A TCP link reconnects by itself when the vehicle drops the connection. The link belongs to
    the loop it was opened on: send, recv and close it there.

    ``decode`` names the message types to decode (``None``: every one); any other frame comes
    as a :class:`~gcs.link.RawFrame`, its header and bytes only (see :mod:`gcs.link._frames`).
    """

    def __init__(
        self,
        connection: str,
        *,
        signing_key: bytes | None = None,
        system: int = GCS_SYSTEM_ID,
        component: int = GCS_COMPONENT_ID,
        decode: Collection[str] | None = None,
    ) -> None:
        self.connection: Connection = parse_connection(connection)
        self._tcp = self.connection.kind == "tcp"
        self._mav = new_mavlink(system=system, component=component)
        self._parser = new_mavlink(system=system, component=component)
        self._signed = signing_key is not None
        self.frames_refused: dict[str, int] = {}  # by reason, when signing is on
        if signing_key is not None:
            # With a key, only the vehicle's correctly signed, fresh frames are telemetry:
            # unsigned, badly signed and replayed frames are dropped and counted.
            enable_signing(self._mav, signing_key)
            enable_signing(self._parser, signing_key, on_reject=self._refused)
        self._reader = FrameReader(self._parser, decode=decode)
        self._inbox = _Inbox(self.connection.text, defer=False)
        self._tap: Tap | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._transport: asyncio.BaseTransport | None = None  # None while TCP reconnects
        self._stream: _Stream | None = None  # the TCP connection now in use
        self._reconnecting: asyncio.Task[None] | None = None
        self._peer: tuple[str | Any, int] | None = None  # where UDP frames go
        self._batch: list[bytes] | None = None  # TCP frames sent while one read is handled
        # Serial only: the reader thread and its stop flag.
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._serial: Any = None
        self._closed = False
        self.bytes_sent = 0
        self.bytes_received = 0
        self.frames_tapped = 0  # reads the tap took (each one frame, answered unparsed)
        self.frames_dropped = 0  # sends while the link was down (or the vehicle not reading)

    @property
    def name(self) -> str:
        return self.connection.text

    def _refused(self, reason: str) -> None:
        self.frames_refused[reason] = self.frames_refused.get(reason, 0) + 1

    async def open(self) -> Self:
        """Open the connection (and, for serial, start the reader thread); raises
        :class:`LinkError`."""
        self._loop = loop = asyncio.get_running_loop()
        c = self.connection
        try:
            if c.kind == "tcp":
                async with asyncio.timeout(_CONNECT_TIMEOUT_S):
                    await self._connect_tcp()
            elif c.kind == "udpin":
                self._transport, _ = await loop.create_datagram_endpoint(
                    lambda: _Datagrams(self), local_addr=(c.host, c.port)
                )
            elif c.kind == "udpout":
                self._transport, _ = await loop.create_datagram_endpoint(
                    lambda: _Datagrams(self),
                    local_addr=("127.0.0.1" if c.host == "127.0.0.1" else "0.0.0.0", 0),
                )
                self._peer = (c.host, c.port)
            else:
                await asyncio.to_thread(self._open_serial)
                self._thread = threading.Thread(
                    target=self._read_serial, name=f"mavlink-reader {self.name}", daemon=True
                )
                self._thread.start()
        except (OSError, ValueError, TimeoutError) as exc:
            reason = str(exc) or f"no connection within {_CONNECT_TIMEOUT_S:g} s"
            raise LinkError(connection=c.text, reason=reason) from None
        return self

    async def __aenter__(self) -> Self:
        return await self.open()

    async def __aexit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self._thread is not None:
            await asyncio.to_thread(self.close)  # joins the serial reader thread
        else:
            self.close()
        # Let the transport's connection_lost run before the loop may close.
        await asyncio.sleep(0)

    # -- sockets: the loop reads -------------------------------------------------------------

    async def _connect_tcp(self) -> None:
        assert self._loop is not None
        c = self.connection
        # asyncio's TCP transports set TCP_NODELAY: each frame goes out as it is written.
        transport, stream = await self._loop.create_connection(
            lambda: _Stream(self), c.host, c.port
        )
        if self._closed:
            transport.close()
            return
        self._transport, self._stream = transport, stream

    def _lost(self, stream: _Stream) -> None:
        if stream is not self._stream:
            return
        self._transport, self._stream = None, None
        if not self._closed and self._loop is not None and not self._loop.is_closed():
            self._reconnecting = self._loop.create_task(self._reconnect())

    async def _reconnect(self) -> None:
        while not self._closed:
            await asyncio.sleep(_RECONNECT_S)
            try:
                async with asyncio.timeout(_RECONNECT_TIMEOUT_S):
                    await self._connect_tcp()
                return
            except (OSError, TimeoutError):
                continue

    def _received(self, data: bytes | memoryview) -> None:
        self.bytes_received += len(data)
        tap = self._tap
        if tap is not None and not self._reader.pending and tap(data):
            self.frames_tapped += 1
            return
        msgs = self._parse(data)
        if len(msgs) < 2 or not self._tcp:
            for msg in msgs:
                self._inbox.put(msg)
            return
        # Several frames in one read (a download's items come in bursts): the replies the
        # receiver sends meanwhile go out in one write, one segment for the vehicle to read.
        self._batch = []
        try:
            for msg in msgs:
                self._inbox.put(msg)
        finally:
            batch, self._batch = self._batch, None
            if batch and not self._write(b"".join(batch)):
                self.frames_dropped += len(batch) - 1  # _write counted one
                self.bytes_sent -= sum(len(frame) for frame in batch)

    def _parse(self, data: bytes | memoryview) -> list[Message]:
        return self._reader.feed(data)

    # -- serial: the reader thread -------------------------------------------------------------

    def _open_serial(self) -> None:
        import serial

        c = self.connection
        self._serial = serial.Serial(c.device, c.baud, timeout=_READ_TIMEOUT_S)

    def _read_serial(self) -> None:
        port = self._serial
        while not self._stop.is_set():
            try:
                # read(n) would wait for n bytes or the timeout: take one, then what is there.
                first = port.read(1)
                data = bytes(first + port.read(port.in_waiting)) if first else b""
            except (OSError, ValueError):  # the port went away, or closed under us
                if self._stop.wait(_READ_TIMEOUT_S):
                    return
                continue
            if not data:
                continue
            self.bytes_received += len(data)
            msgs = self._parse(data)
            loop = self._loop
            if loop is None or loop.is_closed():
                return
            for msg in msgs:
                with contextlib.suppress(RuntimeError):  # the loop closed under us
                    loop.call_soon_threadsafe(self._inbox.put, msg)

    # -- the loop side -------------------------------------------------------------------------

    def send(self, msg: Message) -> bytes:
        if self._signed:
            refresh_signing_clock(self._mav)
        buf = bytes(msg.pack(self._mav))
        self._mav.seq = (self._mav.seq + 1) % 256
        if self._tcp:
            # Sent whole, or dropped and counted by _write (the batch's write, for a batch).
            if self._batch is not None:
                self._batch.append(buf)
            elif not self._write(buf):
                return buf
        elif self._serial is not None:
            try:
                self._serial.write(buf)
            except (OSError, ValueError):
                self.frames_dropped += 1
                return buf
        else:
            transport = self._transport
            if transport is None or transport.is_closing() or self._peer is None:
                self.frames_dropped += 1
                return buf
            # asyncio's datagram transport is not a DatagramTransport subclass in 3.11.
            transport.sendto(buf, self._peer)  # type: ignore[attr-defined]
        self.bytes_sent += len(buf)
        return buf

    def _write(self, data: bytes) -> bool:
        """Hand ``data`` to the TCP transport; False (and counted) if it was dropped."""
        transport = self._transport
        if transport is None or transport.is_closing():
            self.frames_dropped += 1
            return False
        assert isinstance(transport, asyncio.WriteTransport)
        if transport.get_write_buffer_size() > MAX_WRITE_BUFFER_BYTES:
            self.frames_dropped += 1
            return False
        transport.write(data)
        return True

    async def recv(self) -> Message:
        if self._closed:
            raise LinkError(connection=self.name, reason="the link is closed")
        return await self._inbox.get()

    def set_receiver(self, receiver: Receiver | None) -> None:
        self._inbox.set_receiver(receiver)

    def set_tap(self, tap: Tap | None) -> None:
        # Offered by the socket callbacks only: a serial link's bytes arrive on its reader
        # thread, where no tap may run.
        if not self._signed:
            self._tap = tap

    def close(self) -> None:
        """Stop reading and close the connection. Safe to call more than once."""
        if self._closed:
            return
        self._closed = True
        loop = self._loop
        if loop is not None and not loop.is_closed():
            # Transports belong to their loop: closed there, whichever thread calls this.
            try:
                here = asyncio.get_running_loop()
            except RuntimeError:
                here = None
            if here is loop:
                self._close_sockets()
            else:
                with contextlib.suppress(RuntimeError):
                    loop.call_soon_threadsafe(self._close_sockets)
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=2.0)
        if self._serial is not None:
            self._serial.close()
        if loop is not None and not loop.is_closed():
            with contextlib.suppress(RuntimeError):
                loop.call_soon_threadsafe(self._inbox.close)

    def _close_sockets(self) -> None:
        if self._reconnecting is not None:
            self._reconnecting.cancel()
        transport = self._transport
        if transport is not None:
            self._transport, self._stream = None, None
            if isinstance(transport, asyncio.WriteTransport) and transport.get_write_buffer_size():
                # A backlog means the vehicle stopped reading: close() would wait for it to
                # drain (and keep the socket open past the loop); drop it.
                transport.abort()
            else:
                transport.close()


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
        self._reader = FrameReader(new_mavlink(system=system, component=component))
        self._inbox = _Inbox(name, defer=True)
        self._tap: Tap | None = None
        self._peer: FakeLink | None = None
        self._loss, self._duplicate = loss, duplicate
        self._rng = rng if rng is not None else random.Random(0)
        self._closed = False
        self.sent = 0
        self.dropped = 0
        self.frames_tapped = 0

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
            peer._arrive(buf)
        return buf

    def _arrive(self, frame: bytes) -> None:
        # Delivered from a loop callback, as the socket's bytes are (see _Inbox): the tap
        # first, then the parser.
        tapped = self._tap is not None and not self._reader.pending
        if tapped and self._inbox.later(self._offer, frame):
            return
        for parsed in self._reader.feed(frame):
            self._inbox.put(parsed)

    def _offer(self, frame: bytes) -> None:
        tap = self._tap
        if tap is not None and tap(frame):
            self.frames_tapped += 1
            return
        for parsed in self._reader.feed(frame):
            self._inbox.put(parsed, now=True)

    async def recv(self) -> Message:
        if self._closed:
            raise LinkError(connection=self.name, reason="the link is closed")
        return await self._inbox.get()

    def set_receiver(self, receiver: Receiver | None) -> None:
        self._inbox.set_receiver(receiver)

    def set_tap(self, tap: Tap | None) -> None:
        self._tap = tap

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._inbox.close()
