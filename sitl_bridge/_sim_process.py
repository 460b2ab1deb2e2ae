"""The world and sensor simulator as a process: the fire, the nodes and their Zenoh traffic.

One loop on the simulation clock (``logs.SimClock``). Every ``step_s`` of sim time it steps the
fire, lets the pumps act and has every node sense; between steps it polls its Zenoh inputs
(drill commands, vehicles' true state, ground control's incident list) and publishes:

- alerts on ``wsan/alerts/<x>/<y>``, reliable, congestion control BLOCK (the default DROP
  loses part of a burst), repeated until acknowledged, backing off from ``repeat_s`` to
  ``repeat_max_s`` of sim time (``sitl_bridge._sensors``);
- readings on ``wsan/readings/<x>/<y>`` every ``readings_period_s`` (0, the default, is off;
  congestion control DROP: a reading is superseded by the next one);
- liveliness tokens on ``wsan/nodes/<x>/<y>``, per live node on a forest of at most
  ``max_node_tokens`` nodes, else per live relay;
- the ground truth on ``sim/world`` every ``world_period_s`` of wall time.

Drill commands are queryables on ``sim/cmd/{ignite,block,wind,fail}``: a JSON request, and a
JSON ``fireline.sim.CmdReply``, always a normal Zenoh reply: ``ok`` true with the result, or
false with a typed error ``{code, message}`` (ground control's convention). Every payload
received is validated; a bad one is logged, counted and dropped. (An incident list superseded
by a newer one before the loop reads it is dropped unread: each is the whole list.)

When the loop falls behind the clock (a step takes longer than its wall budget) it runs the
late steps back to back and reports the lag in the summary.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

import logs
from sitl_bridge._fire import FireParams, Wind
from sitl_bridge._sensors import SensorNetwork, SensorParams
from sitl_bridge._terrain import Terrain
from sitl_bridge._world import CommandError, PumpParams, Sample, VehicleTruth, World

_log = logging.getLogger("sitl_bridge.sim")

VERBS = ("ignite", "block", "wind", "fail")
# sim/world lists at most this many failed nodes (the coverage holes a viewer draws).
MAX_FAILED_LISTED = 10_000


@dataclass(frozen=True, slots=True, kw_only=True)
class Ignition:
    """A fire the scenario lights: a cell at a sim time."""

    cell: tuple[int, int]
    at_s: float = 0.0


@dataclass(frozen=True, slots=True, kw_only=True)
class SimConfig:
    """Everything the simulator process takes besides the terrain, the clock and Zenoh."""

    seed: int = 0
    fire: FireParams = field(default_factory=FireParams)
    sensors: SensorParams = field(default_factory=SensorParams)
    pump: PumpParams = field(default_factory=PumpParams)
    wind: Wind = field(default_factory=Wind)
    ignitions: tuple[Ignition, ...] = ()
    duration_s: float | None = None
    world_period_s: float = 0.5
    readings_period_s: float = 0.0
    snapshot_every_s: float | None = None

    def __post_init__(self) -> None:
        if self.duration_s is not None and not self.duration_s > 0:
            raise ValueError(f"duration {self.duration_s} s must be positive")
        if not self.world_period_s > 0 or self.readings_period_s < 0:
            raise ValueError("the world period must be positive and the readings period >= 0")


@dataclass(frozen=True, slots=True, kw_only=True)
class SimSummary:
    """What a run did: the drill's measure (``history``) and the network's traffic."""

    history: tuple[Sample, ...]
    snapshots: tuple[tuple[float, npt.NDArray[np.uint8]], ...]
    alerts_sent: int
    alerts_undeliverable: int
    readings_sent: int
    nodes_alive: int
    node_alive: npt.NDArray[np.bool_]
    nodes_total: int
    bad_payloads: int
    step_ms_mean: float
    step_ms_max: float
    max_lag_s: float


class SimProcess:
    """The simulator with its Zenoh session; a context manager (closing twice is safe).

    Parameters
    ----------
    terrain : Terrain
        The forest.
    config : SimConfig
        Fire, sensors, pumps, scenario and rates.
    options : logs.ZenohOptions
        Site and endpoints of the Zenoh session.
    clock : logs.SimClock
        The drill's shared clock.
    sign_alert : callable, optional
        Adds a node's signature to each alert before it is sent (:class:`logs.AlertSigner`);
        None sends alerts unsigned.
    """

    def __init__(
        self,
        terrain: Terrain,
        *,
        config: SimConfig,
        options: logs.ZenohOptions,
        clock: logs.SimClock,
        sign_alert: Callable[[dict[str, Any]], dict[str, Any]] | None = None,
    ) -> None:
        import zenoh

        self.config, self.options, self.clock = config, options, clock
        self._sign_alert = sign_alert
        self.site = options.site
        self.world = World.create(
            terrain, seed=config.seed, fire=config.fire, wind=config.wind, pump=config.pump
        )
        # The network draws its own stream so that changing its settings leaves the fire alone.
        self.network = SensorNetwork(
            width=terrain.width,
            height=terrain.height,
            cell_size_m=terrain.grid.resolution_m,
            rng=np.random.default_rng([config.seed, 1]),
            params=config.sensors,
        )
        self._zenoh = zenoh
        self._pending = sorted(config.ignitions, key=lambda i: i.at_s)
        self._next_ignition = 0
        self._tokens: dict[tuple[int, int], Any] = {}
        self._alive_seen = -1
        self._snapshots: list[tuple[float, npt.NDArray[np.uint8]]] = []
        self._step_ms: list[float] = []
        self._max_lag_s = 0.0
        self.bad_payloads = 0
        self.readings_sent = 0
        self._closed = False
        self.session = logs.open_session(options)
        try:
            self._vehicles = self.session.declare_subscriber(
                self._key("sim/vehicles/*"), zenoh.handlers.RingChannel(1024)
            )
            self._incidents = self.session.declare_subscriber(
                self._key("gcs/incidents"), zenoh.handlers.RingChannel(16)
            )
            self._queryables = {
                verb: self.session.declare_queryable(
                    self._key(f"sim/cmd/{verb}"), zenoh.handlers.FifoChannel(256)
                )
                for verb in VERBS
            }
            self._update_tokens()
        except BaseException:
            self.close()
            raise

    def _key(self, suffix: str) -> str:
        return logs.key(self.site, suffix)

    def __enter__(self) -> SimProcess:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        for token in self._tokens.values():
            token.undeclare()
        self._tokens.clear()
        self.session.close()

    # -- the loop --------------------------------------------------------------------------

    def run(self, stop: threading.Event | None = None) -> SimSummary:
        """Run until ``duration_s`` of sim time has passed or ``stop`` is set."""
        stop = stop or threading.Event()
        step_s = self.world.fire.params.step_s
        next_world = time.monotonic()
        next_readings = self.config.readings_period_s
        # Between fire steps the pumps act and the nodes sense at this period (sim s): a fire
        # put out mid-step stops being reported without waiting for the next step.
        sub_s = min(step_s, self.network.params.repeat_s)
        last_sub_s = self.world.time_s
        self._snapshot()
        while not stop.is_set():
            target_s = self.world.time_s + step_s
            if self.config.duration_s is not None and target_s > self.config.duration_s + 1e-9:
                break
            self._poll()
            self._send_due()
            if time.monotonic() >= next_world:
                self.publish_world()
                next_world = time.monotonic() + self.config.world_period_s
            now_s = self.clock.sim_s()
            if now_s < target_s and now_s - last_sub_s >= sub_s:
                self.world.pump_for(now_s - last_sub_s)
                self.network.sense(
                    burning=self.world.fire.burning_flat(), now_s=now_s, dt_s=now_s - last_sub_s
                )
                last_sub_s = now_s
                self._send_due()
            if now_s < target_s:
                wait = min(self.clock.wall_delay_s(target_s - now_s), 0.01)
                stop.wait(wait)
                continue
            self._max_lag_s = max(self._max_lag_s, now_s - target_s)
            self._ignite_scheduled()
            began = time.perf_counter()
            self.world.step()
            self.network.sense(
                burning=self.world.fire.burning_flat(),
                now_s=self.world.time_s,
                dt_s=max(1e-3, self.world.time_s - last_sub_s),
            )
            last_sub_s = self.world.time_s
            self._step_ms.append((time.perf_counter() - began) * 1e3)
            self._send_due()
            if self.network.alive_count() != self._alive_seen:
                self._update_tokens()
            if next_readings > 0 and self.world.time_s >= next_readings - 1e-9:
                self._publish_readings()
                next_readings += self.config.readings_period_s
            self._snapshot()
        self._poll()
        self.publish_world()
        self._snapshot(final=True)
        return self.summary()

    def summary(self) -> SimSummary:
        steps = self._step_ms or [0.0]
        return SimSummary(
            history=tuple(self.world.history),
            snapshots=tuple(self._snapshots),
            alerts_sent=self.network.sent,
            alerts_undeliverable=self.network.undeliverable,
            readings_sent=self.readings_sent,
            nodes_alive=self.network.alive_count(),
            node_alive=self.network.alive.reshape(self.network.height, self.network.width).copy(),
            nodes_total=self.network.size,
            bad_payloads=self.bad_payloads,
            step_ms_mean=float(np.mean(steps)),
            step_ms_max=float(np.max(steps)),
            max_lag_s=self._max_lag_s,
        )

    def _snapshot(self, *, final: bool = False) -> None:
        """Keep the fire's state at every multiple of ``snapshot_every_s`` (and at the end)."""
        every = self.config.snapshot_every_s
        if every is None:
            return
        t = self.world.time_s
        due = t >= len(self._snapshots) * every - 1e-9
        if due or (final and self._snapshots[-1][0] < t):
            self._snapshots.append((t, self.world.fire.state.copy()))

    def _ignite_scheduled(self) -> None:
        """Light every scheduled ignition that is due, in one call (a scenario may hold
        thousands)."""
        due = []
        while self._next_ignition < len(self._pending):
            ignition = self._pending[self._next_ignition]
            if ignition.at_s > self.world.time_s + 1e-9:
                break
            due.append(ignition.cell)
            self._next_ignition += 1
        if due:
            try:
                self.world.ignite(due)
            except CommandError as exc:
                _log.warning("scheduled ignition at %s s: %s", self.world.time_s, exc)

    # -- inputs ----------------------------------------------------------------------------

    def _poll(self) -> None:
        while (sample := self._vehicles.try_recv()) is not None:
            msg = self._decode(sample)
            if msg is not None:
                self.world.update_vehicle(
                    VehicleTruth(
                        sysid=msg["sysid"],
                        x_m=float(msg["x_m"]),
                        y_m=float(msg["y_m"]),
                        pump_on=bool(msg["pump_on"]),
                        sim_s=float(msg["sim_s"]),
                    )
                )
        # Only the newest incident list counts (each one is the whole list), so only it is
        # checked: at forest scale one names 12,000 cells twice. An older one is the fallback
        # when the newest is bad.
        waiting = []
        while (sample := self._incidents.try_recv()) is not None:
            waiting.append(sample)
        latest = None
        for sample in reversed(waiting):
            latest = self._decode(sample)
            if latest is not None:
                break
        if latest is not None:
            # An incident ground control calls out is no acknowledgement: a node of it that
            # still senses fire must report it again.
            cells = [
                c
                for inc in latest["incidents"]
                if inc.get("state") != "out"
                for c in (*inc["cells"], *inc["reported_by"])
            ]
            self.network.acknowledge(np.array(cells, dtype=np.intp).reshape(-1, 2))
        for verb, queryable in self._queryables.items():
            while (query := queryable.try_recv()) is not None:
                self._answer(verb, query)

    def _decode(self, sample: Any) -> dict[str, Any] | None:
        suffix = logs.suffix_of(self.site, str(sample.key_expr))
        try:
            return logs.decode(suffix, sample.payload.to_bytes())
        except logs.PayloadError as exc:
            self.bad_payloads += 1
            _log.warning("%s", exc)
            return None

    def _answer(self, verb: str, query: Any) -> None:
        key = self._key(f"sim/cmd/{verb}")
        try:
            if query.payload is None:
                raise CommandError(verb=verb, code="bad_request", reason="the request is empty")
            try:
                request = logs.decode(f"sim/cmd/{verb}", query.payload.to_bytes())
            except logs.PayloadError as exc:
                raise CommandError(verb=verb, code="bad_request", reason=exc.reason) from None
            result = self.command(verb, request)
        except CommandError as exc:
            self.bad_payloads += exc.code == "bad_request"
            # Ground control's convention (gcs/cmd): a normal reply that says ok false, so a
            # client reads every answer the same way and an error reply means transport trouble.
            body = {"code": exc.code, "message": str(exc)}
            query.reply(key, self._reply(verb, ok=False, error=body))
            return
        query.reply(key, self._reply(verb, ok=True, result=result))

    def _reply(self, verb: str, *, ok: bool, **fields: Any) -> bytes:
        obj = {"version": 1, "verb": verb, "ok": ok, "sim_s": self.world.time_s, **fields}
        return logs.encode(f"sim/cmd/{verb}/reply", obj)

    def command(self, verb: str, request: dict[str, Any]) -> dict[str, Any]:
        """Apply one validated drill command; the result goes into the reply.

        Raises
        ------
        CommandError
            When the command cannot be applied; nothing has changed.
        """
        if verb == "ignite":
            return {"ignited": self.world.ignite(request["cells"])}
        if verb == "block":
            added = self.world.block(request["cells"], firebreak=request.get("firebreak", False))
            return {"blocked": added, "blocked_total": len(self.world.blocked_added)}
        if verb == "wind":
            wind = self.world.set_wind(request["speed_m_s"], request["from_deg"])
            return {"speed_m_s": wind.speed_m_s, "from_deg": wind.from_deg}
        if verb == "fail":
            cells = self.world.check_cells("fail", request["cells"])
            idx = self.network.index_of(cells)
            before = self.network.alive_count()
            self.network.fail_index(idx)
            self._update_tokens()
            return {"failed": before - self.network.alive_count()}
        raise CommandError(verb=verb, code="bad_request", reason=f"unknown verb {verb!r}")

    # -- outputs ---------------------------------------------------------------------------

    def _send_due(self) -> None:
        net = self.network
        # The nodes sense between fire steps too: their clock is the latest sensing.
        now_s = max(self.world.time_s, net.sensed_s)
        due = net.due(now_s=now_s)
        if not due.size:
            return
        # Reliability: session.put takes the Rust default, Reliability::Reliable (a publisher
        # declared with defaults reports RELIABLE). Declaring a publisher per alerting node to
        # say so explicitly cut a 10,000-alert burst from 7,000 to 2,200 alerts/s.
        block = self._zenoh.CongestionControl.BLOCK
        high = self._zenoh.Priority.INTERACTIVE_HIGH
        stamp_ns = self.clock.wall_ns(net.sensed_s)
        for i in due.tolist():
            payload = net.alert(i, stamp_ns=stamp_ns)
            if payload is None:
                net.mark_undeliverable(i, now_s=now_s)
                continue
            if self._sign_alert is not None:
                payload = self._sign_alert(payload)
            suffix = f"wsan/alerts/{payload['x']}/{payload['y']}"
            data = logs.encode(suffix, payload, validate=False)
            self.session.put(self._key(suffix), data, congestion_control=block, priority=high)
            net.mark_sent(i, now_s=now_s, payload_bytes=len(data))
        if net.alive_count() != self._alive_seen:
            self._update_tokens()

    def _publish_readings(self) -> None:
        net = self.network
        stamp_ns = self.clock.wall_ns(net.sensed_s)
        for i in np.flatnonzero(net.alive).tolist():
            x, y = net.cell_of(i)
            suffix = f"wsan/readings/{x}/{y}"
            obj = {
                "version": 1,
                "x": x,
                "y": y,
                "stamp_ns": stamp_ns,
                "sim_s": net.sensed_s,
                "temperature_c": round(float(net.temperature_c[i]), 2),
                "battery_j": round(float(net.battery_j[i]), 6),
            }
            data = logs.encode(suffix, obj, validate=False)
            self.session.put(self._key(suffix), data)
            net.transmit(i, payload_bytes=len(data))
            self.readings_sent += 1
        self._update_tokens()

    def _update_tokens(self) -> None:
        want = self.network.token_cells()
        for cell in [c for c in self._tokens if c not in want]:
            self._tokens.pop(cell).undeclare()
        liveliness = self.session.liveliness()
        for cell in sorted(want - self._tokens.keys()):
            self._tokens[cell] = liveliness.declare_token(
                self._key(f"wsan/nodes/{cell[0]}/{cell[1]}")
            )
        self._alive_seen = self.network.alive_count()

    def world_payload(self) -> dict[str, Any]:
        now_ns = time.time_ns()
        obj = self.world.payload(stamp_ns=now_ns, sim_s=self.world.time_s)
        obj["nodes_alive"] = self.network.alive_count()
        failed = np.flatnonzero(~self.network.alive)[:MAX_FAILED_LISTED]
        obj["nodes_failed"] = [list(self.network.cell_of(int(i))) for i in failed]
        obj["nodes_total"] = self.network.size
        obj["alerts_sent"] = self.network.sent
        return obj

    def publish_world(self) -> None:
        data = logs.encode("sim/world", self.world_payload(), validate=False)
        self.session.put(self._key("sim/world"), data)
