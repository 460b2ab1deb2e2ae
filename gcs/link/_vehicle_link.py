"""One vehicle over one link: tracking, commands and mission transfers.

:class:`MavlinkVehicle` implements :class:`gcs.VehicleControl`. It runs three tasks in an
``asyncio.TaskGroup`` while open: the receiver (every message from the link updates the
tracked :class:`~gcs.VehicleState` and reaches whoever waits for it), ground control's
HEARTBEAT at 1 Hz, and the watchdog that marks the vehicle ``lost`` after 3 s of silence (it
becomes ``ok`` again with the next message it sends).

The ArduPilot habits it handles (Rover 4.7 SITL, as the issue measured them): SET_MODE is
confirmed by the next HEARTBEAT showing the mode (a COMMAND_ACK for it is optional); arming is
refused for tens of seconds after boot with the reason only in a STATUSTEXT, so :meth:`arm`
retries while that reason is a transient one, until its deadline.
"""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import logging
import math
import re
import struct
from collections.abc import AsyncIterator, Callable, Iterator, Sequence
from types import TracebackType
from typing import TYPE_CHECKING, Any, Literal, Self

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from gcs._errors import CommandError, LinkError, MissionTransferError
from gcs._vehicle import (
    ItemReached,
    StateChanged,
    StatusText,
    VehicleControl,
    VehicleEvent,
    VehicleState,
)
from gcs.link import _codec
from gcs.link._codec import Message
from gcs.link._frames import read_mission_request
from gcs.link._link import Link, MavlinkLink
from gcs.link._messages import Outgoing, SendItem
from gcs.link._mission_protocol import (
    DEFAULT_MAX_RETRIES,
    Clear,
    Download,
    SetCurrent,
    Transfer,
    Upload,
)
from gcs.link._modes import mode_name, mode_number
from gcs.link._rtt import RttEstimator
from missions import (
    ItemInt,
    MissionItem,
    MissionItemError,
    MissionType,
    Pump,
    RelayPump,
    from_item_int,
    to_item_int,
)

# The message types ground control reads (tracking, commands, the mission protocol, the RTT
# probe): a link opened by :func:`connect` decodes only these; every other frame is mirrored
# from its bytes without being decoded (see gcs.link._frames).
DECODED_MESSAGES = frozenset(
    {
        "HEARTBEAT",
        "GLOBAL_POSITION_INT",
        "SYS_STATUS",
        "BATTERY_STATUS",
        "TIMESYNC",
        "STATUSTEXT",
        "COMMAND_ACK",
        "MISSION_CURRENT",
        "MISSION_ITEM_REACHED",
        "MISSION_REQUEST",
        "MISSION_REQUEST_INT",
        "MISSION_ACK",
        "MISSION_COUNT",
        "MISSION_ITEM",
        "MISSION_ITEM_INT",
    }
)

Direction = Literal["rx", "tx"]
FrameCallback = Callable[[Direction, int, bytes], None]
"""Called with every frame sent or received: direction, the vehicle's system id, the bytes."""

LOST_AFTER_S = 3.0
HEARTBEAT_PERIOD_S = 1.0
log = logging.getLogger(__name__)

# At 30 % loss each way one try gets its ACK back about half the time: 6 tries still failed
# about 2 % of commands (seen in CI); 13 fail about 1 in 6,000. A repeat is harmless, the
# vehicle answers it from its last result (the confirmation count says it is a repeat).
COMMAND_RETRIES = 12
# Whole uploads started over when the vehicle cancels one for silence (a lossy radio).
UPLOAD_ATTEMPTS = 3
MIN_COMMAND_TIMEOUT_S = 0.5
# SET_MODE is confirmed by a HEARTBEAT, and those come at 1 Hz: wait a little longer.
MODE_TIMEOUT_S = 1.5
ARM_RETRY_S = 1.0

_MAV_TYPE_GCS = 6
_MAV_AUTOPILOT_INVALID = 8
_MAV_MODE_FLAG_SAFETY_ARMED = 128
_MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1
_MAV_CMD_MISSION_START = 300
_MAV_CMD_COMPONENT_ARM_DISARM = 400
_SET_MODE_MSG_ID = 11  # ArduPilot acknowledges SET_MODE with a COMMAND_ACK for this id

