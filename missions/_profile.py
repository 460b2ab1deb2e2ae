"""What a vehicle is told to do at a fire: its speed, how it runs its pump, how long it stays.

The pump is what ArduPilot Rover runs from a mission (``AP_Mission`` executes both for every
vehicle type): ``DO_SET_RELAY`` switches relay ``number`` (ArduPilot numbers relays from 0,
RELAY1 being 0) on and off, ``DO_SET_SERVO`` drives servo output ``number`` (1-based) to a PWM
width. ``NAV_LOITER_TIME`` holds the vehicle at the fire for ``extinguish_time_s``; ArduPilot
stores that time as whole seconds in 16 bits, so the profile insists on whole seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from missions._errors import ProfileError
from missions._items import Cmd, Frame, MissionItem
from missions._mission import AUTOPILOTS, Autopilot

MAX_RELAY = 15  # ArduPilot has RELAY1..RELAY16
MAX_SERVO = 32  # ArduPilot's SERVO1..SERVO32
PWM_RANGE_US = (500, 2500)
MAX_LOITER_S = 65535


@dataclass(frozen=True, slots=True, kw_only=True)
class RelayPump:
    """A pump switched by a relay (``DO_SET_RELAY``: param1 relay, param2 1 on / 0 off)."""

    relay: int = 0

    def __post_init__(self) -> None:
        if not 0 <= self.relay <= MAX_RELAY:
            raise ProfileError(field="relay", value=self.relay, reason=f"must be 0..{MAX_RELAY}")

    def item(self, on: bool) -> MissionItem:
        return MissionItem(
            command=Cmd.DO_SET_RELAY,
            frame=Frame.MISSION,
            param1=float(self.relay),
            param2=1.0 if on else 0.0,
        )


@dataclass(frozen=True, slots=True, kw_only=True)
class ServoPump:
    """A pump driven by a servo output (``DO_SET_SERVO``: param1 output, param2 PWM in µs)."""

    servo: int = 9
    on_pwm_us: int = 1900
    off_pwm_us: int = 1100

    def __post_init__(self) -> None:
        if not 1 <= self.servo <= MAX_SERVO:
            raise ProfileError(field="servo", value=self.servo, reason=f"must be 1..{MAX_SERVO}")
        lo, hi = PWM_RANGE_US
        for name in ("on_pwm_us", "off_pwm_us"):
            value = getattr(self, name)
            if not lo <= value <= hi:
                raise ProfileError(field=name, value=value, reason=f"must be {lo}..{hi} µs")

    def item(self, on: bool) -> MissionItem:
        return MissionItem(
            command=Cmd.DO_SET_SERVO,
            frame=Frame.MISSION,
            param1=float(self.servo),
            param2=float(self.on_pwm_us if on else self.off_pwm_us),
        )


Pump = RelayPump | ServoPump


@dataclass(frozen=True, slots=True, kw_only=True)
class VehicleProfile:
    """How one vehicle drives a fire-response mission.

    Parameters
    ----------
    autopilot : {"ardupilot", "px4"}
        ArduPilot reserves mission item 0 for home; PX4 does not.
    speed_m_s : float
        Ground speed for the mission (``DO_CHANGE_SPEED``).
    acceptance_radius_m : float or None
        ``NAV_WAYPOINT`` param2; None takes half the cell size (inside the cell). ArduPilot
        Rover ignores it and uses its ``WP_RADIUS`` parameter; PX4 honours it.
    pump : RelayPump or ServoPump
        How the pump is switched.
    extinguish_time_s : float
        Time held at the fire with the pump running (``NAV_LOITER_TIME`` param1), whole seconds.
    pump_reach_m : float
        How far from the fire cell's centre the vehicle may stand to fight it; 0 means on the
        fire cell itself (the thesis's actor).
    return_along_path : bool
        Drive the path back before ``NAV_RETURN_TO_LAUNCH``. ArduPilot's RTL drives straight
        home across whatever lies between; retracing the path keeps the return inside the
        planner's cells too.
    """

    autopilot: Autopilot = "ardupilot"
    speed_m_s: float = 2.0
    acceptance_radius_m: float | None = None
    pump: Pump = field(default_factory=RelayPump)
    extinguish_time_s: float = 30.0
    pump_reach_m: float = 0.0
    return_along_path: bool = True

    def __post_init__(self) -> None:
        if self.autopilot not in AUTOPILOTS:
            raise ProfileError(
                field="autopilot", value=self.autopilot, reason=f"use one of {AUTOPILOTS}"
            )
        if not (math.isfinite(self.speed_m_s) and 0 < self.speed_m_s <= 100):
            raise ProfileError(field="speed_m_s", value=self.speed_m_s, reason="must be 0..100")
        r = self.acceptance_radius_m
        if r is not None and not (math.isfinite(r) and r > 0):
            raise ProfileError(field="acceptance_radius_m", value=r, reason="must be > 0")
        t = self.extinguish_time_s
        if not (math.isfinite(t) and t == int(t) and 1 <= t <= MAX_LOITER_S):
            raise ProfileError(
                field="extinguish_time_s",
                value=t,
                reason=f"must be whole seconds, 1..{MAX_LOITER_S}",
            )
        if not (math.isfinite(self.pump_reach_m) and self.pump_reach_m >= 0):
            raise ProfileError(field="pump_reach_m", value=self.pump_reach_m, reason="must be >= 0")

    def acceptance_m(self, cell_size_m: float) -> float:
        """The waypoint acceptance radius on a grid of ``cell_size_m`` cells."""
        return self.acceptance_radius_m if self.acceptance_radius_m is not None else cell_size_m / 2
