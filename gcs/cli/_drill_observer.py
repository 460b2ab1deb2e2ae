"""What a drill sees of itself: the incidents, vehicles and fire, as any Zenoh listener would.

The drill keeps no back door into its parts: it learns everything from ``gcs/incidents``,
``gcs/vehicles/*``, ``sim/world`` and ``sim/vehicles/*``, the same keys an operator's console or
a recording carries. Callbacks run on Zenoh's threads and only update state under a lock.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar, overload

from logs import PayloadError, SimClock, decode, suffix_of

Cell = tuple[int, int]
T = TypeVar("T")
# What the observer keeps of a series (a vehicle's path, the fire's growth) for the pictures:
# enough for a plot, and bounded however long the drill runs.
MAX_SERIES = 20_000
KEYS = ("gcs/incidents", "gcs/vehicles/*", "sim/world", "sim/vehicles/*")
# Incident states in the order a fire goes through them, and the report field each one fills.
STATE_FIELDS = {
    "assigned": "dispatched_s",
    "en_route": "mission_accepted_s",
    "extinguishing": "arrived_s",
    "out": "out_s",
}
_NS_FIELDS = {
    "dispatched_s": "dispatched_ns",
    "mission_accepted_s": "mission_accepted_ns",
    "arrived_s": "arrived_ns",
    "out_s": "out_ns",
}


@dataclass
class IncidentRecord:
    id: str
    cells: list[Cell]
    state: str
    vehicle: int | None
    reason: str | None
    first_alert_s: float | None
    times: dict[str, float | None] = field(
        default_factory=lambda: dict.fromkeys(STATE_FIELDS.values())
    )
    # Every vehicle that reached the fire and pumped, and every one ever sent to it, first
    # first (a large fire takes several).
    fought_by: list[int] = field(default_factory=list)
    sent: list[int] = field(default_factory=list)

    def report_fields(self) -> dict[str, list[int]]:
        """The report's ``vehicles`` (those that fought it) and ``vehicles_sent``."""
        return {"vehicles": list(self.fought_by), "vehicles_sent": list(self.sent)}


class Thinned(Generic[T]):
    """A series kept to at most ``cap`` items, evenly spaced: when it is full, every second item
    goes (the first stays) and from then on only every second new one is kept.

    A drill of hours would otherwise keep every pose and every world it saw; this keeps the
    first, and one in ``stride`` of the rest, the stride doubling each time the series fills.

    Examples
    --------
    >>> s = Thinned[int](cap=4)
    >>> for i in range(10):
    ...     s.append(i)
    >>> list(s), s.stride
    ([0, 4, 8], 4)
    """

    def __init__(self, *, cap: int = MAX_SERIES) -> None:
        if cap < 2:
            raise ValueError(f"a thinned series keeps at least 2 items, not {cap}")
        self.cap = cap
        self.stride = 1
        self._items: list[T] = []
        self._seen = 0

    def append(self, item: T) -> None:
        if self._seen % self.stride == 0:
            self._items.append(item)
            if len(self._items) > self.cap:
                # The items kept are samples 0, stride, 2 stride...; the even ones stay, which
                # are exactly those the doubled stride keeps from now on.
                del self._items[1::2]
                self.stride *= 2
        self._seen += 1

    def __len__(self) -> int:
        return len(self._items)

    def __iter__(self) -> Iterator[T]:
        return iter(self._items)

    @overload
    def __getitem__(self, i: int) -> T: ...
    @overload
    def __getitem__(self, i: slice) -> list[T]: ...
    def __getitem__(self, i: int | slice) -> T | list[T]:
        return self._items[i]


@dataclass
class VehicleTrack:
    sysid: int
    # The path, for the picture (thinned: see Thinned); the distance counts every pose.
    points_m: Thinned[tuple[float, float]] = field(default_factory=Thinned)
    distance_m: float = 0.0
    last: dict[str, Any] = field(default_factory=dict)
    gcs: dict[str, Any] = field(default_factory=dict)
    _at_m: tuple[float, float] | None = None

    def add(self, x_m: float, y_m: float) -> None:
        if self._at_m is not None:
            px, py = self._at_m
            step = math.hypot(x_m - px, y_m - py)
            # Below a centimetre is the pose jittering at rest, not driving.
            if step < 0.01:
                return
            self.distance_m += step
        self._at_m = (x_m, y_m)
        self.points_m.append((x_m, y_m))