MAV_RESULTS = {
    0: "ACCEPTED",
    1: "TEMPORARILY_REJECTED",
    2: "DENIED",
    3: "UNSUPPORTED",
    4: "FAILED",
    5: "IN_PROGRESS",
    6: "CANCELLED",
    7: "COMMAND_LONG_ONLY",
    8: "COMMAND_INT_ONLY",
    9: "COMMAND_UNSUPPORTED_MAV_FRAME",
}
# A refusal to arm that goes away by itself: the estimator, GPS or home are not ready yet.
TRANSIENT_ARMING = re.compile(
    r"position estimate|ekf|ahrs|gps|not ready|waiting|initialis|home|gyros|accels",
    re.IGNORECASE,
)


def result_name(result: int) -> str:
    """The MAV_RESULT name of a COMMAND_ACK result.

    >>> result_name(4)
    'FAILED'
    """
    return MAV_RESULTS.get(result, f"UNKNOWN_{result}")


def _f32(value: float) -> float:
    """``value`` as the wire carries it (a float32), so read-back comparisons are exact."""
    return float(struct.unpack("<f", struct.pack("<f", value))[0])


def _same(a: float, b: float) -> bool:
    fa, fb = _f32(a), _f32(b)
    return fa == fb or (math.isnan(fa) and math.isnan(fb))


def compare_items(sent: Sequence[ItemInt], got: Sequence[ItemInt], *, skip_home: bool) -> str:
    """The first difference between an uploaded mission and its read-back, or ``""``.

    ``skip_home`` ignores item 0 of a MISSION: ArduPilot keeps its home position there and
    reports its own, whatever was uploaded.
    """
    if len(sent) != len(got):
        return f"the vehicle holds {len(got)} items, {len(sent)} were uploaded"
    for a, b in zip(sent, got, strict=True):
        if skip_home and a.seq == 0:
            continue
        for name in ("command", "frame", "x", "y", "autocontinue"):
            if getattr(a, name) != getattr(b, name):
                return f"item {a.seq}: {name} is {getattr(b, name)}, uploaded {getattr(a, name)}"
        for name in ("param1", "param2", "param3", "param4", "z"):
            if not _same(getattr(a, name), getattr(b, name)):
                return f"item {a.seq}: {name} is {getattr(b, name)}, uploaded {getattr(a, name)}"
    return ""


class EventStream:
    """An async iterator over a vehicle's events, subscribed from its creation."""

    def __init__(self, subscribers: set[asyncio.Queue[VehicleEvent]]) -> None:
        self._subscribers = subscribers
        self._queue: asyncio.Queue[VehicleEvent] = asyncio.Queue()
        subscribers.add(self._queue)

    def __aiter__(self) -> Self:
        return self

    async def __anext__(self) -> VehicleEvent:
        if self._queue not in self._subscribers:
            raise StopAsyncIteration
        return await self._queue.get()

    async def aclose(self) -> None:
        """Stop receiving; safe to call more than once."""
        self._subscribers.discard(self._queue)


