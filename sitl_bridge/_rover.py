"""The simulated ground vehicle: kinematics, modes, mission execution, the pump. No I/O.

The behaviour follows ArduPilot Rover (https://ardupilot.org/rover/, ``Rover/mode_*.cpp`` and
``libraries/AR_WPNav``) where a ground station can see it: the mode numbers, AUTO resuming at
the current item, DO commands that follow a navigation command running while the rover drives
to that command's waypoint (AP_Mission's ``advance_current_do_cmd``), a waypoint counting as
reached inside the acceptance radius or once the rover has passed it, "Mission Complete" and a
stop in AUTO after the last item, RTL stopping at home. The motion is a kinematic unicycle
(heading, speed) with an acceleration limit and a turn-rate limit; an Ackermann profile also
limits the turn rate to ``speed / min_turn_radius_m`` (it cannot turn on the spot).

Positions are grid metres: x east and y north of the map's south-west corner (of home, on open
ground), through :func:`missions.grid_m_to_latlon`. Headings are compass degrees.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Literal

from missions import (
    GeoreferenceError,
    ItemInt,
    from_item_int,
    grid_m_to_latlon,
    latlon_to_grid_m,
)
from planners import Cell, Georef, Grid
from sitl_bridge._rover_errors import RoverConfigError


class Mode(IntEnum):
    """ArduPilot Rover's flight modes (``Rover/mode.h``), the HEARTBEAT custom mode."""

    MANUAL = 0
    ACRO = 1
    STEERING = 3
    HOLD = 4
    LOITER = 5
    AUTO = 10
    RTL = 11
    SMART_RTL = 12
    GUIDED = 15
    INITIALISING = 16


# Severities of STATUSTEXT (MAV_SEVERITY).
WARNING = 4
NOTICE = 5
INFO = 6

# The relay and servo output that drive the pump (ArduPilot: RELAY1, SERVO9).
PUMP_RELAY = 0
PUMP_SERVO = 9
PUMP_PWM_ON = 1500

_NAV_COMMANDS = frozenset({16, 17, 18, 19, 20, 21, 22, 93})
_DO_JUMP = 177
_SIM_STEP_S = 0.05


