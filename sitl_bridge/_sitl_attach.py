"""Put an external SITL vehicle (ArduPilot Rover SITL) into the simulated world.

The bridge is one more MAVLink client of the vehicle, like a recorder: it connects to the SITL
port (``tcp:127.0.0.1:5760``, SITL's SERIAL0, or a ``udp:127.0.0.1:PORT`` that MAVProxy or SITL
sends to), asks for the streams it needs and turns them into the same ``sim/vehicles/<sysid>``
ground truth the simulated rover publishes, so the world puts fires out under its pump:

- position, heading, speed: ``GLOBAL_POSITION_INT``;
- armed and mode: ``HEARTBEAT`` (Rover's mode numbers);
- pump: ``SERVO_OUTPUT_RAW`` servo 9 at or above 1500 us, or relay 0 on in ``RELAY_STATUS``
  (ArduPilot 4.5 and later), the same outputs the simulated rover's pump listens to.

It only reads; it never commands the vehicle, so ground control stays the one that drives it.
The real autopilot does not know the world's obstacles: the truth it publishes says ``blocked``
when the vehicle stands in an obstacle cell, for the world and the operator to see.
"""

from __future__ import annotations

import contextlib
import math
import socket
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mav

from logs import SimClock
from missions import latlon_to_grid_m
from planners import Georef
from sitl_bridge._rover import PUMP_PWM_ON, PUMP_RELAY, Mode, Obstacles
from sitl_bridge._rover_errors import AttachError

# What the bridge asks the vehicle for, in Hz.
STREAMS_HZ = {
    mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 5.0,
    mav.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: 2.0,
    mav.MAVLINK_MSG_ID_RELAY_STATUS: 2.0,
}
BRIDGE_SYSID, BRIDGE_COMPID = 255, 191  # a GCS-side component that is not ground control


def parse_connection(text: str) -> tuple[str, str, int]:
    """``tcp:127.0.0.1:5760`` or ``udp:127.0.0.1:14551`` -> (kind, host, port).

    >>> parse_connection("tcp:127.0.0.1:5760")
    ('tcp', '127.0.0.1', 5760)
    """
    kind, _, rest = text.partition(":")
    host, _, port = rest.rpartition(":")
    if kind not in ("tcp", "udp") or not port.isdigit() or not 0 < int(port) < 65536:
        raise AttachError(connection=text, reason="expected tcp:127.0.0.1:PORT or udp:...")
    if host != "127.0.0.1":
        raise AttachError(connection=text, reason="only 127.0.0.1 is allowed")
    return kind, host, int(port)


@dataclass(slots=True)
class AttachState:
    """What the bridge knows of the vehicle, from its messages (no I/O)."""

    georef: Georef
    obstacles: Obstacles
    sysid: int | None = None
    lat_deg: float | None = None
    lon_deg: float | None = None
    heading_deg: float = 0.0
    speed_m_s: float = 0.0
    armed: bool = False
    mode: str = "UNKNOWN"
    servo_pump: bool = False
    relay_pump: bool = False

    @property
    def pump_on(self) -> bool:
        return self.servo_pump or self.relay_pump

    def on_message(self, msg: Any) -> None:
        kind = msg.get_type()
        src = msg.get_srcSystem()
        if kind == "HEARTBEAT":
            if msg.type in (mav.MAV_TYPE_GCS,) or msg.autopilot == mav.MAV_AUTOPILOT_INVALID:
                return  # another ground station on the same link
            if self.sysid is None:
                self.sysid = src
            if src != self.sysid:
                return
            self.armed = bool(msg.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)
            try:
                self.mode = Mode(msg.custom_mode).name
            except ValueError:
                self.mode = f"MODE_{msg.custom_mode}"
            return
        if self.sysid is None or src != self.sysid:
            return
        if kind == "GLOBAL_POSITION_INT":
            if msg.lat == 0 and msg.lon == 0:
                return  # no position estimate yet
            self.lat_deg, self.lon_deg = msg.lat / 1e7, msg.lon / 1e7
            if msg.hdg != 65535:
                self.heading_deg = msg.hdg / 100.0
            self.speed_m_s = math.hypot(msg.vx, msg.vy) / 100.0
        elif kind == "SERVO_OUTPUT_RAW" and msg.port == 0:
            self.servo_pump = msg.servo9_raw >= PUMP_PWM_ON
        elif kind == "RELAY_STATUS":
            self.relay_pump = bool(msg.on & (1 << PUMP_RELAY))

    def truth(self, clock: SimClock) -> dict[str, Any] | None:
        """The ``fireline.sim.Vehicle`` payload, once the vehicle has a position."""
        if self.sysid is None or self.lat_deg is None or self.lon_deg is None:
            return None
        x_m, y_m = latlon_to_grid_m(self.georef, self.lat_deg, self.lon_deg)
        cell = self.obstacles.cell_of(x_m, y_m)
        return {
            "version": 1,
            "sysid": self.sysid,
            "stamp_ns": time.time_ns(),
            "sim_s": clock.sim_s(),
            "lat_deg": self.lat_deg,
            "lon_deg": self.lon_deg,
            "x_m": x_m,
            "y_m": y_m,
            "heading_deg": self.heading_deg,
            "speed_m_s": self.speed_m_s,
            "pump_on": self.pump_on,
            "armed": self.armed,
            "mode": self.mode,
            "blocked": self.obstacles.blocked(cell),
        }