class MavlinkVehicle:
    """A vehicle reached over ``link`` (the first autopilot heard, or system ``sysid``).

    Use as an async context manager; :func:`connect` opens the link and waits for the first
    HEARTBEAT.
    """

    def __init__(
        self,
        link: Link,
        *,
        sysid: int | None = None,
        on_frame: FrameCallback | None = None,
        pump: Pump | None = None,
        rtt: RttEstimator | None = None,
        max_retries: int = DEFAULT_MAX_RETRIES,
        lost_after_s: float = LOST_AFTER_S,
        heartbeat_period_s: float = HEARTBEAT_PERIOD_S,
    ) -> None:
        self.link = link
        self._sysid = sysid
        self._compid = 1
        self._on_frame = on_frame
        self._pump: Pump = pump if pump is not None else RelayPump()
        self.rtt = rtt if rtt is not None else RttEstimator()
        self.max_retries = max_retries
        self._lost_after_s = lost_after_s
        self._heartbeat_period_s = heartbeat_period_s
        self._state = VehicleState(sysid=sysid or 0)
        self._last_heard_s: float | None = None
        self._tracked = False  # the state shows link "ok" and the sysid (see _track)
        # State changes not yet folded into _state, and whether _state holds changes no
        # StateChanged has announced yet (see _set).
        self._pending: dict[str, object] = {}
        self._unannounced = False
        self._flush_due = False
        self._loop: asyncio.AbstractEventLoop | None = None
        self._subs: set[asyncio.Queue[Message]] = set()
        # The running transfers' handlers, called with each message and the time it came; and
        # a running upload's answer to a request read straight from the link's bytes (_run).
        self._handlers: tuple[Callable[[Message, float], None], ...] = ()
        self._answer: Callable[[tuple[int, int, int], bytes | memoryview, float], None] | None = (
            None
        )
        self._event_subs: set[asyncio.Queue[VehicleEvent]] = set()
        self._heard = asyncio.Event()
        self._mission_lock = asyncio.Lock()
        self._tasks: asyncio.TaskGroup | None = None
        self._running: list[asyncio.Task[None]] = []
        self.statustexts: list[StatusText] = []
        self._pings: dict[int, float] = {}  # TIMESYNC ts1 -> sent at (s)
        self._settle: dict[MissionType, float] = {}  # see Upload and _Transfer.stale_until

    # -- lifetime ------------------------------------------------------------------------------

    async def __aenter__(self) -> Self:
        self._loop = asyncio.get_running_loop()
        self._tasks = asyncio.TaskGroup()
        await self._tasks.__aenter__()
        self._running = [
            self._tasks.create_task(self._receive()),
            self._tasks.create_task(self._heartbeat()),
            self._tasks.create_task(self._watchdog()),
        ]
        return self

    async def __aexit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        for task in self._running:
            task.cancel()
        if self._tasks is not None:
            tasks, self._tasks = self._tasks, None
            # The body's own exception propagates as it is; handing it to the TaskGroup would
            # wrap it in an ExceptionGroup that every caller would have to unpack.
            await tasks.__aexit__(None, None, None)

    async def wait_heartbeat(self, timeout_s: float) -> None:
        """Wait until the vehicle has been heard; :class:`LinkError` after ``timeout_s``."""
        try:
            async with asyncio.timeout(timeout_s):
                await self._heard.wait()
        except TimeoutError:
            raise LinkError(
                connection=self.link.name, reason=f"no vehicle HEARTBEAT within {timeout_s:g} s"
            ) from None

    async def measure_rtt(self, *, count: int = 3, timeout_s: float = 1.0) -> None:
        """Time a few TIMESYNC round trips, so the first transfer already has a measured
        timeout; a vehicle that does not answer leaves the spec's default in place."""
        loop = asyncio.get_running_loop()
        give_up = loop.time() + timeout_s
        before = self.rtt.samples
        for _ in range(count):
            self.ping()
            while self.rtt.samples == before and loop.time() < give_up:
                await asyncio.sleep(0.005)
            before = self.rtt.samples

    # -- what the caller sees ------------------------------------------------------------------

    @property
    def state(self) -> VehicleState:
        self._fold()
        if self._state.last_heard_s != self._last_heard_s:
            self._state = dataclasses.replace(self._state, last_heard_s=self._last_heard_s)
        return self._state

    @property
    def sysid(self) -> int | None:
        return self._sysid

    def events(self) -> EventStream:
        """Events from now on (the subscription starts with this call, not with the first
        ``__anext__``, so nothing between the two is missed); ``aclose()`` ends it."""
        return EventStream(self._event_subs)

    # -- the tasks -----------------------------------------------------------------------------

    async def _receive(self) -> None:
        """Take every message as the link parses it (no queue, no task switch between the
        bytes arriving and a mission transfer's reply going out), until the link closes."""
        loop = asyncio.get_running_loop()
        ended: asyncio.Future[None] = loop.create_future()

        def receive(msg: Message | None) -> None:
            if ended.done():
                return
            if msg is None:
                ended.set_result(None)
                return
            try:
                self._dispatch(msg, loop.time())
            except Exception as exc:  # fails the task group, as a failing task would
                ended.set_exception(exc)

        def tap(data: bytes | memoryview) -> bool:
            # The bytes of one read, before any parsing: a running upload's request takes the
            # short way (see _run); anything else, or a request someone else waits for too,
            # goes to the parser and receive().
            answer = self._answer
            if answer is None or ended.done() or self._subs or len(self._handlers) != 1:
                return False
            request = read_mission_request(data)
            if request is None or request[0] != self._sysid:
                return False
            try:
                answer(request, data, loop.time())
            except Exception as exc:  # as in receive()
                ended.set_exception(exc)
            return True

        self.link.set_receiver(receive)
        self.link.set_tap(tap)
        try:
            await ended
        finally:
            self.link.set_tap(None)
            self.link.set_receiver(None)

    def _dispatch(self, msg: Message, now: float) -> None:
        src = msg.get_srcSystem()
        if self._on_frame is not None:
            self._on_frame("rx", src, bytes(msg.get_msgbuf()))
        if self._sysid is None and self._is_autopilot_heartbeat(msg):
            self._sysid, self._compid = src, msg.get_srcComponent()
        if src != self._sysid:
            return
        # A running transfer first: its reply goes out before the bookkeeping is done.
        for handler in self._handlers:
            handler(msg, now)
        self._track(msg, now)
        for queue in self._subs:
            queue.put_nowait(msg)

    @staticmethod
    def _is_autopilot_heartbeat(msg: Message) -> bool:
        return bool(
            msg.get_type() == "HEARTBEAT"
            and msg.type != _MAV_TYPE_GCS
            and msg.autopilot != _MAV_AUTOPILOT_INVALID
        )

    async def _heartbeat(self) -> None:
        while True:
            self._send(
                mavlink2.MAVLink_heartbeat_message(
                    _MAV_TYPE_GCS, _MAV_AUTOPILOT_INVALID, 0, 0, 0, 3
                )
            )
            if self._sysid is not None:
                self.ping()
            await asyncio.sleep(self._heartbeat_period_s)

    def ping(self) -> None:
        """Send a TIMESYNC request; its reply (ArduPilot answers every one) times the round
        trip for :attr:`rtt`. ``ts1`` is our monotonic clock in ns, echoed back unchanged."""
        now_ns = int(asyncio.get_running_loop().time() * 1e9)
        self._pings[now_ns] = now_ns / 1e9
        while len(self._pings) > 16:
            del self._pings[next(iter(self._pings))]
        self._send(mavlink2.MAVLink_timesync_message(0, now_ns))

    async def _watchdog(self) -> None:
        loop = asyncio.get_running_loop()
        while True:
            await asyncio.sleep(min(0.25, self._lost_after_s / 4))
            heard = self._last_heard_s
            if (
                heard is not None
                and self._state.link == "ok"
                and loop.time() - heard > self._lost_after_s
            ):
                self._set("link", "lost")
                self._tracked = False

    # -- tracking ------------------------------------------------------------------------------

    def _heard_at(self, now: float) -> None:
        # The time heard is kept aside (folded in when the state is read).
        self._last_heard_s = now
        if not self._tracked:  # once, not per message: only the watchdog changes them back
            self._tracked = True
            self._set("link", "ok")
            self._set("sysid", self._sysid)

    def _track(self, msg: Message, now: float) -> None:
        # Every message passes here; a field is touched only when its message says something
        # new.
        self._heard_at(now)
        set_ = self._set
        kind = msg.get_type()
        if kind == "HEARTBEAT" and msg.get_srcComponent() == self._compid:
            set_("mode", mode_name(msg.custom_mode))
            set_("armed", bool(msg.base_mode & _MAV_MODE_FLAG_SAFETY_ARMED))
            self._heard.set()
        elif kind == "GLOBAL_POSITION_INT":
            set_("lat_deg", msg.lat / 1e7)
            set_("lon_deg", msg.lon / 1e7)
            if msg.hdg != 65535:
                set_("heading_deg", msg.hdg / 100.0)
            set_("speed_m_s", math.hypot(msg.vx, msg.vy) / 100.0)
        elif (kind == "SYS_STATUS" and msg.battery_remaining >= 0) or (
            kind == "BATTERY_STATUS" and msg.battery_remaining >= 0
        ):
            set_("battery_pct", float(msg.battery_remaining))
        elif kind == "MISSION_CURRENT":
            set_("mission_seq", msg.seq)
            if msg.total not in (0, 65535):
                set_("mission_total", msg.total)
        elif kind == "TIMESYNC" and msg.tc1 != 0:
            sent_at = self._pings.pop(msg.ts1, None)
            if sent_at is not None:
                self.rtt.sample(now - sent_at)
        elif kind == "MISSION_ITEM_REACHED":
            self._emit(ItemReached(sysid=msg.get_srcSystem(), seq=msg.seq))
        elif kind == "STATUSTEXT":
            text = StatusText(
                sysid=msg.get_srcSystem(),
                severity=msg.severity,
                text=str(msg.text).rstrip("\x00"),
            )
            self.statustexts.append(text)
            del self.statustexts[:-50]
            self._emit(text)

    def _update(self, **changes: object) -> None:
        for name, value in changes.items():
            self._set(name, value)

    def _set(self, name: str, value: object) -> None:
        """Change one field of the state, announced by one StateChanged per loop turn.

        A telemetry burst (the frames of one socket read) moves the position, the speed and
        the battery several times; each change used to build a new state and a StateChanged,
        which ground control then published on ``gcs/vehicles/<sysid>``. Now the changes wait
        in ``_pending`` and one callback, after the burst, builds the state once and announces
        it. Reading :attr:`state` always sees every change; another event (an item reached, a
        STATUSTEXT) first announces the changes before it, so events keep their order.
        """
        pending = self._pending
        if (pending[name] if name in pending else getattr(self._state, name)) == value:
            return
        pending[name] = value
        if not self._flush_due:
            self._flush_due = True
            if self._loop is not None and not self._loop.is_closed():
                self._loop.call_soon(self._flush)
            else:
                self._flush()

    def _fold(self) -> None:
        pending = self._pending
        if not pending:
            return
        old = self._state
        changed = {name: value for name, value in pending.items() if getattr(old, name) != value}
        pending.clear()
        if changed:
            self._state = dataclasses.replace(old, **changed)  # type: ignore[arg-type]
            self._unannounced = True

    def _flush(self) -> None:
        self._flush_due = False
        self._fold()
        if self._unannounced:
            self._unannounced = False
            event = StateChanged(state=self.state)
            for queue in self._event_subs:
                queue.put_nowait(event)

    def _emit(self, event: VehicleEvent) -> None:
        self._flush()
        for queue in self._event_subs:
            queue.put_nowait(event)

    # -- sending -------------------------------------------------------------------------------

    def _send(self, msg: Message) -> None:
        data = self.link.send(msg)
        if self._on_frame is not None:
            self._on_frame("tx", self._sysid or 0, data)

    def _target(self) -> tuple[int, int]:
        if self._sysid is None:
            raise LinkError(connection=self.link.name, reason="no vehicle heard yet")
        return self._sysid, self._compid

    @contextlib.contextmanager
    def _subscription(self) -> Iterator[asyncio.Queue[Message]]:
        queue: asyncio.Queue[Message] = asyncio.Queue()
        self._subs.add(queue)
        try:
            yield queue
        finally:
            self._subs.discard(queue)

    # -- mission transfers ---------------------------------------------------------------------

    async def _run(self, machine: Transfer) -> None:
        """Drive one state machine to its end over the link.

        The link hands each message to :meth:`_receive`'s receiver as it is parsed, which
        calls the handler at once, and the machine's deadline is a loop timer: a reply is
        written in the same loop callback that read its request, with no queue, task switch
        or thread between.
        """
        loop = asyncio.get_running_loop()
        target = self._target()
        done: asyncio.Future[None] = loop.create_future()
        timer: asyncio.TimerHandle | None = None
        armed_for: float | None = None
        # An upload's items, each packed once (PackedItem): a send writes only header and CRC.
        packed = (
            [_codec.PackedItem(item, *target) for item in machine.items]
            if isinstance(machine, Upload)
            else []
        )

        def send_and_rearm(outs: list[Outgoing]) -> None:
            nonlocal timer, armed_for
            for out in outs:
                if isinstance(out, SendItem) and packed:
                    self._send(packed[out.item.seq])
                else:
                    self._send(_codec.encode(out, *target))
            if machine.finished:
                if not done.done():
                    done.set_result(None)
                return
            deadline = machine.deadline
            assert deadline is not None
            # Each answer moves the deadline a little later; a timer already set for an
            # earlier time stays (it finds the deadline not reached and sets itself again), so
            # a clean link costs one timer per timeout period instead of one per item.
            if armed_for is None or deadline < armed_for:
                if timer is not None:
                    timer.cancel()
                armed_for = deadline
                timer = loop.call_at(armed_for, on_timer)

        def on_timer() -> None:
            nonlocal armed_for
            armed_for = None
            if not machine.finished:
                send_and_rearm(machine.on_timeout(loop.time()))

        def on_message(msg: Message, now: float) -> None:
            if machine.finished:
                return
            incoming = _codec.decode(msg)
            if incoming is not None:
                send_and_rearm(machine.on_message(incoming, now))

        def on_request(
            request: tuple[int, int, int], frame: bytes | memoryview, now: float
        ) -> None:
            # What _dispatch and on_message do with this frame, in their order, from the
            # values read_mission_request took at fixed offsets: no message object is built.
            # The machine takes the request as on_message takes a GotRequest, and decides
            # what is sent.
            system, seq, kind = request
            if self._on_frame is not None:
                self._on_frame("rx", system, bytes(frame))  # a view of the link's buffer
            if not machine.finished:
                send_and_rearm(upload.on_request(seq, kind, now))
            self._heard_at(now)

        self._handlers += (on_message,)
        if isinstance(machine, Upload):
            upload = machine  # on_request's, typed as the Upload it is
            self._answer = on_request
        try:
            send_and_rearm(machine.start(loop.time()))
            await done
        finally:
            self._handlers = tuple(h for h in self._handlers if h is not on_message)
            if self._answer is on_request:
                self._answer = None
            if timer is not None:
                timer.cancel()
        if machine.error is not None:
            raise machine.error

    def _kw(self, mission_type: MissionType) -> dict[str, Any]:
        return {
            "rtt": self.rtt,
            "max_retries": self.max_retries,
            "stale_until": self._settle.get(mission_type, -math.inf),
        }

    async def _upload(self, items: Sequence[ItemInt], mission_type: MissionType) -> Upload:
        machine = Upload(items, mission_type, **self._kw(mission_type))
        try:
            await self._run(machine)
        finally:
            error = machine.error
            if machine.timeouts or (error is not None and error.result == "OPERATION_CANCELLED"):
                # Copies of items sent again may still be on their way, or (cancelled) the item
                # the vehicle gave up waiting for; ArduPilot will answer each with ERROR. Let
                # the next transfer of this type (the upload started over) ignore those a while.
                loop = asyncio.get_running_loop()
                self._settle[mission_type] = loop.time() + max(4 * self.rtt.rto_s, 0.5)
        return machine

    async def _download(self, mission_type: MissionType) -> list[ItemInt]:
        machine = Download(mission_type, **self._kw(mission_type))
        await self._run(machine)
        return machine.items

    def _encode(self, items: Sequence[MissionItem], mission_type: MissionType) -> list[ItemInt]:
        try:
            return [
                to_item_int(dataclasses.replace(item, mission_type=mission_type), seq)
                for seq, item in enumerate(items)
            ]
        except MissionItemError as exc:
            raise MissionTransferError(
                operation="upload",
                result="INVALID_ITEM",
                mission_type=mission_type.name.lower(),
                detail=str(exc),
            ) from None

    async def upload(
        self, items: Sequence[MissionItem], mission_type: MissionType = MissionType.MISSION
    ) -> None:
        """Upload, then verify by reading the items back (see :func:`compare_items`)."""
        mission_type = MissionType(mission_type)
        wire = self._encode(items, mission_type)
        async with self._mission_lock:
            for attempt in range(UPLOAD_ATTEMPTS):
                try:
                    await self._upload(wire, mission_type)
                    break
                except MissionTransferError as exc:
                    # The vehicle gave up waiting (its 8 s without an item, lost to the radio):
                    # the link's fault, not a refusal. Its store is unchanged; start over.
                    if exc.result != "OPERATION_CANCELLED" or attempt == UPLOAD_ATTEMPTS - 1:
                        raise
                    log.warning("upload cancelled by the vehicle (a lossy link?); starting over")
            back = await self._download(mission_type)
        difference = compare_items(wire, back, skip_home=mission_type is MissionType.MISSION)
        if difference:
            raise MissionTransferError(
                operation="verify",
                result="MISMATCH",
                mission_type=mission_type.name.lower(),
                detail=difference,
            )
        if mission_type is MissionType.MISSION:
            self._update(mission_total=len(wire))

    async def upload_only(
        self, items: Sequence[ItemInt], mission_type: MissionType = MissionType.MISSION
    ) -> Upload:
        """Upload already-encoded items without the read-back (benchmarks time this part)."""
        async with self._mission_lock:
            machine = await self._upload(items, mission_type)
            if not machine.confirmed:
                # The vehicle's ACK was lost (see Upload): only the read-back can tell.
                back = await self._download(mission_type)
                difference = compare_items(
                    items, back, skip_home=mission_type is MissionType.MISSION
                )
                if difference:
                    raise MissionTransferError(
                        operation="upload",
                        result="UNCONFIRMED",
                        mission_type=mission_type.name.lower(),
                        detail=f"the vehicle's MISSION_ACK was lost and {difference}",
                    )
        return machine

    async def download(self, mission_type: MissionType = MissionType.MISSION) -> list[MissionItem]:
        return [from_item_int(item) for item in await self.download_raw(mission_type)]

    async def download_raw(self, mission_type: MissionType = MissionType.MISSION) -> list[ItemInt]:
        async with self._mission_lock:
            return await self._download(MissionType(mission_type))

    async def clear(self, mission_type: MissionType = MissionType.MISSION) -> None:
        mission_type = MissionType(mission_type)
        machine = Clear(mission_type, **self._kw(mission_type))
        async with self._mission_lock:
            await self._run(machine)

    async def set_current(self, seq: int) -> None:
        machine = SetCurrent(seq, **self._kw(MissionType.MISSION))
        async with self._mission_lock:
            await self._run(machine)

    # -- commands ------------------------------------------------------------------------------

    async def command(
        self, name: str, command: int, *params: float, retries: int = COMMAND_RETRIES
    ) -> None:
        """Send COMMAND_LONG ``command`` until its COMMAND_ACK arrives (``confirmation``
        counts the retries, as the command protocol asks). ACCEPTED returns, IN_PROGRESS keeps
        waiting, any other result raises :class:`CommandError` with its name and the last
        STATUSTEXT."""
        loop = asyncio.get_running_loop()
        target = self._target()
        values = [float(p) for p in params] + [0.0] * (7 - len(params))
        texts_before = len(self.statustexts)
        with self._subscription() as queue:
            for attempt in range(retries + 1):
                self._send(
                    mavlink2.MAVLink_command_long_message(*target, command, attempt, *values)
                )
                sent_at = loop.time()
                deadline = sent_at + max(self.rtt.rto_s, MIN_COMMAND_TIMEOUT_S)
                while True:
                    try:
                        async with asyncio.timeout_at(deadline):
                            msg = await queue.get()
                    except TimeoutError:
                        break
                    if msg.get_type() != "COMMAND_ACK" or msg.command != command:
                        continue
                    if attempt == 0:
                        self.rtt.sample(loop.time() - sent_at)
                    if msg.result == 0:
                        return
                    if msg.result == 5:  # IN_PROGRESS: the final ACK follows
                        deadline = loop.time() + MODE_TIMEOUT_S * 4
                        continue
                    raise CommandError(
                        command=name,
                        result=result_name(msg.result),
                        detail=self._texts_since(texts_before),
                    )
        raise CommandError(
            command=name,
            result="TIMEOUT",
            detail=f"no COMMAND_ACK after {retries + 1} tries",
        )

    async def _wait_statustext(self, index: int, timeout_s: float) -> None:
        loop = asyncio.get_running_loop()
        give_up = loop.time() + timeout_s
        while len(self.statustexts) == index and loop.time() < give_up:
            await asyncio.sleep(0.01)

    def _texts_since(self, index: int) -> str:
        return "; ".join(t.text for t in self.statustexts[index:])

    async def set_mode(self, mode: str) -> None:
        try:
            number = mode_number(mode)
        except KeyError as exc:
            raise CommandError(
                command=f"set mode {mode}", result="UNKNOWN_MODE", detail=str(exc)
            ) from None
        loop = asyncio.get_running_loop()
        target = self._target()
        name = f"set mode {mode.upper()}"
        texts_before = len(self.statustexts)
        with self._subscription() as queue:
            for _ in range(COMMAND_RETRIES + 1):
                self._send(
                    mavlink2.MAVLink_set_mode_message(
                        target[0], _MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, number
                    )
                )
                deadline = loop.time() + max(self.rtt.rto_s, MODE_TIMEOUT_S)
                while True:
                    try:
                        async with asyncio.timeout_at(deadline):
                            msg = await queue.get()
                    except TimeoutError:
                        break
                    kind = msg.get_type()
                    if kind == "HEARTBEAT" and msg.get_srcComponent() == self._compid:
                        if msg.custom_mode == number:
                            return
                    elif (
                        kind == "COMMAND_ACK"
                        and msg.command in (_SET_MODE_MSG_ID, 176)
                        and msg.result not in (0, 5)
                    ):
                        raise CommandError(
                            command=name,
                            result=result_name(msg.result),
                            detail=self._texts_since(texts_before),
                        )
        raise CommandError(
            command=name,
            result="TIMEOUT",
            detail=f"no HEARTBEAT in {mode.upper()} after {COMMAND_RETRIES + 1} tries",
        )

    async def arm(self, *, deadline_s: float = 60.0) -> None:
        loop = asyncio.get_running_loop()
        give_up = loop.time() + deadline_s
        while True:
            texts_before = len(self.statustexts)
            try:
                await self.command("arm", _MAV_CMD_COMPONENT_ARM_DISARM, 1.0)
                return
            except CommandError as exc:
                if exc.result != "TIMEOUT" and len(self.statustexts) == texts_before:
                    # The reason may follow the COMMAND_ACK: give it a moment to arrive.
                    await self._wait_statustext(texts_before, max(self.rtt.rto_s, 0.3))
                reason = self._texts_since(texts_before) or exc.detail
                transient = exc.result in ("FAILED", "TEMPORARILY_REJECTED", "DENIED") and bool(
                    TRANSIENT_ARMING.search(reason)
                )
                if not transient or loop.time() + ARM_RETRY_S > give_up:
                    raise CommandError(command="arm", result=exc.result, detail=reason) from None
            await asyncio.sleep(ARM_RETRY_S)

    async def disarm(self) -> None:
        await self.command("disarm", _MAV_CMD_COMPONENT_ARM_DISARM, 0.0)

    async def start_mission(self) -> None:
        await self.command("mission start", _MAV_CMD_MISSION_START, 0.0, 0.0)

    async def return_to_launch(self) -> None:
        """Switch to RTL mode, as MAVProxy's ``rtl`` does (Rover has no RTL command)."""
        await self.set_mode("RTL")

    async def set_pump(self, on: bool) -> None:
        """Switch the pump now, with the command the mission would use (``missions.Pump``)."""
        item = self._pump.item(on)
        await self.command(f"pump {'on' if on else 'off'}", item.command, item.param1, item.param2)


@contextlib.asynccontextmanager
async def connect(
    connection: str,
    *,
    sysid: int | None = None,
    signing_key: bytes | None = None,
    on_frame: FrameCallback | None = None,
    pump: Pump | None = None,
    timeout_s: float = 10.0,
) -> AsyncIterator[MavlinkVehicle]:
    """Open ``connection``, wait for the vehicle's HEARTBEAT, and yield the vehicle.

    Raises :class:`LinkError` if the connection cannot be opened or no vehicle speaks within
    ``timeout_s``.
    """
    async with (
        MavlinkLink(connection, signing_key=signing_key, decode=DECODED_MESSAGES) as link,
        MavlinkVehicle(link, sysid=sysid, on_frame=on_frame, pump=pump) as vehicle,
    ):
        await vehicle.wait_heartbeat(timeout_s)
        await vehicle.measure_rtt()
        yield vehicle


if TYPE_CHECKING:

    def _implements_vehicle_control(vehicle: MavlinkVehicle) -> VehicleControl:
        return vehicle  # mypy fails here if MavlinkVehicle drifts from gcs.VehicleControl