@dataclass
class Observer:
    site: str
    clock: SimClock
    lock: threading.Lock = field(default_factory=threading.Lock)
    incidents: dict[str, IncidentRecord] = field(default_factory=dict)
    vehicles: dict[int, VehicleTrack] = field(default_factory=dict)
    world: dict[str, Any] = field(default_factory=dict)
    ever_burning: set[Cell] = field(default_factory=set)
    # sim s, burning, burnt: one a world, thinned (see Thinned)
    growth: Thinned[tuple[float, int, int]] = field(default_factory=Thinned)
    rejected: int = 0

    def on_sample(self, sample: Any) -> None:
        suffix = suffix_of(self.site, str(sample.key_expr))
        try:
            obj = decode(suffix, bytes(sample.payload.to_bytes()))
        except PayloadError:
            with self.lock:
                self.rejected += 1
            return
        with self.lock:
            if suffix == "gcs/incidents":
                self._incidents(obj)
            elif suffix == "sim/world":
                self._world(obj)
            elif suffix.startswith("sim/vehicles/"):
                track = self.vehicles.setdefault(obj["sysid"], VehicleTrack(sysid=obj["sysid"]))
                track.add(obj["x_m"], obj["y_m"])
                track.last = obj
            elif suffix.startswith("gcs/vehicles/"):
                track = self.vehicles.setdefault(obj["sysid"], VehicleTrack(sysid=obj["sysid"]))
                track.gcs = obj

    def _incidents(self, obj: dict[str, Any]) -> None:
        # The list is ground control's whole book: an incident it no longer names merged into
        # another (whose cells it now has). Kept here in its last state ("assigned"), it would
        # hold the drill open to its timeout; the world's own count still says whether anything
        # burns.
        listed = {inc["id"] for inc in obj["incidents"]}
        for gone in [i for i in self.incidents if i not in listed]:
            del self.incidents[gone]
        for inc in obj["incidents"]:
            rec = self.incidents.get(inc["id"])
            if rec is None:
                rec = IncidentRecord(
                    id=inc["id"],
                    cells=[],
                    state=inc["state"],
                    vehicle=None,
                    reason=None,
                    # The sensing instant on the drill's own clock: the simulator's sim_s
                    # stamps move in sensing steps and can lag the shared clock.
                    first_alert_s=round(self.clock.sim_s(int(inc["first_seen_ns"])), 3),
                )
                self.incidents[inc["id"]] = rec
            rec.cells = [(c[0], c[1]) for c in inc["cells"]]
            rec.state, rec.vehicle, rec.reason = inc["state"], inc.get("vehicle"), inc.get("reason")
            on = list(inc.get("vehicles", []))
            if not on and inc.get("vehicle") is not None and rec.state in STATE_FIELDS:
                on = [inc["vehicle"]]  # a ground control that names one vehicle only
            fought = list(inc.get("fought_by", []))
            if "fought_by" not in inc and rec.state in ("extinguishing", "out") and on:
                fought = on
            rec.sent += [v for v in on if v not in rec.sent]
            rec.fought_by += [v for v in fought if v not in rec.fought_by]
            for report_field, ns_field in _NS_FIELDS.items():
                ns = inc.get(ns_field)
                if ns is not None and rec.times[report_field] is None:
                    rec.times[report_field] = round(self.clock.sim_s(int(ns)), 3)
            # Ground control stamps each step; where a payload lacks the stamp, the moment the
            # state was first seen stands in for it.
            state_field = STATE_FIELDS.get(rec.state)
            if state_field and rec.times[state_field] is None:
                rec.times[state_field] = round(self.clock.sim_s(), 3)

    def _world(self, obj: dict[str, Any]) -> None:
        self.world = obj
        self.ever_burning.update((c[0], c[1]) for c in obj["burning"])
        burning = obj.get("burning_count", len(obj["burning"]))
        self.growth.append((obj["sim_s"], burning, obj.get("burnt_count", 0)))

    def burning_now(self) -> int:
        with self.lock:
            if not self.world:
                return 0
            return int(self.world.get("burning_count", len(self.world["burning"])))
