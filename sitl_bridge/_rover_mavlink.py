"""The simulated rover's MAVLink side: a TCP server like ArduPilot SITL's SERIAL0.

Instance N listens on ``127.0.0.1:5760+10N``; any number of clients may connect (ground control,
an operator's MAVProxy, a recorder) and each gets the whole telemetry stream, at its own message
intervals (``SET_MESSAGE_INTERVAL`` and ``REQUEST_DATA_STREAM`` act on the link they came on, as
ArduPilot's per-channel stream rates do). Replies to the mission protocol and to commands go to
the link that asked; STATUSTEXT goes to all. A UDP destination (``--out``) is one more link.

Each link has its own pymavlink ``MAVLink`` object (sequence numbers, parser). With a signing
key (``RoverConfig.signing_key``, ``--signing-key``) every link signs what it sends and drops
unsigned, badly signed and replayed frames before they reach the vehicle
(:func:`logs.enable_signing`); the links share one table of stream timestamps, so a signed frame
captured on one connection and replayed on another is still old.

One thread runs everything with ``selectors``: no lock is needed, and the vehicle, the mission
protocol and the links see one order of events. Vehicle time (physics, telemetry rates, the
mission protocol's 1 s / 8 s timers) is the shared :class:`logs.SimClock`, sped up like
ArduPilot SITL's ``--speedup``; the impairment delays are wall time (``time.monotonic``).

By default the loop answers each message as soon as it arrives. ArduPilot does not: its
scheduler reads and handles MAVLink once per main-loop iteration (Rover: 50 Hz,
``SCHED_LOOP_RATE``), so an upload's next request waits for the next loop and the vehicle, not
the ground station, sets the pace (measured on Rover 4.7 SITL: about 21 ms per mission item).
``RoverConfig.loop_hz`` (``--loop-hz``) runs the loop that way: it sleeps until each tick of
vehicle time and then reads, handles and sends everything at once.

``RoverConfig.trace_mission`` records, on ``time.monotonic_ns`` (the clock every process on the
host shares), when each frame carrying a MISSION_REQUEST left in ``send()`` and when the bytes
carrying each MISSION_ITEM(_INT) came out of ``recv()``: a ground station's reaction to each
request, seen from the vehicle (:attr:`RoverSim.mission_trace`).
"""

from __future__ import annotations

import contextlib
import logging
import math
import queue
import random
import selectors
import socket
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mav

from logs import SimClock, enable_signing, refresh_signing_clock
from missions import ItemInt, MissionType, latlon_to_grid_m
from planners import Georef, Grid
from sitl_bridge._impairment import ImpairedQueue, Impairment
from sitl_bridge._mission_server import (
    POSITIONAL_COMMANDS,
    AckIn,
    AckOut,
    ClearAllIn,
    CountIn,
    CountOut,
    Incoming,
    ItemIn,
    ItemOut,
    MissionServer,
    Outgoing,
    Peer,
    RequestIn,
    RequestListIn,
    RequestOut,
    Stored,
)
from sitl_bridge._rover import (
    SKID_STEER,
    Mode,
    Obstacles,
    Reached,
    Rover,
    RoverProfile,
    Text,
    VehicleEvent,
)
from sitl_bridge._rover_errors import RoverConfigError

log = logging.getLogger(__name__)

BASE_PORT = 5760
# ArduPilot SITL's default home (CMAC, Canberra), used when neither --home nor a map says.
DEFAULT_HOME = (-35.363261, 149.165230, 584.0, 353.0)
# Messages sent without being asked, per second of vehicle time (each link may change them).
DEFAULT_RATES_HZ: dict[int, float] = {
    mav.MAVLINK_MSG_ID_HEARTBEAT: 1.0,
    mav.MAVLINK_MSG_ID_SYS_STATUS: 1.0,
    mav.MAVLINK_MSG_ID_GPS_RAW_INT: 2.0,
    mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 4.0,
    mav.MAVLINK_MSG_ID_ATTITUDE: 4.0,
    mav.MAVLINK_MSG_ID_VFR_HUD: 4.0,
    mav.MAVLINK_MSG_ID_MISSION_CURRENT: 1.0,
    mav.MAVLINK_MSG_ID_SYSTEM_TIME: 0.5,
}
# REQUEST_DATA_STREAM's stream ids -> the messages ArduPilot puts in each.
DATA_STREAMS: dict[int, tuple[int, ...]] = {
    mav.MAV_DATA_STREAM_EXTENDED_STATUS: (
        mav.MAVLINK_MSG_ID_SYS_STATUS,
        mav.MAVLINK_MSG_ID_GPS_RAW_INT,
        mav.MAVLINK_MSG_ID_MISSION_CURRENT,
    ),
    mav.MAV_DATA_STREAM_POSITION: (mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,),
    mav.MAV_DATA_STREAM_EXTRA1: (mav.MAVLINK_MSG_ID_ATTITUDE,),
    mav.MAV_DATA_STREAM_EXTRA2: (mav.MAVLINK_MSG_ID_VFR_HUD,),
    mav.MAV_DATA_STREAM_EXTRA3: (mav.MAVLINK_MSG_ID_SYSTEM_TIME,),
    mav.MAV_DATA_STREAM_RC_CHANNELS: (mav.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW,),
}
# What REQUEST_MESSAGE and SET_MESSAGE_INTERVAL may name.
SUPPORTED_MESSAGES = frozenset(
    {
        *DEFAULT_RATES_HZ,
        mav.MAVLINK_MSG_ID_HOME_POSITION,
        mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION,
        mav.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW,
        mav.MAVLINK_MSG_ID_RELAY_STATUS,
    }
)
# More than this waiting for a slow client and telemetry is dropped (ArduPilot: no payload space).
MAX_BACKLOG_BYTES = 256 * 1024
TICK_S = 0.01
CATCH_UP_INTERVALS = 3
CAPABILITIES = (
    mav.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT
    | mav.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
    | mav.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    | mav.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
    | mav.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
    | mav.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    | mav.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
    | mav.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
)
FORCE_ARM_MAGIC = 21196
# The highest (and lowest) home DO_SET_HOME takes, metres: 1,000 km, well inside HOME_POSITION's
# int32 millimetres.
MAX_HOME_ALT_M = 1.0e6
SEVERITY_WARNING = mav.MAV_SEVERITY_WARNING