@dataclass(frozen=True, slots=True, kw_only=True)
class RoverProfile:
    """How the vehicle moves: ``skid`` steers by its tracks (turns on the spot), ``ackermann``
    like a car."""

    steering: Literal["skid", "ackermann"] = "skid"
    max_speed_m_s: float = 3.0
    cruise_speed_m_s: float = 2.0
    accel_m_s2: float = 1.0
    max_turn_rate_deg_s: float = 90.0
    min_turn_radius_m: float = 0.0
    wp_radius_m: float = 2.0

    def __post_init__(self) -> None:
        for name in ("max_speed_m_s", "cruise_speed_m_s", "accel_m_s2", "max_turn_rate_deg_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise RoverConfigError(option=name, value=value, reason="must be positive")
        if self.steering == "ackermann" and not self.min_turn_radius_m > 0:
            raise RoverConfigError(
                option="min_turn_radius_m",
                value=self.min_turn_radius_m,
                reason="an Ackermann rover needs a positive turning radius",
            )


SKID_STEER = RoverProfile()
ACKERMANN = RoverProfile(steering="ackermann", max_turn_rate_deg_s=60.0, min_turn_radius_m=3.0)


@dataclass(frozen=True, slots=True, kw_only=True)
class Text:
    """A STATUSTEXT the vehicle sends."""

    severity: int
    text: str


@dataclass(frozen=True, slots=True, kw_only=True)
class Reached:
    """MISSION_ITEM_REACHED."""

    seq: int


VehicleEvent = Text | Reached


class Obstacles:
    """What the rover cannot drive through: the map's obstacles, cells added over Zenoh, and
    everything outside the map (the world ends there). Without a map, nothing."""

    def __init__(self, grid: Grid | None) -> None:
        self.grid = grid
        self._added: set[Cell] = set()

    def add(self, cells: Iterable[Cell]) -> None:
        self._added.update((int(x), int(y)) for x, y in cells)

    def cell_of(self, x_m: float, y_m: float) -> Cell | None:
        if self.grid is None:
            return None
        s = self.grid.georef.cell_size_m
        return (math.floor(x_m / s), math.floor(y_m / s))

    def blocked(self, cell: Cell | None) -> bool:
        if cell is None or self.grid is None:
            return False
        return not self.grid.is_free(cell) or cell in self._added


@dataclass(slots=True)
class _Nav:
    """The navigation command AUTO is running."""

    seq: int
    command: int
    target: tuple[float, float] | None
    radius_m: float
    hold_s: float
    origin: tuple[float, float]
    hold_until_s: float | None = None


def _wrap_deg(angle: float) -> float:
    return (angle + 180.0) % 360.0 - 180.0


@dataclass(slots=True)
class Rover:
    """One simulated rover. Call :meth:`step` with the vehicle clock; read the state.

    >>> r = Rover(georef=Georef(origin_lat_deg=-35.0, origin_lon_deg=149.0), arming_delay_s=0)
    >>> r.step(now_s=0.0) and None
    >>> r.arm(now_s=0.1)
    (True, '')
    >>> _ = r.set_mode(Mode.GUIDED)
    >>> r.set_guided_target(*grid_m_to_latlon(r.georef, 0.0, 20.0))
    True
    >>> for i in range(1, 400): _ = r.step(now_s=i * 0.05)
    >>> round(r.y_m), r.speed_m_s < 0.5
    (20, True)
    """

    georef: Georef
    profile: RoverProfile = SKID_STEER
    obstacles: Obstacles = field(default_factory=lambda: Obstacles(None))
    arming_delay_s: float = 3.0
    x_m: float = 0.0
    y_m: float = 0.0
    heading_deg: float = 0.0
    alt_m: float = 0.0
    speed_m_s: float = 0.0
    yaw_rate_deg_s: float = 0.0
    mode: Mode = Mode.HOLD
    armed: bool = False
    pump_servo_pwm: int = 1100  # SERVO9, the pump's PWM output
    relays: int = 0  # bit n: RELAY n+1 on
    blocked: bool = False
    home: tuple[float, float, float] | None = None  # lat, lon, alt once the estimate is ready
    mission: list[ItemInt] = field(default_factory=list)
    current_seq: int = 0
    mission_complete: bool = False
    speed_override_m_s: float | None = None
    guided_target: tuple[float, float] | None = None
    battery_pct: float = 100.0
    distance_m: float = 0.0
    boot_s: float | None = None
    last_s: float | None = None
    _nav: _Nav | None = None
    _do_next: int | None = None
    _jump_counts: dict[int, int] = field(default_factory=dict)
    _events: list[VehicleEvent] = field(default_factory=list)
    _rtl_done: bool = False
    _blocked_cell: Cell | None = None
    _steps: int = 0

    # ---- state -----------------------------------------------------------------------------

    def latlon(self) -> tuple[float, float]:
        return grid_m_to_latlon(self.georef, self.x_m, self.y_m)

    def position_ready(self, now_s: float) -> bool:
        return self.boot_s is not None and now_s - self.boot_s >= self.arming_delay_s

    def mission_present(self) -> bool:
        """ArduPilot's ``mission.present()``: more than item 0 (home)."""
        return len(self.mission) > 1

    def _say(self, severity: int, text: str) -> None:
        self._events.append(Text(severity=severity, text=text))

    def events(self) -> list[VehicleEvent]:
        """What happened since the last call (STATUSTEXTs, items reached)."""
        out, self._events = self._events, []
        return out

    # ---- commands -----------------------------------------------------------------------

    def arm(self, now_s: float, *, force: bool = False) -> tuple[bool, str]:
        """Arm, or say why not (the pre-arm check's STATUSTEXT)."""
        if self.armed:
            return True, ""
        if not force:
            reason = ""
            if not self.position_ready(now_s):
                reason = "PreArm: Need Position Estimate"
            elif self.mode == Mode.AUTO and not self.mission_present():
                reason = "PreArm: No mission loaded in AUTO"
            if reason:
                self._say(WARNING, reason)
                return False, reason
        self.armed = True
        self._say(INFO, "Arming motors")
        return True, ""

    def disarm(self) -> None:
        if self.armed:
            self._say(INFO, "Disarming motors")
        self.armed = False

    def set_mode(self, mode: int) -> bool:
        """Change mode as Rover does; False (and a STATUSTEXT) when the mode refuses."""
        try:
            new = Mode(mode)
        except ValueError:
            self._say(WARNING, "Flight mode change failed")
            return False
        if new == Mode.INITIALISING:
            return False
        if new == Mode.AUTO and not self.mission_present():
            self._say(WARNING, "No Mission. Can't set AUTO.")
            self._say(WARNING, "Flight mode change failed")
            return False
        if new in (Mode.RTL, Mode.SMART_RTL) and self.home is None:
            self._say(WARNING, "Flight mode change failed")
            return False
        if new == Mode.GUIDED and self.mode != Mode.GUIDED:
            # Entering GUIDED holds where the rover is until a target arrives.
            self.guided_target = None
        self.mode = new
        self._rtl_done = False
        self.blocked = False
        if new == Mode.AUTO:
            self._resume_mission()
        return True

    def start_mission(self, first_seq: int = 0) -> bool:
        """MAV_CMD_MISSION_START: AUTO from the first item (or ``first_seq``)."""
        if not self.mission_present():
            self._say(WARNING, "No Mission. Can't set AUTO.")
            return False
        self.current_seq = max(1, first_seq)
        self.mission_complete = False
        self.blocked = False
        self._nav = None
        self._jump_counts.clear()
        if self.mode != Mode.AUTO:
            return self.set_mode(Mode.AUTO)
        self._resume_mission()
        return True

    def set_current(self, seq: int) -> bool:
        """MISSION_SET_CURRENT: go on from item ``seq``."""
        if not 0 <= seq < len(self.mission):
            return False
        self.current_seq = max(1, seq)
        self.mission_complete = False
        self.blocked = False
        self._nav = None
        if self.mode == Mode.AUTO:
            self._resume_mission()
        return True

    def load_mission(self, items: list[ItemInt]) -> None:
        """A new mission was stored: AUTO goes on at the current index if it still exists."""
        self.mission = list(items)
        self.blocked = False
        self._jump_counts.clear()
        self._nav = None
        if self.current_seq >= len(self.mission) or self.current_seq < 1:
            self.current_seq = 1 if self.mission_present() else 0
        if self.mode == Mode.AUTO:
            if self.mission_present():
                self.mission_complete = False
                self._resume_mission()
            else:
                self.mission_complete = True

    def set_home(self, lat_deg: float, lon_deg: float, alt_m: float) -> None:
        self.home = (lat_deg, lon_deg, alt_m)

    def places(self, lat_deg: float, lon_deg: float) -> tuple[float, float] | None:
        """Where the position lies on this map's plane (metres), or None where the map cannot
        place it (off the Earth, or too far for its plane)."""
        try:
            return latlon_to_grid_m(self.georef, lat_deg, lon_deg)
        except GeoreferenceError:
            return None

    def set_guided_target(self, lat_deg: float, lon_deg: float) -> bool:
        """Drive there in GUIDED; False, and nothing changed, for a position the map cannot
        place (a ground station's nonsense must not stop the vehicle's loop)."""
        target = self.places(lat_deg, lon_deg)
        if target is None:
            return False
        self.guided_target = target
        self.blocked = False
        return True

    def set_speed(self, speed_m_s: float) -> None:
        """DO_CHANGE_SPEED; a negative speed means "no change", as in MAVLink."""
        if speed_m_s >= 0:
            self.speed_override_m_s = min(speed_m_s, self.profile.max_speed_m_s)

    @property
    def pump_on(self) -> bool:
        """The pump runs while its servo output is high or its relay is on."""
        return self.pump_servo_pwm >= PUMP_PWM_ON or bool(self.relays & (1 << PUMP_RELAY))

    def set_relay(self, relay: int, on: bool) -> None:
        if not 0 <= relay < 16:
            return
        was = self.pump_on
        self.relays = self.relays | (1 << relay) if on else self.relays & ~(1 << relay)
        self._pump_changed(was)

    def set_servo(self, servo: int, pwm: int) -> None:
        if servo == PUMP_SERVO:
            was = self.pump_on
            self.pump_servo_pwm = pwm
            self._pump_changed(was)

    def _pump_changed(self, was: bool) -> None:
        if self.pump_on != was:
            self._say(INFO, "Pump on" if self.pump_on else "Pump off")

    # ---- mission execution ------------------------------------------------------------

    def _resume_mission(self) -> None:
        if self.mission_complete:
            # AUTO again after the end starts the mission over (AP_Mission::resume).
            self.mission_complete = False
            self.current_seq = 1
            self._jump_counts.clear()
        if self.current_seq < 1:
            self.current_seq = 1
        self._nav = None

    def _local(self, item: ItemInt) -> tuple[float, float] | None:
        if item.x == 0 and item.y == 0:
            # ArduPilot: a waypoint at 0,0 means "here".
            return None
        plain = from_item_int(item)
        return latlon_to_grid_m(self.georef, plain.lat_deg, plain.lon_deg)

    def _start_nav(self, seq: int, now_s: float) -> bool:
        """Find the next navigation command from ``seq`` on (following DO_JUMPs) and start it;
        False when the mission has ended."""
        guard = 0
        while seq < len(self.mission) and guard < 10 * len(self.mission) + 10:
            guard += 1
            item = self.mission[seq]
            if item.command == _DO_JUMP:
                jump_to, repeat = int(item.param1), int(item.param2)
                done = self._jump_counts.get(seq, 0)
                if repeat < 0 or done < repeat:
                    self._jump_counts[seq] = done + 1
                    seq = max(1, jump_to)
                else:
                    seq += 1
                continue
            if item.command in _NAV_COMMANDS:
                here = (self.x_m, self.y_m)
                target: tuple[float, float] | None
                if item.command == 20:
                    target = self._home_local()
                elif item.command == 93:
                    target = None
                else:
                    target = self._local(item)
                radius = item.param2 if item.command == 16 and item.param2 > 0 else None
                hold = item.param1 if item.command in (16, 19, 93) else 0.0
                self._nav = _Nav(
                    seq=seq,
                    command=item.command,
                    target=target,
                    radius_m=radius or self.profile.wp_radius_m,
                    hold_s=max(0.0, hold),
                    origin=here,
                )
                if item.command == 93:
                    self._nav.hold_until_s = now_s + max(0.0, item.param1)
                self.current_seq = seq
                self._do_next = seq + 1
                return True
            # A DO command before any navigation command runs at once.
            self._run_do(item)
            seq += 1
        return False

    def _run_do(self, item: ItemInt) -> None:
        c = item.command
        if c == 178:
            self.set_speed(item.param2)
        elif c == 181:
            self.set_relay(int(item.param1), item.param2 >= 1)
        elif c == 183:
            self.set_servo(int(item.param1), int(item.param2))
        elif c == 179:
            if item.param1 >= 1:
                lat, lon = self.latlon()
                self.set_home(lat, lon, self.alt_m)
            else:
                plain = from_item_int(item)
                self.set_home(plain.lat_deg, plain.lon_deg, plain.alt_m)

    def _run_pending_do(self) -> None:
        """The DO commands after the running nav command, up to the next nav command."""
        while self._do_next is not None and self._do_next < len(self.mission):
            item = self.mission[self._do_next]
            if item.command in _NAV_COMMANDS or item.command == _DO_JUMP:
                break
            self._run_do(item)
            self._do_next += 1
        self._do_next = None

    def _home_local(self) -> tuple[float, float] | None:
        if self.home is None:
            return None
        return latlon_to_grid_m(self.georef, self.home[0], self.home[1])

    def _auto(self, now_s: float) -> tuple[tuple[float, float] | None, bool]:
        """The target AUTO drives to, and whether to stop there."""
        if self.mission_complete or not self.mission_present():
            return None, True
        if self._nav is None and not self._start_nav(self.current_seq, now_s):
            self._complete()
            return None, True
        nav = self._nav
        assert nav is not None
        self._run_pending_do()
        if nav.hold_until_s is not None:
            if now_s >= nav.hold_until_s:
                self._reached(nav, now_s, announce=False)
            return None, True
        if nav.target is None:
            if nav.command == 17:
                return None, True
            self._reached(nav, now_s, announce=True)
            return None, True
        dx, dy = nav.target[0] - self.x_m, nav.target[1] - self.y_m
        dist = math.hypot(dx, dy)
        ox, oy = nav.target[0] - nav.origin[0], nav.target[1] - nav.origin[1]
        passed = (ox * -dx + oy * -dy) > 0 and math.hypot(ox, oy) > 0
        if (dist <= nav.radius_m or passed) and nav.command != 17:
            self._reached(nav, now_s, announce=True, dist_m=dist)
            return None, True
        last = self._is_last_nav(nav.seq)
        return nav.target, last or nav.hold_s > 0 or nav.command == 17

    def _is_last_nav(self, seq: int) -> bool:
        return not any(it.command in _NAV_COMMANDS for it in self.mission[seq + 1 :])

    def _reached(self, nav: _Nav, now_s: float, *, announce: bool, dist_m: float = 0.0) -> None:
        if nav.hold_s > 0 and nav.hold_until_s is None and nav.command != 93:
            # Arrived: wait the item's delay, then count it as reached.
            nav.hold_until_s = now_s + nav.hold_s
            nav.target = None
            self._say(INFO, f"Reached waypoint #{nav.seq}. Delay {nav.hold_s:g}s")
            return
        if announce and nav.hold_until_s is None:
            self._say(INFO, f"Reached waypoint #{nav.seq} dist {dist_m:.0f}m")
        self._events.append(Reached(seq=nav.seq))
        self._nav = None
        if not self._start_nav(nav.seq + 1, now_s):
            self._complete()

    def _complete(self) -> None:
        if not self.mission_complete:
            self.mission_complete = True
            self._nav = None
            self._say(INFO, "Mission Complete")

    # ---- motion ---------------------------------------------------------------------------

    def step(self, now_s: float) -> list[VehicleEvent]:
        """Advance the vehicle to ``now_s`` (in fixed sub-steps) and return its events."""
        if self.boot_s is None:
            self.boot_s = now_s
            self.last_s = now_s
        if self.home is None and self.position_ready(now_s):
            lat, lon = self.latlon()
            self.set_home(lat, lon, self.alt_m)
            self._say(INFO, "EKF3 IMU0 is using GPS")
        assert self.boot_s is not None
        # Whole sub-steps since boot, counted in integers so float sums cannot skip or
        # double one.
        due = math.floor((now_s - self.boot_s) / _SIM_STEP_S + 1e-6)
        while self._steps < due:
            self._steps += 1
            self.last_s = self.boot_s + self._steps * _SIM_STEP_S
            self._substep(_SIM_STEP_S, self.last_s)
        return self.events()

    def _target(self, now_s: float) -> tuple[tuple[float, float] | None, bool]:
        if self.mode == Mode.AUTO:
            return self._auto(now_s)
        if self.mode == Mode.GUIDED:
            return self.guided_target, True
        if self.mode in (Mode.RTL, Mode.SMART_RTL):
            return self._home_local(), True
        return None, True

    def _substep(self, dt: float, now_s: float) -> None:
        p = self.profile
        target, stop_there = self._target(now_s) if self.armed else (None, True)
        cruise = self.speed_override_m_s if self.speed_override_m_s is not None else None
        cruise = min(cruise if cruise is not None else p.cruise_speed_m_s, p.max_speed_m_s)
        v_des, yaw_des = 0.0, 0.0
        if target is not None:
            dx, dy = target[0] - self.x_m, target[1] - self.y_m
            dist = math.hypot(dx, dy)
            arrive_r = min(0.5, p.wp_radius_m)
            if self.mode in (Mode.GUIDED, Mode.RTL, Mode.SMART_RTL) and dist <= arrive_r:
                if self.mode != Mode.GUIDED and not self._rtl_done:
                    self._rtl_done = True
                    self._say(INFO, "Reached destination")
            else:
                bearing = math.degrees(math.atan2(dx, dy))
                err = _wrap_deg(bearing - self.heading_deg)
                yaw_des = err / 0.5
                v_des = cruise
                if stop_there:
                    v_des = min(v_des, math.sqrt(2.0 * p.accel_m_s2 * dist))
                if p.steering == "skid":
                    v_des *= max(0.0, math.cos(math.radians(err))) if abs(err) < 60 else 0.0
                else:
                    v_des *= max(0.3, math.cos(math.radians(err)))
        max_rate = p.max_turn_rate_deg_s
        if p.steering == "ackermann":
            max_rate = min(max_rate, math.degrees(abs(self.speed_m_s) / p.min_turn_radius_m))
        self.yaw_rate_deg_s = max(-max_rate, min(max_rate, yaw_des))
        # Look ahead as far as the rover needs to stop: brake before an obstacle cell.
        stopping_m = self.speed_m_s**2 / (2.0 * p.accel_m_s2) + 0.5
        if self.blocked:
            # Stopped at an obstacle: it stays until given somewhere else to go.
            v_des = 0.0
        elif v_des > 0 and self._obstacle_within(stopping_m + v_des * dt):
            v_des = 0.0
            self._on_blocked()
        dv = max(-p.accel_m_s2 * dt, min(p.accel_m_s2 * dt, v_des - self.speed_m_s))
        self.speed_m_s = max(0.0, self.speed_m_s + dv)
        self.heading_deg = (self.heading_deg + self.yaw_rate_deg_s * dt) % 360.0
        h = math.radians(self.heading_deg)
        nx = self.x_m + self.speed_m_s * dt * math.sin(h)
        ny = self.y_m + self.speed_m_s * dt * math.cos(h)
        here = self.obstacles.cell_of(self.x_m, self.y_m)
        there = self.obstacles.cell_of(nx, ny)
        if there != here and self.obstacles.blocked(there):
            # Never into an obstacle, whatever the braking managed.
            self.speed_m_s = 0.0
            self._blocked_cell = there
            self._on_blocked()
            return
        self.distance_m += math.hypot(nx - self.x_m, ny - self.y_m)
        self.x_m, self.y_m = nx, ny
        drain = (0.02 if self.armed else 0.0) + 0.05 * self.speed_m_s
        self.battery_pct = max(0.0, self.battery_pct - drain * dt / 60.0)

    def _obstacle_within(self, ahead_m: float) -> bool:
        if self.obstacles.grid is None:
            return False
        h = math.radians(self.heading_deg)
        here = self.obstacles.cell_of(self.x_m, self.y_m)
        step = self.obstacles.grid.georef.cell_size_m / 4.0
        n = max(1, math.ceil(ahead_m / step))
        for i in range(1, n + 1):
            d = min(ahead_m, i * step)
            cell = self.obstacles.cell_of(self.x_m + d * math.sin(h), self.y_m + d * math.cos(h))
            if cell != here and self.obstacles.blocked(cell):
                self._blocked_cell = cell
                return True
        return False

    def _on_blocked(self) -> None:
        if not self.blocked:
            self.blocked = True
            cell = self._blocked_cell
            where = f" at cell {cell[0]},{cell[1]}" if cell is not None else ""
            self._say(WARNING, f"Obstacle ahead{where}: stopped")