class SitlAttach:
    """The bridge's link to one external vehicle; :meth:`run` until stopped.

    Parameters
    ----------
    connection
        ``tcp:127.0.0.1:5760`` (connect to SITL's port) or ``udp:127.0.0.1:PORT`` (listen where
        SITL or MAVProxy sends).
    georef, obstacles
        The world's map, for the grid position and ``blocked``.
    publish
        Called with each truth payload (a few times a second and when the pump changes).
    """

    def __init__(
        self,
        connection: str,
        *,
        georef: Georef,
        obstacles: Obstacles,
        clock: SimClock,
        publish: Callable[[dict[str, Any]], None],
        publish_period_s: float = 0.25,
        connect_timeout_s: float = 10.0,
    ) -> None:
        self.connection = connection
        kind, host, port = parse_connection(connection)
        self.state = AttachState(georef=georef, obstacles=obstacles)
        self.clock = clock
        self.publish = publish
        self.publish_period_s = publish_period_s
        self._udp_peer: tuple[str, int] | None = None
        self._kind = kind
        if kind == "tcp":
            try:
                self.sock = socket.create_connection((host, port), timeout=connect_timeout_s)
            except OSError as exc:
                raise AttachError(connection=connection, reason=str(exc)) from exc
        else:
            self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            self.sock.bind((host, port))
        self.sock.settimeout(0.05)
        self.channel = mav.MAVLink(None, srcSystem=BRIDGE_SYSID, srcComponent=BRIDGE_COMPID)
        self.channel.robust_parsing = True
        self._requested = False
        self._closed = False

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self.sock.close()

    def __enter__(self) -> SitlAttach:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _send(self, msg: Any) -> None:
        frame = msg.pack(self.channel)
        self.channel.seq = (self.channel.seq + 1) % 256
        with contextlib.suppress(OSError):
            if self._kind == "tcp":
                self.sock.sendall(frame)
            elif self._udp_peer is not None:
                self.sock.sendto(frame, self._udp_peer)

    def _request_streams(self) -> None:
        target = self.state.sysid or 1
        for msg_id, hz in STREAMS_HZ.items():
            self._send(
                mav.MAVLink_command_long_message(
                    target, 1, mav.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                    msg_id, 1e6 / hz, 0, 0, 0, 0, 0,
                )
            )  # fmt: skip

    def poll(self) -> int:
        """Read what arrived (waiting up to 50 ms); the number of messages."""
        try:
            if self._kind == "tcp":
                data = self.sock.recv(65536)
                if not data:
                    raise AttachError(connection=self.connection, reason="the vehicle hung up")
            else:
                data, self._udp_peer = self.sock.recvfrom(65536)
        except TimeoutError:
            data = b""
        n = 0
        for msg in self.channel.parse_buffer(data) or []:
            if msg.get_type() != "BAD_DATA":
                n += 1
                self.state.on_message(msg)
        if self.state.sysid is not None and not self._requested:
            self._requested = True
            self._request_streams()
        return n

    def run(self, stop: threading.Event, *, silence_s: float = 10.0) -> None:
        """Bridge until ``stop``; raise :class:`AttachError` when the vehicle goes silent."""
        next_publish = 0.0
        last_pump = False
        last_heard = time.monotonic()
        while not stop.is_set():
            now = time.monotonic()
            if self.poll():
                last_heard = now
            elif now - last_heard > silence_s:
                raise AttachError(connection=self.connection, reason=f"silent for {silence_s:g} s")
            truth = self.state.truth(self.clock)
            if truth is not None and (now >= next_publish or truth["pump_on"] != last_pump):
                next_publish = now + self.publish_period_s
                last_pump = truth["pump_on"]
                self.publish(truth)