@dataclass(frozen=True, slots=True, kw_only=True)
class RoverConfig:
    """Everything one simulated rover process is given."""

    instance: int = 0
    home_lat_deg: float = DEFAULT_HOME[0]
    home_lon_deg: float = DEFAULT_HOME[1]
    home_alt_m: float = DEFAULT_HOME[2]
    home_heading_deg: float = DEFAULT_HOME[3]
    grid: Grid | None = None
    profile: RoverProfile = SKID_STEER
    arming_delay_s: float = 3.0
    request_int: bool = False
    out_udp: tuple[str, int] | None = None
    impairment: Impairment = field(default_factory=Impairment)
    port: int | None = None  # None: 5760 + 10 * instance; 0: any free port
    # The MAVLink 2 signing secret (32 bytes); kept out of repr so it never reaches a log.
    signing_key: bytes | None = field(default=None, repr=False)
    # Handle MAVLink only at this many main-loop ticks per vehicle second (ArduPilot Rover:
    # 50); None: at once.
    loop_hz: float | None = None
    trace_mission: bool = False  # record RoverSim.mission_trace

    def __post_init__(self) -> None:
        if not 0 <= self.instance <= 253:
            raise RoverConfigError(option="instance", value=self.instance, reason="must be 0..253")
        if not (-90 <= self.home_lat_deg <= 90 and -180 <= self.home_lon_deg <= 180):
            raise RoverConfigError(
                option="home",
                value=(self.home_lat_deg, self.home_lon_deg),
                reason="is not on Earth",
            )
        if not (math.isfinite(self.arming_delay_s) and self.arming_delay_s >= 0):
            raise RoverConfigError(
                option="arming_delay_s", value=self.arming_delay_s, reason="must be >= 0"
            )
        if self.signing_key is not None and len(self.signing_key) != 32:
            raise RoverConfigError(
                option="signing_key", value=len(self.signing_key), reason="must be 32 bytes"
            )
        if self.loop_hz is not None and not (
            math.isfinite(self.loop_hz) and 0 < self.loop_hz <= 10_000
        ):
            raise RoverConfigError(
                option="loop_hz", value=self.loop_hz, reason="must be in (0, 10000]"
            )
        if self.out_udp is not None and self.out_udp[0] != "127.0.0.1":
            raise RoverConfigError(
                option="out", value=self.out_udp, reason="only 127.0.0.1 is allowed"
            )

    @property
    def sysid(self) -> int:
        return self.instance + 1

    @property
    def tcp_port(self) -> int:
        return BASE_PORT + 10 * self.instance if self.port is None else self.port


@dataclass(frozen=True, slots=True, kw_only=True)
class TraceEvent:
    """One mission-protocol frame crossing the rover's socket (``RoverConfig.trace_mission``).

    ``kind`` is ``"request"`` (a MISSION_REQUEST(_INT) handed to ``send()``) or ``"item"`` (a
    MISSION_ITEM(_INT) taken from ``recv()``); ``stamp_ns`` is ``time.monotonic_ns()`` then.
    """

    kind: str
    seq: int
    mission_type: int
    link: int
    stamp_ns: int


@dataclass(slots=True)
class _Link:
    """One client: its socket, its MAVLink channel and its stream rates."""

    link_id: int
    sock: socket.socket
    udp_peer: tuple[str, int] | None
    channel: Any
    rx: ImpairedQueue[Any] | None
    # Frames with the request they carry (seq, mission type), for the trace; else None.
    tx: ImpairedQueue[tuple[bytes, tuple[int, int] | None]] | None
    intervals_s: dict[int, float | None] = field(default_factory=dict)
    next_due_s: dict[int, float] = field(default_factory=dict)
    outbuf: bytearray = field(default_factory=bytearray)
    # Traced requests waiting in outbuf: where each frame ends in it, its seq and mission type.
    traced: list[tuple[int, int, int]] = field(default_factory=list)
    closed: bool = False


def _same_command(a: tuple[Any, ...], b: tuple[Any, ...]) -> bool:
    # NaN parameters ("no change") compare equal to themselves here.
    return all(x == y or (x != x and y != y) for x, y in zip(a, b, strict=True))


def _channel(sysid: int) -> Any:
    channel = mav.MAVLink(None, srcSystem=sysid, srcComponent=1)
    channel.robust_parsing = True
    return channel


class RoverSim:
    """The rover, its mission store and its MAVLink links, driven by :meth:`poll`.

    Use :func:`running_rover` to run one on a thread, or :meth:`run` in a process.
    """

    def __init__(
        self,
        config: RoverConfig,
        clock: SimClock,
        *,
        world_updates: queue.SimpleQueue[dict[str, Any]] | None = None,
        publish: Callable[[dict[str, Any]], None] | None = None,
        publish_period_s: float = 0.25,
    ) -> None:
        self.config = config
        self.clock = clock
        self.sysid = config.sysid
        grid = config.grid
        if grid is not None:
            georef = grid.georef
        else:
            georef = Georef(
                origin_lat_deg=config.home_lat_deg,
                origin_lon_deg=config.home_lon_deg,
                origin_alt_m=config.home_alt_m,
            )
        self.georef = georef
        self.obstacles = Obstacles(grid)
        self.rover = Rover(
            georef=georef,
            profile=config.profile,
            obstacles=self.obstacles,
            arming_delay_s=config.arming_delay_s,
            heading_deg=config.home_heading_deg % 360.0,
            alt_m=config.home_alt_m,
        )
        if grid is not None:
            self.rover.x_m, self.rover.y_m = latlon_to_grid_m(
                georef, config.home_lat_deg, config.home_lon_deg
            )
            cell = self.obstacles.cell_of(self.rover.x_m, self.rover.y_m)
            if self.obstacles.blocked(cell):
                raise RoverConfigError(
                    option="home",
                    value=(config.home_lat_deg, config.home_lon_deg),
                    reason=f"is in cell {cell}, an obstacle or off the map",
                )
        self.missions = MissionServer(request_int=config.request_int)
        # The last command from each ground station and the result it got: a retransmission
        # (the same command and parameters again with a higher ``confirmation``, or the very
        # same frame duplicated by the radio) is ACKed again, not executed again.
        self._last_command: dict[tuple[int, int, int], tuple[tuple[Any, ...], int, int, int, int]]
        self._last_command = {}
        self._frames_from: dict[tuple[int, int, int], int] = {}
        self._acked: int | None = None
        self.world_updates = world_updates
        self.publish = publish
        self.publish_period_s = publish_period_s
        self._next_publish_wall = 0.0
        self._last_pump = False
        self._links: dict[int, _Link] = {}
        self._link_ids = 0
        self._streams: dict[tuple[int, int, int], int] = {}  # signing: last stamp per stream
        self.frames_refused: dict[str, int] = {}  # signing: dropped frames by reason
        self._sel = selectors.DefaultSelector()
        self._listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self._listener.bind(("127.0.0.1", config.tcp_port))
        except OSError as exc:
            self._listener.close()
            raise RoverConfigError(
                option="port", value=config.tcp_port, reason=f"cannot listen: {exc.strerror}"
            ) from exc
        self._listener.listen(8)
        self._listener.setblocking(False)
        self._sel.register(self._listener, selectors.EVENT_READ, None)
        self.port: int = self._listener.getsockname()[1]
        if config.out_udp is not None:
            udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            udp.bind(("127.0.0.1", 0))
            udp.setblocking(False)
            self._add_link(udp, udp_peer=config.out_udp)
        self._announced_home: tuple[float, float, float] | None = None
        self.mission_trace: list[TraceEvent] | None = [] if config.trace_mission else None
        self._closed = False

    # ---- links ---------------------------------------------------------------------------

    def _add_link(self, sock: socket.socket, *, udp_peer: tuple[str, int] | None) -> _Link:
        link_id = self._link_ids
        self._link_ids += 1
        imp = self.config.impairment
        rx: ImpairedQueue[Any] | None = None
        tx: ImpairedQueue[tuple[bytes, tuple[int, int] | None]] | None = None
        if imp.active:
            # One seeded generator per direction and link: the same run drops the same frames.
            rx = ImpairedQueue(imp, random.Random(f"{imp.seed}/{link_id}/rx"))
            tx = ImpairedQueue(imp, random.Random(f"{imp.seed}/{link_id}/tx"))
        channel = _channel(self.sysid)
        if self.config.signing_key is not None:
            enable_signing(
                channel,
                self.config.signing_key,
                link_id=link_id % 256,
                streams=self._streams,
                on_reject=self._refused,
            )
        link = _Link(
            link_id=link_id,
            sock=sock,
            udp_peer=udp_peer,
            channel=channel,
            rx=rx,
            tx=tx,
        )
        now = self.clock.sim_s()
        for msg_id, hz in DEFAULT_RATES_HZ.items():
            link.intervals_s[msg_id] = 1.0 / hz
            link.next_due_s[msg_id] = now
        self._links[link_id] = link
        self._sel.register(sock, selectors.EVENT_READ, link_id)
        return link

    def _refused(self, reason: str) -> None:
        first = not self.frames_refused
        self.frames_refused[reason] = self.frames_refused.get(reason, 0) + 1
        if first:
            log.warning("rover %d: refused a %s MAVLink frame (signing is on)", self.sysid, reason)

    def _close_link(self, link: _Link) -> None:
        if link.closed:
            return
        link.closed = True
        with contextlib.suppress(KeyError, ValueError):
            self._sel.unregister(link.sock)
        link.sock.close()
        self._links.pop(link.link_id, None)

    def __enter__(self) -> RoverSim:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def link_count(self) -> int:
        return len(self._links)

    def close(self) -> None:
        """Close every socket (safe to repeat)."""
        if self._closed:
            return
        self._closed = True
        for link in list(self._links.values()):
            self._close_link(link)
        with contextlib.suppress(KeyError, ValueError):
            self._sel.unregister(self._listener)
        self._listener.close()
        self._sel.close()

    # ---- the loop ------------------------------------------------------------------------

    def run(self, stop: threading.Event) -> None:
        """Poll until ``stop`` is set, then close."""
        try:
            if self.config.loop_hz is None:
                while not stop.is_set():
                    self.poll(self._wait_s())
            else:
                self._run_paced(stop, self.config.loop_hz)
        finally:
            self.close()

    def _run_paced(self, stop: threading.Event, loop_hz: float) -> None:
        """One poll per tick, as ArduPilot's scheduler services its links once per loop.

        Between ticks nothing is read: what arrives waits in the socket. A tick that comes
        late (the host was busy) is not made up for: the next one is a period after it, as
        ArduPilot's loop waits for its next IMU sample rather than running twice.
        """
        next_tick = time.monotonic()
        while not stop.is_set():
            delay = next_tick - time.monotonic()
            if delay > 0 and stop.wait(delay):
                return
            self.poll(0.0)
            period = self.clock.wall_delay_s(1.0 / loop_hz)
            next_tick = max(next_tick + period, time.monotonic())

    def _wait_s(self) -> float:
        """Wall time until the next telemetry message is due (at most one tick)."""
        now = self.clock.sim_s()
        soonest = min(
            (
                link.next_due_s.get(msg_id, now)
                for link in self._links.values()
                for msg_id, interval in link.intervals_s.items()
                if interval is not None
            ),
            default=now + TICK_S * self.clock.speedup,
        )
        return max(0.0, min(TICK_S, self.clock.wall_delay_s(soonest - now)))

    def poll(self, timeout_s: float) -> None:
        """Wait up to ``timeout_s`` for traffic, then advance the vehicle and send what is due."""
        for key, _ in self._sel.select(timeout_s):
            if key.data is None:
                self._accept()
            else:
                link = self._links.get(key.data)
                if link is not None:
                    self._read(link)
        wall = time.monotonic()
        for link in list(self._links.values()):
            if link.rx is not None:
                for msg in link.rx.pop_due(now_s=wall):
                    self._handle(link, msg)
        now = self.clock.sim_s()
        self._apply_world()
        self._emit(self.rover.step(now))
        if self.rover.home != self._announced_home:
            # Set by the estimate becoming ready, DO_SET_HOME, or a mission's DO_SET_HOME.
            self._home_changed()
        self._dispatch(self.missions.on_timeout(now_s=now))
        self._telemetry(now)
        self._publish_truth(wall)
        wall = time.monotonic()  # what was sent during this poll is due now, not next poll
        for link in list(self._links.values()):
            if link.tx is not None:
                for frame, request in link.tx.pop_due(now_s=wall):
                    self._queue(link, frame, request)
            self._flush(link)

    def _accept(self) -> None:
        try:
            sock, _ = self._listener.accept()
        except OSError:
            return
        sock.setblocking(False)
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        link = self._add_link(sock, udp_peer=None)
        self._send(link, self._heartbeat())

    def _read(self, link: _Link) -> None:
        try:
            if link.udp_peer is not None:
                data, _ = link.sock.recvfrom(65536)
            else:
                data = link.sock.recv(65536)
        except (BlockingIOError, InterruptedError):
            return
        except OSError:
            self._close_link(link)
            return
        if not data and link.udp_peer is None:
            self._close_link(link)
            return
        read_ns = time.monotonic_ns()
        msgs = link.channel.parse_buffer(data) or []
        wall = time.monotonic()
        trace = self.mission_trace
        for msg in msgs:
            kind = msg.get_type()
            if kind == "BAD_DATA":
                continue
            if trace is not None and kind in ("MISSION_ITEM_INT", "MISSION_ITEM"):
                trace.append(
                    TraceEvent(
                        kind="item",
                        seq=msg.seq,
                        mission_type=msg.mission_type,
                        link=link.link_id,
                        stamp_ns=read_ns,
                    )
                )
            if link.rx is not None:
                link.rx.push(msg, now_s=wall)
            else:
                self._handle(link, msg)

    def _flush(self, link: _Link) -> None:
        if not link.outbuf or link.closed:
            return
        try:
            if link.udp_peer is not None:
                # UDP: the buffer holds whole frames; send them one datagram each is not needed
                # for MAVLink (a datagram may carry several frames).
                link.sock.sendto(bytes(link.outbuf), link.udp_peer)
                sent = len(link.outbuf)
            else:
                sent = link.sock.send(link.outbuf)
        except (BlockingIOError, InterruptedError):
            return
        except OSError:
            if link.udp_peer is None:
                self._close_link(link)
            else:
                link.outbuf.clear()
                link.traced.clear()
            return
        if link.traced:
            self._trace_sent(link, sent, time.monotonic_ns())
        del link.outbuf[:sent]

    def _trace_sent(self, link: _Link, sent: int, stamp_ns: int) -> None:
        assert self.mission_trace is not None
        left = []
        for end, seq, mission_type in link.traced:
            if end <= sent:
                event = TraceEvent(
                    kind="request",
                    seq=seq,
                    mission_type=mission_type,
                    link=link.link_id,
                    stamp_ns=stamp_ns,
                )
                self.mission_trace.append(event)
            else:
                left.append((end - sent, seq, mission_type))
        link.traced = left

    def _send(self, link: _Link, msg: Any) -> None:
        if link.closed or len(link.outbuf) > MAX_BACKLOG_BYTES:
            return
        refresh_signing_clock(link.channel)
        frame = msg.pack(link.channel)
        # pymavlink numbers frames in MAVLink.send(), not in pack(): a GCS counts lost frames
        # by this sequence.
        link.channel.seq = (link.channel.seq + 1) % 256
        request: tuple[int, int] | None = None
        if self.mission_trace is not None and msg.get_type() in (
            "MISSION_REQUEST",
            "MISSION_REQUEST_INT",
        ):
            request = (msg.seq, msg.mission_type)
        if link.tx is not None:
            link.tx.push((frame, request), now_s=time.monotonic())
        else:
            self._queue(link, frame, request)

    def _queue(self, link: _Link, frame: bytes, request: tuple[int, int] | None) -> None:
        link.outbuf += frame
        if request is not None:
            link.traced.append((len(link.outbuf), *request))

    def _broadcast(self, msg: Any) -> None:
        for link in list(self._links.values()):
            self._send(link, msg)

    def _statustext(self, severity: int, text: str) -> None:
        # Built once, packed per link (each link numbers its own frames).
        self._broadcast(mav.MAVLink_statustext_message(severity, text.encode()[:50], 0, 0))

    # ---- the world over Zenoh ------------------------------------------------------------

    def _apply_world(self) -> None:
        if self.world_updates is None:
            return
        while True:
            try:
                world = self.world_updates.get_nowait()
            except queue.Empty:
                return
            self.obstacles.add((int(c[0]), int(c[1])) for c in world.get("blocked_added", []))

    def truth(self) -> dict[str, Any]:
        """The ``fireline.sim.Vehicle`` payload: where the rover really is."""
        r = self.rover
        lat, lon = r.latlon()
        return {
            "version": 1,
            "sysid": self.sysid,
            "stamp_ns": time.time_ns(),
            "sim_s": self.clock.sim_s(),
            "lat_deg": lat,
            "lon_deg": lon,
            "x_m": r.x_m,
            "y_m": r.y_m,
            "heading_deg": r.heading_deg,
            "speed_m_s": r.speed_m_s,
            "pump_on": r.pump_on,
            "armed": r.armed,
            "mode": r.mode.name,
            "blocked": r.blocked,
        }

    def _publish_truth(self, wall: float) -> None:
        if self.publish is None:
            return
        pump_changed = self.rover.pump_on != self._last_pump
        if wall >= self._next_publish_wall or pump_changed:
            self._next_publish_wall = wall + self.publish_period_s
            self._last_pump = self.rover.pump_on
            self.publish(self.truth())

    # ---- telemetry -----------------------------------------------------------------------

    def _telemetry(self, now: float) -> None:
        for link in list(self._links.values()):
            for msg_id, interval in link.intervals_s.items():
                if interval is None:
                    continue
                due = link.next_due_s.get(msg_id, now)
                if now >= due:
                    # Catch up after a short stall (the host was busy); after a long one, skip
                    # what was missed rather than send a burst.
                    late = now - due > CATCH_UP_INTERVALS * interval
                    link.next_due_s[msg_id] = now if late else due + interval
                    msg = self._message(msg_id, now)
                    if msg is not None:
                        self._send(link, msg)

    def _time_boot_ms(self, now: float) -> int:
        boot = self.rover.boot_s if self.rover.boot_s is not None else now
        return max(0, int((now - boot) * 1000)) & 0xFFFFFFFF

    def _heartbeat(self) -> Any:
        r = self.rover
        base = mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if r.mode in (Mode.AUTO, Mode.GUIDED, Mode.RTL, Mode.SMART_RTL):
            base |= mav.MAV_MODE_FLAG_GUIDED_ENABLED | mav.MAV_MODE_FLAG_STABILIZE_ENABLED
        if r.mode == Mode.AUTO:
            base |= mav.MAV_MODE_FLAG_AUTO_ENABLED
        if r.mode in (Mode.MANUAL, Mode.ACRO, Mode.STEERING):
            base |= mav.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
        if r.armed:
            base |= mav.MAV_MODE_FLAG_SAFETY_ARMED
        status = mav.MAV_STATE_ACTIVE if r.armed else mav.MAV_STATE_STANDBY
        return mav.MAVLink_heartbeat_message(
            mav.MAV_TYPE_GROUND_ROVER, mav.MAV_AUTOPILOT_ARDUPILOTMEGA, base, int(r.mode), status, 3
        )

    def _mission_current(self) -> Any:
        r = self.rover
        count = self.missions.count(MissionType.MISSION)
        if count <= 1:
            state = mav.MISSION_STATE_NO_MISSION
        elif r.mission_complete:
            state = mav.MISSION_STATE_COMPLETE
        elif r.mode == Mode.AUTO:
            state = mav.MISSION_STATE_ACTIVE
        elif r.current_seq > 1:
            state = mav.MISSION_STATE_PAUSED
        else:
            state = mav.MISSION_STATE_NOT_STARTED
        mode = 1 if r.mode == Mode.AUTO else 2
        # ArduPilot: total is the last sequence number (the count less one).
        return mav.MAVLink_mission_current_message(r.current_seq, max(0, count - 1), state, mode)

    def _broadcast_mission_current(self) -> None:
        self._broadcast(self._mission_current())

    def _message(self, msg_id: int, now: float) -> Any | None:
        r = self.rover
        ready = r.position_ready(now)
        lat, lon = r.latlon()
        lat_e7, lon_e7 = (round(lat * 1e7), round(lon * 1e7)) if ready else (0, 0)
        boot_ms = self._time_boot_ms(now)
        h = math.radians(r.heading_deg)
        if msg_id == mav.MAVLINK_MSG_ID_HEARTBEAT:
            return self._heartbeat()
        if msg_id == mav.MAVLINK_MSG_ID_SYS_STATUS:
            sensors = (
                mav.MAV_SYS_STATUS_SENSOR_3D_GYRO
                | mav.MAV_SYS_STATUS_SENSOR_3D_ACCEL
                | mav.MAV_SYS_STATUS_SENSOR_GPS
                | mav.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
                | mav.MAV_SYS_STATUS_SENSOR_BATTERY
            )
            health = sensors if ready else sensors & ~mav.MAV_SYS_STATUS_SENSOR_GPS
            voltage_mv = round(11_000 + 1_600 * r.battery_pct / 100.0)
            current_ca = round(50 + 400 * r.speed_m_s) if r.armed else 10
            return mav.MAVLink_sys_status_message(
                sensors, sensors, health, 200, voltage_mv, current_ca, round(r.battery_pct),
                0, 0, 0, 0, 0, 0,
            )  # fmt: skip
        if msg_id == mav.MAVLINK_MSG_ID_GPS_RAW_INT:
            fix = mav.GPS_FIX_TYPE_3D_FIX if ready else mav.GPS_FIX_TYPE_NO_FIX
            return mav.MAVLink_gps_raw_int_message(
                int(now * 1e6), fix, lat_e7, lon_e7, round(r.alt_m * 1000), 121, 200,
                round(r.speed_m_s * 100), round(r.heading_deg * 100) % 36000,
                10 if ready else 0,
            )  # fmt: skip
        if msg_id == mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT:
            vx = round(r.speed_m_s * math.cos(h) * 100)
            vy = round(r.speed_m_s * math.sin(h) * 100)
            rel = r.alt_m - (r.home[2] if r.home else r.alt_m)
            return mav.MAVLink_global_position_int_message(
                boot_ms, lat_e7, lon_e7, round(r.alt_m * 1000), round(rel * 1000), vx, vy, 0,
                round(r.heading_deg * 100) % 36000,
            )  # fmt: skip
        if msg_id == mav.MAVLINK_MSG_ID_ATTITUDE:
            yaw = math.atan2(math.sin(h), math.cos(h))
            return mav.MAVLink_attitude_message(
                boot_ms, 0.0, 0.0, yaw, 0.0, 0.0, math.radians(r.yaw_rate_deg_s)
            )
        if msg_id == mav.MAVLINK_MSG_ID_VFR_HUD:
            throttle = round(100 * r.speed_m_s / r.profile.max_speed_m_s)
            return mav.MAVLink_vfr_hud_message(
                r.speed_m_s, r.speed_m_s, round(r.heading_deg) % 360, throttle, r.alt_m, 0.0
            )
        if msg_id == mav.MAVLINK_MSG_ID_MISSION_CURRENT:
            return self._mission_current()
        if msg_id == mav.MAVLINK_MSG_ID_SYSTEM_TIME:
            return mav.MAVLink_system_time_message(time.time_ns() // 1000, boot_ms)
        if msg_id == mav.MAVLINK_MSG_ID_HOME_POSITION:
            return self._home_position()
        if msg_id == mav.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW:
            # Throttle and steering on 1 and 3 (ArduPilot Rover's defaults), the pump on 9.
            throttle = 1500 + round(500 * r.speed_m_s / r.profile.max_speed_m_s)
            steering = 1500 + round(500 * r.yaw_rate_deg_s / r.profile.max_turn_rate_deg_s)
            return mav.MAVLink_servo_output_raw_message(
                int(now * 1e6) & 0xFFFFFFFF, 0, throttle, 0, steering, 0, 0, 0, 0, 0,
                r.pump_servo_pwm,
            )  # fmt: skip
        if msg_id == mav.MAVLINK_MSG_ID_RELAY_STATUS:
            return mav.MAVLink_relay_status_message(boot_ms, r.relays, 0xFFFF)
        if msg_id == mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            return mav.MAVLink_autopilot_version_message(
                CAPABILITIES, (4 << 24) | (7 << 16) | (0 << 8) | 255, 0, 0, 0,
                [0] * 8, [0] * 8, [0] * 8, 0, 0, self.sysid,
            )  # fmt: skip
        return None

    def _home_position(self) -> Any | None:
        home = self.rover.home
        if home is None:
            return None
        return mav.MAVLink_home_position_message(
            round(home[0] * 1e7), round(home[1] * 1e7), round(home[2] * 1000),
            0.0, 0.0, 0.0, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0,
        )  # fmt: skip

    def _home_changed(self) -> None:
        home = self.rover.home
        self._announced_home = home
        if home is None:
            return
        self.missions.set_home(
            lat_e7=round(home[0] * 1e7), lon_e7=round(home[1] * 1e7), alt_m=home[2]
        )
        # The mission the rover flies also starts with home.
        self.rover.mission = self.missions.items(MissionType.MISSION)
        msg = self._home_position()
        if msg is not None:
            self._broadcast(msg)

    # ---- what arrives ----------------------------------------------------------------------

    def _for_us(self, msg: Any) -> bool:
        target = getattr(msg, "target_system", 0)
        return target in (0, self.sysid)

    def _handle(self, link: _Link, msg: Any) -> None:
        if not self._for_us(msg):
            return
        try:
            self._handle_one(link, msg)
        except (ValueError, OverflowError) as exc:
            # A field no autopilot could use (NaN, infinity, out of range): refuse, keep going.
            log.warning("refused %s: %s", msg.get_type(), exc)
            src = Peer(link=link.link_id, sysid=msg.get_srcSystem(), compid=msg.get_srcComponent())
            if msg.get_type() in ("COMMAND_LONG", "COMMAND_INT"):
                self._ack(link, src, msg.command, mav.MAV_RESULT_DENIED)
            elif msg.get_type() in ("MISSION_ITEM", "MISSION_ITEM_INT"):
                reply = mav.MAVLink_mission_ack_message(
                    src.sysid, src.compid, mav.MAV_MISSION_INVALID, msg.mission_type
                )
                self._send(link, reply)

    def _handle_one(self, link: _Link, msg: Any) -> None:
        kind = msg.get_type()
        src = Peer(link=link.link_id, sysid=msg.get_srcSystem(), compid=msg.get_srcComponent())
        peer = (link.link_id, src.sysid, src.compid)
        self._frames_from[peer] = self._frames_from.get(peer, 0) + 1
        incoming = self._mission_incoming(kind, msg, src)
        if incoming is not None:
            self._dispatch(self.missions.on_message(incoming, now_s=self.clock.sim_s()))
            return
        if kind == "COMMAND_LONG":
            params = (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6)
            what = (msg.command, *params, msg.param7)
            peer = (link.link_id, src.sysid, src.compid)
            last = self._last_command.get(peer)
            seq, confirmation = msg.get_seq(), msg.confirmation
            # The frame sequence wraps at 256: the same number is a duplicate only while fewer
            # frames than that have come from the peer since.
            frames = self._frames_from.get(peer, 0)
            if (
                last is not None
                and _same_command(last[0], what)
                and frames - last[1] < 128
                and (confirmation > last[3] or (seq == last[2] and confirmation == last[3]))
            ):
                self._ack(link, src, msg.command, last[4])
                return
            self._acked = None
            self._command(link, src, msg.command, params, msg.param7, is_int=False)
            if self._acked is not None:
                self._last_command[peer] = (what, frames, seq, confirmation, self._acked)
        elif kind == "COMMAND_INT":
            params = (msg.param1, msg.param2, msg.param3, msg.param4, float(msg.x), float(msg.y))
            self._command(link, src, msg.command, params, msg.z, is_int=True)
        elif kind == "SET_MODE":
            # Confirmed only by the next HEARTBEAT, as ArduPilot Rover 4.7 does.
            if msg.base_mode & mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
                self.rover.set_mode(msg.custom_mode)
                self._flush_events()
        elif kind == "MISSION_SET_CURRENT":
            if self.rover.set_current(msg.seq):
                self._broadcast_mission_current()
        elif kind == "SET_POSITION_TARGET_GLOBAL_INT":
            ignore_position = msg.type_mask & 0b111 == 0b111
            if self.rover.mode == Mode.GUIDED and not ignore_position:
                self.rover.set_guided_target(msg.lat_int / 1e7, msg.lon_int / 1e7)
        elif kind == "REQUEST_DATA_STREAM":
            self._request_data_stream(link, msg)
        elif kind == "TIMESYNC" and msg.tc1 == 0:
            self._send(link, mav.MAVLink_timesync_message(time.monotonic_ns(), msg.ts1))

    def _mission_incoming(self, kind: str, msg: Any, src: Peer) -> Incoming | None:
        if kind == "MISSION_COUNT":
            return CountIn(src=src, count=msg.count, mission_type=msg.mission_type)
        if kind in ("MISSION_ITEM_INT", "MISSION_ITEM"):
            legacy = kind == "MISSION_ITEM"
            x, y = msg.x, msg.y
            if legacy:
                # MISSION_ITEM carries degrees as floats, and plain parameters elsewhere.
                scale = 1e7 if msg.command in POSITIONAL_COMMANDS else 1.0
                x, y = round(x * scale), round(y * scale)
            item = ItemInt(
                seq=msg.seq,
                frame=msg.frame,
                command=msg.command,
                current=msg.current,
                autocontinue=msg.autocontinue,
                param1=msg.param1,
                param2=msg.param2,
                param3=msg.param3,
                param4=msg.param4,
                x=int(x),
                y=int(y),
                z=msg.z,
                mission_type=msg.mission_type,
            )
            return ItemIn(src=src, item=item, legacy=legacy)
        if kind == "MISSION_REQUEST_LIST":
            return RequestListIn(src=src, mission_type=msg.mission_type)
        if kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            return RequestIn(
                src=src,
                seq=msg.seq,
                mission_type=msg.mission_type,
                legacy=kind == "MISSION_REQUEST",
            )
        if kind == "MISSION_ACK":
            return AckIn(src=src, result=msg.type, mission_type=msg.mission_type)
        if kind == "MISSION_CLEAR_ALL":
            return ClearAllIn(src=src, mission_type=msg.mission_type)
        return None

    def _dispatch(self, out: list[Outgoing]) -> None:
        for o in out:
            if isinstance(o, Stored):
                if o.mission_type == MissionType.MISSION:
                    self.rover.load_mission(self.missions.items(MissionType.MISSION))
                    self._broadcast_mission_current()
                continue
            link = self._links.get(o.dst.link)
            if link is None:
                continue
            self._send(link, self._mission_message(o))

    def _mission_message(self, o: Outgoing) -> Any:
        if isinstance(o, RequestOut):
            cls = (
                mav.MAVLink_mission_request_int_message
                if o.use_int
                else (mav.MAVLink_mission_request_message)
            )
            return cls(o.dst.sysid, o.dst.compid, o.seq, o.mission_type)
        if isinstance(o, AckOut):
            return mav.MAVLink_mission_ack_message(
                o.dst.sysid, o.dst.compid, int(o.result), o.mission_type
            )
        if isinstance(o, CountOut):
            return mav.MAVLink_mission_count_message(
                o.dst.sysid, o.dst.compid, o.count, o.mission_type
            )
        if isinstance(o, ItemOut):
            it = o.item
            current = 1 if (it.mission_type == 0 and it.seq == self.rover.current_seq) else 0
            if o.legacy:
                scale = 1e-7 if it.command in POSITIONAL_COMMANDS else 1.0
                x, y = it.x * scale, it.y * scale
                return mav.MAVLink_mission_item_message(
                    o.dst.sysid, o.dst.compid, it.seq, it.frame, it.command, current,
                    it.autocontinue, it.param1, it.param2, it.param3, it.param4, x, y, it.z,
                    it.mission_type,
                )  # fmt: skip
            return mav.MAVLink_mission_item_int_message(
                o.dst.sysid, o.dst.compid, it.seq, it.frame, it.command, current,
                it.autocontinue, it.param1, it.param2, it.param3, it.param4, it.x, it.y, it.z,
                it.mission_type,
            )  # fmt: skip
        raise TypeError(f"not a message: {o!r}")

    def _request_data_stream(self, link: _Link, msg: Any) -> None:
        ids: tuple[int, ...]
        if msg.req_stream_id == mav.MAV_DATA_STREAM_ALL:
            ids = tuple(i for group in DATA_STREAMS.values() for i in group)
        else:
            ids = DATA_STREAMS.get(msg.req_stream_id, ())
        now = self.clock.sim_s()
        for msg_id in ids:
            if msg.start_stop == 0 or msg.req_message_rate == 0:
                link.intervals_s[msg_id] = None
            else:
                link.intervals_s[msg_id] = 1.0 / msg.req_message_rate
                link.next_due_s[msg_id] = now

    def _flush_events(self) -> None:
        self._emit(self.rover.events())

    def _emit(self, events: list[VehicleEvent]) -> None:
        for event in events:
            if isinstance(event, Text):
                self._statustext(event.severity, event.text)
            elif isinstance(event, Reached):
                self._broadcast(mav.MAVLink_mission_item_reached_message(event.seq))
                self._broadcast_mission_current()

    # ---- commands ------------------------------------------------------------------------

    def _ack(self, link: _Link, src: Peer, command: int, result: int) -> None:
        self._acked = result
        ack = mav.MAVLink_command_ack_message(command, result, 0, 0, src.sysid, src.compid)
        self._send(link, ack)

    def _command(
        self,
        link: _Link,
        src: Peer,
        command: int,
        p: tuple[float, float, float, float, float, float],
        p7: float,
        *,
        is_int: bool,
    ) -> None:
        r = self.rover
        now = self.clock.sim_s()
        ok, failed = mav.MAV_RESULT_ACCEPTED, mav.MAV_RESULT_FAILED
        result: int
        if command == mav.MAV_CMD_COMPONENT_ARM_DISARM:
            if p[0] >= 0.5:
                armed, _ = r.arm(now, force=round(p[1]) == FORCE_ARM_MAGIC)
                result = ok if armed else failed
            else:
                r.disarm()
                result = ok
        elif command == mav.MAV_CMD_DO_SET_MODE:
            result = ok if (int(p[0]) & 1 and r.set_mode(int(p[1]))) else failed
        elif command == mav.MAV_CMD_MISSION_START:
            result = ok if r.start_mission(int(p[0])) else failed
        elif command == mav.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            result = ok if r.set_mode(Mode.RTL) else failed
        elif command == mav.MAV_CMD_DO_REPOSITION and is_int:
            # Rover: "go there" switches to GUIDED (ArduPilot takes it as COMMAND_INT only).
            lat, lon = p[4] / 1e7, p[5] / 1e7
            if (lat == 0 and lon == 0) or r.places(lat, lon) is None:
                result = mav.MAV_RESULT_DENIED  # off the Earth, or too far for this map
            elif r.mode != Mode.GUIDED and not r.set_mode(Mode.GUIDED):
                result = failed
            else:
                r.set_guided_target(lat, lon)
                if p[0] > 0:
                    r.set_speed(p[0])
                result = ok
        elif command == mav.MAV_CMD_DO_SET_HOME:
            result = self._set_home(p, p7, is_int=is_int, now=now)
        elif command == mav.MAV_CMD_DO_SET_RELAY:
            r.set_relay(int(p[0]), p[1] >= 0.5)
            result = ok
        elif command == mav.MAV_CMD_DO_SET_SERVO:
            # A PWM the wire cannot carry (SERVO_OUTPUT_RAW's 16 bits) is refused, not kept.
            pwm = int(p[1])
            result = mav.MAV_RESULT_DENIED if not 0 <= pwm <= 0xFFFF else ok
            if result == ok:
                r.set_servo(int(p[0]), pwm)
        elif command == mav.MAV_CMD_DO_CHANGE_SPEED:
            r.set_speed(p[1])
            result = ok
        elif command == mav.MAV_CMD_DO_SET_MISSION_CURRENT:
            result = ok if r.set_current(int(p[0])) else failed
            if result == ok:
                self._broadcast_mission_current()
        elif command == mav.MAV_CMD_REQUEST_MESSAGE:
            msg = self._message(int(p[0]), now) if int(p[0]) in SUPPORTED_MESSAGES else None
            result = ok if msg is not None else failed
            self._ack(link, src, command, result)
            if msg is not None:
                self._send(link, msg)
            self._flush_events()
            return
        elif command == mav.MAV_CMD_SET_MESSAGE_INTERVAL:
            result = self._set_interval(link, int(p[0]), p[1], now)
        elif command == mav.MAV_CMD_GET_MESSAGE_INTERVAL:
            msg_id = int(p[0])
            interval = link.intervals_s.get(msg_id)
            us = -1 if interval is None else round(interval * 1e6)
            self._send(link, mav.MAVLink_message_interval_message(msg_id, us))
            result = ok
        elif command == mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            self._ack(link, src, command, ok)
            self._send(link, self._message(mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION, now))
            return
        elif command == mav.MAV_CMD_GET_HOME_POSITION:
            home = self._home_position()
            result = ok if home is not None else failed
            self._ack(link, src, command, result)
            if home is not None:
                self._send(link, home)
            return
        else:
            result = mav.MAV_RESULT_UNSUPPORTED
        self._ack(link, src, command, result)
        self._flush_events()

    def _set_home(self, p: tuple[float, ...], p7: float, *, is_int: bool, now: float) -> int:
        r = self.rover
        if not r.position_ready(now):
            return int(mav.MAV_RESULT_FAILED)
        if p[0] >= 0.5:
            lat, lon = r.latlon()
            r.set_home(lat, lon, r.alt_m)
        else:
            lat = p[4] / 1e7 if is_int else p[4]
            lon = p[5] / 1e7 if is_int else p[5]
            if not (-90 <= lat <= 90 and -180 <= lon <= 180) or (lat == 0 and lon == 0):
                return int(mav.MAV_RESULT_DENIED)
            if not (math.isfinite(p7) and abs(p7) <= MAX_HOME_ALT_M):
                # HOME_POSITION carries millimetres in 32 bits: a home it cannot say would stop
                # the rover's loop at the next announcement (found by the fault fuzz).
                return int(mav.MAV_RESULT_DENIED)
            r.set_home(lat, lon, p7)
        return int(mav.MAV_RESULT_ACCEPTED)

    def _set_interval(self, link: _Link, msg_id: int, interval_us: float, now: float) -> int:
        if msg_id not in SUPPORTED_MESSAGES:
            return int(mav.MAV_RESULT_FAILED)
        if interval_us < 0:
            link.intervals_s[msg_id] = None
        elif interval_us == 0:
            hz = DEFAULT_RATES_HZ.get(msg_id)
            link.intervals_s[msg_id] = None if hz is None else 1.0 / hz
        else:
            link.intervals_s[msg_id] = interval_us / 1e6
        link.next_due_s[msg_id] = now
        return int(mav.MAV_RESULT_ACCEPTED)


@contextlib.contextmanager
def running_rover(
    config: RoverConfig,
    clock: SimClock | None = None,
    **kwargs: Any,
) -> Iterator[RoverSim]:
    """Run a rover on a thread for the duration of the ``with`` block (tests, drills).

    >>> with running_rover(RoverConfig(port=0)) as sim:
    ...     sim.port > 0
    True
    """
    sim = RoverSim(config, clock or SimClock(), **kwargs)
    stop = threading.Event()
    thread = threading.Thread(target=sim.run, args=(stop,), name=f"rover-{config.sysid}")
    thread.start()
    try:
        yield sim
    finally:
        stop.set()
        thread.join(timeout=10)
        sim.close()
