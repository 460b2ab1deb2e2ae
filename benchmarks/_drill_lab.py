"""A drill for benchmarks: the drill's parts, with ground control in this process.

The simulator, the recorder and one rover per vehicle run as their own ``fireline`` processes
(the drill's supervisor starts and stops them), joined by a Zenoh router this process opens on
loopback. Ground control runs here, as ``fireline gcs`` runs it (``run_ground_control`` with the
real MAVLink link over TCP), so that a benchmark can read its decision timings and swap its
assignment rule -- neither of which the ``fireline gcs`` process publishes. Ignitions go through
``sim/cmd/ignite`` as in ``fireline drill``; the fire is watched on ``sim/world`` and
``gcs/incidents`` (the drill's observer).

The fire's physics, the pump and ground control's check default to the bundled drill's
(``gcs/cli/scenarios/default.toml``, ``fireline drill``): a fire step of 3 min, a 60 m pump
reach, 190 s of pumping, and a check of four sensing periods in wall time -- the settings with
which rovers put fires out, so that a drill runs until every fire is out.

Used by ``forest_scale.py`` and ``outcome.py``; not a benchmark itself.
"""

from __future__ import annotations

import asyncio
import contextlib
import importlib
import json
import logging
import math
import os
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from gcs._app import SWITCH_INTERVAL_S, GcsConfig, GroundControl, run_ground_control
from gcs._dispatch import (
    Assignment,
    AssignmentRule,
    DispatchProblem,
    cells_per_pump,
    dispatch,
    nearest_by_path_cost,
    planning_grid,
)
from gcs.cli._drill import WORLD_NICE, _heat_radius_cells
from gcs.cli._supervisor import Supervisor
from logs import SimClock, ZenohOptions, free_tcp_endpoint, key, open_session, suffix_of
from missions import cell_to_latlon
from planners import Georef, Grid
from sitl_bridge._forest import generate_forest

Cell = tuple[int, int]
ORIGIN = (-35.363261, 149.165230)


@dataclass(frozen=True, slots=True, kw_only=True)
class LabDrill:
    """One drill: the map, the vehicles, the fires, the fire's physics and the clock."""

    width: int
    height: int
    map_seed: int
    obstacle_density: float = 0.12
    cell_size_m: float = 10.0
    vehicles: tuple[Cell, ...]
    ignitions: tuple[tuple[Cell, float], ...]  # (cell, drill seconds after ready)
    wind_m_s: float = 2.0
    wind_from_deg: float = 225.0
    seed: int = 1
    speedup: float = 30.0
    horizon_s: float = 7200.0
    fire_step_s: float = 180.0
    burn_time_s: float = 180.0
    pump_reach_m: float = 60.0
    extinguish_time_s: float = 5.0
    pumping_s: float = 190.0
    planner: str = "auto"
    record: bool = True
    # Rectangles of blocked cells drawn over the generated forest, ((x0, y0), (x1, y1))
    # inclusive: walls with a gap, where straight-line distance misleads dispatch.
    walls: tuple[tuple[Cell, Cell], ...] = ()
    # Ground control's --join-cells and --cells-per-vehicle; None: as ``fireline drill`` sets
    # them (the sensors' heat radius, and what the pump covers: ``cells_per_pump``).
    join_cells: int | None = None
    cells_per_vehicle: int | None = None
    # The simulator and the rovers this many steps of CPU priority below ground control and the
    # recorder, as ``fireline drill --world-nice`` runs them (0: the same priority).
    world_nice: int = WORLD_NICE

    @property
    def gcs_join_cells(self) -> int:
        return _heat_radius_cells() if self.join_cells is None else self.join_cells

    @property
    def gcs_cells_per_vehicle(self) -> int:
        if self.cells_per_vehicle is not None:
            return self.cells_per_vehicle
        return cells_per_pump(self.pump_reach_m, self.cell_size_m)

    @property
    def check_s(self) -> float:
        """Ground control's check (wall seconds), as ``fireline drill`` sets it: four sensing
        periods of 10 sim s, at least 1.5 s."""
        return max(1.5, 40.0 / self.speedup)


@dataclass(slots=True)
class LabResult:
    outcome: str  # "all out", "horizon", or "failed: ..."
    drill_s: float
    wall_s: float
    # Cells that ever burnt, by the world's own counters (burnt, extinguished included, plus
    # burning) in the last sample: exact even for a cell put out between two samples.
    ever_burning: int
    burnt: int
    burning_at_end: int
    incidents: list[dict[str, Any]]
    decision_ms: list[float]
    accepted: list[dict[str, Any]]  # per dispatch: alert->accepted ms, items
    peak_rss_mib: float
    rss_by_part_mib: dict[str, float]
    world_rows: list[tuple[float, int, int]] = field(default_factory=list)
    # Drill clock minus the world's own time, sampled as the world arrives (sim seconds).
    world_lag_s: list[float] = field(default_factory=list)
    # Ground control's alert intake: outcomes counted, and the most alerts that waited in its
    # inbox at once.
    alert_counts: dict[str, int] = field(default_factory=dict)
    alert_backlog_max: int = 0
    # Alerts the simulator sent (its last world's count), repeats included.
    alerts_sent: int = 0
    # How far the fire's steps ran behind the drill clock at worst (sim seconds beyond one
    # step), and the longest wall-time gap between two world samples: a loaded machine shows
    # here first.
    step_late_max_s: float = 0.0
    world_gap_max_s: float = 0.0
    # Sim seconds from ready to the sample that first showed every fire out (None: never).
    out_at_s: float | None = None
    # Ground control's timings (gcs._app.DecisionTiming), wall ms: each incident's first
    # dispatch from its first alert, and every dispatch from when it could first be taken.
    first_ms: list[float] = field(default_factory=list)
    decide_ms: list[float] = field(default_factory=list)
    # Every dispatch as ground control timed it: incident, sysid, first, repointed_from,
    # latency_ms (from the first alert), decision_ms (from when it could be taken), waited_ms
    # (first alert to when a vehicle could take it: 0 when one was free), and its stages
    # (DecisionTiming.stages_ms).
    dispatches: list[dict[str, Any]] = field(default_factory=list)


def straight_line(problem: DispatchProblem) -> tuple[Assignment, ...]:
    """Ground control's own rule with straight-line distance in place of planned path cost.

    The peer of ``nearest_by_path_cost``: the same passes (each fire's first vehicle, initial
    attack, the extra places of large fires) and the same greedy order, but every pair keyed
    by the crow's distance from the vehicle to the fire's nearest cell (to the approach cell
    for an extra place), ignoring walls and water. Only the metric differs, so the outcome
    benchmark compares the metric, not the passes. A pair the planner cannot reach still falls
    to the next pair.
    """
    cells = problem.vehicle_cells

    def crow(sysid: int, incident: str) -> float:
        return min(math.dist(cells[sysid], c) for c in problem.incident_cells[incident])

    def cost(sysid: int, incident: str) -> float | None:
        return None if problem.cost(sysid, incident) is None else crow(sysid, incident)

    planned = problem.approach_to

    def approach_to(
        sysid: int, incident: str, apart: tuple[Cell, ...]
    ) -> tuple[float, Cell] | None:
        assert planned is not None
        found = planned(sysid, incident, apart)
        return None if found is None else (math.dist(cells[sysid], found[1]), found[1])

    return nearest_by_path_cost(
        replace(
            problem,
            cost=cost,
            lower_bound=crow,
            approach_to=None if planned is None else approach_to,
        )
    )


RULES: dict[str, AssignmentRule] = {
    "path_cost": nearest_by_path_cost,
    "straight_line": straight_line,
}


@dataclass
class _World:
    """The fire as ``sim/world`` shows it, parsed lightly.

    The drill's observer validates every payload against its schema; here it would run on
    Zenoh's threads, in ground control's process, on payloads of thousands of cells, and
    take the GIL from the ground control being measured. The incidents come from ground
    control's own book instead.
    """

    site: str
    lock: threading.Lock = field(default_factory=threading.Lock)
    world: dict[str, Any] = field(default_factory=dict)
    growth: list[tuple[float, int, int]] = field(default_factory=list)
    arrived: float = 0.0  # time.monotonic() of the last sample
    gap_max_s: float = 0.0

    def on_sample(self, sample: Any) -> None:
        if suffix_of(self.site, str(sample.key_expr)) != "sim/world":
            return
        obj = json.loads(bytes(sample.payload.to_bytes()))
        with self.lock:
            now = time.monotonic()
            if self.arrived:
                self.gap_max_s = max(self.gap_max_s, now - self.arrived)
            self.arrived = now
            self.world = obj
            burning = obj.get("burning_count", len(obj["burning"]))
            self.growth.append((obj["sim_s"], burning, obj.get("burnt_count", 0)))


def _rss_mib(pid: int) -> float:
    with contextlib.suppress(OSError):
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return 0.0


def write_map(drill: LabDrill, path: Path) -> Path:
    keep = [*drill.vehicles, *(c for c, _ in drill.ignitions)]
    text = generate_forest(
        drill.width,
        drill.height,
        seed=drill.map_seed,
        obstacle_density=drill.obstacle_density,
        clear=keep,
    )
    if drill.walls:
        lines = text.splitlines()
        top = lines.index("map") + 1  # the Moving AI header, then rows from the north
        for (x0, y0), (x1, y1) in drill.walls:
            for y in range(y0, y1 + 1):
                row = top + drill.height - 1 - y
                lines[row] = lines[row][:x0] + "@" * (x1 - x0 + 1) + lines[row][x1 + 1 :]
        text = "\n".join(lines) + "\n"
    path.write_text(text, encoding="ascii")
    return path


def run_lab(
    drill: LabDrill,
    run_dir: Path,
    *,
    rule: AssignmentRule = nearest_by_path_cost,
    progress: Callable[[str], None] | None = None,
    ready_timeout_s: float = 180.0,
    stop_above_cells: int | None = None,
    warm: bool = True,
) -> LabResult:
    """Run one drill to its end (every fire out and seen out) or its horizon.

    ``stop_above_cells``: stop (outcome ``"cut off"``) once more cells than this have burnt,
    for a run that is only asked whether it beats that number. ``warm``: plan once on the
    drill's map with its planner before the clock starts, so that no drill pays the compiled
    planners' first load (about 2.5 s of wall time on a loaded 2-core machine, which
    ``fireline gcs`` pays at its first decision) -- the first drill in a process would. The
    process takes ground control's GIL switch interval (``gcs._app.SWITCH_INTERVAL_S``), as
    ``fireline gcs`` does, for the run.
    """
    previous = sys.getswitchinterval()
    sys.setswitchinterval(SWITCH_INTERVAL_S)
    try:
        return asyncio.run(
            _run(drill, run_dir, rule, progress, ready_timeout_s, stop_above_cells, warm)
        )
    finally:
        sys.setswitchinterval(previous)


def _warm_up(grid: Grid, drill: LabDrill) -> None:
    start = drill.vehicles[0]
    fire = drill.ignitions[0][0]
    with contextlib.suppress(Exception):  # a planner that fails here fails in the drill too
        dispatch(
            planning_grid(grid, {fire}),
            {1: start},
            {"warm": (fire,)},
            planner=drill.planner,
            escape=planning_grid(grid, set(), near_fire_cost=1.0),
        )


async def _run(
    drill: LabDrill,
    run_dir: Path,
    rule: AssignmentRule,
    progress: Callable[[str], None] | None,
    ready_timeout_s: float,
    stop_above_cells: int | None,
    warm: bool,
) -> LabResult:
    site = "lab"
    run_dir.mkdir(parents=True, exist_ok=True)
    # A fresh ground control: no incidents restored from an earlier run in this folder.
    (run_dir / "gcs-state.json").unlink(missing_ok=True)
    map_path = write_map(drill, run_dir / "forest.map")
    georef = Georef(
        origin_lat_deg=ORIGIN[0], origin_lon_deg=ORIGIN[1], cell_size_m=drill.cell_size_m
    )
    grid = await asyncio.to_thread(Grid.from_file, str(map_path), georef=georef)
    if warm:
        await asyncio.to_thread(_warm_up, grid, drill)
    clock = SimClock(speedup=drill.speedup)
    router = free_tcp_endpoint()
    session = await asyncio.to_thread(
        open_session, ZenohOptions(site=site, mode="router", listen=(router,))
    )
    observer = _World(site=site)
    subs = [session.declare_subscriber(key(site, "sim/world"), observer.on_sample)]
    common = ["--site", site, "--zenoh-mode", "client", "--connect", router]
    tclock = ["--speedup", f"{drill.speedup:g}", "--epoch-ns", str(clock.epoch_ns)]
    geo = ["--map", str(map_path), f"--origin={ORIGIN[0]},{ORIGIN[1]}",
           "--cell-size", f"{drill.cell_size_m:g}"]  # fmt: skip
    wall0 = time.monotonic()
    rss_peak = 0.0
    rss_parts: dict[str, float] = {}
    decision_ms: list[float] = []
    first_ms: list[float] = []  # each incident's first dispatch, from its first alert
    decide_ms: list[float] = []  # every dispatch, from when it could be taken (decision_s)
    dispatches: list[dict[str, Any]] = []
    accepted: list[dict[str, Any]] = []
    outcome = "horizon"
    ignited: list[tuple[Cell, float]] = []
    # Wall clock (ns) once the simulator had answered the last ignition: a world sample
    # stamped later was computed with every fire lit.
    lit_ns = 0
    out_at_s: float | None = None
    step_late = 0.0
    perf_to_wall = time.time_ns() - time.perf_counter_ns()
    world_lag: list[float] = []
    ready_s = 0.0
    incidents: list[dict[str, Any]] = []
    alert_counts: dict[str, int] = {}
    backlog = 0
    # Ground control's log beside the parts' logs (it runs here, not as a child).
    (run_dir / "logs").mkdir(parents=True, exist_ok=True)
    handler = logging.FileHandler(run_dir / "logs" / "gcs.log")
    handler.setFormatter(logging.Formatter("%(asctime)s %(name)s %(levelname)s %(message)s"))
    gcs_log = logging.getLogger("gcs")
    gcs_log.addHandler(handler)
    gcs_log.setLevel(logging.INFO)
    gcs_log.propagate = False
    with Supervisor(run_dir / "logs") as sup:
        if drill.record:
            sup.start("record", ["record", *common, "--out", str(run_dir / "drill.mcap")])
        sup.start(
            "sim",
            ["sim", *common, *tclock, "--map", str(map_path),
             "--cell-size", f"{drill.cell_size_m:g}", "--seed", str(drill.seed),
             "--step", f"{drill.fire_step_s:g}", "--burn-time", f"{drill.burn_time_s:g}",
             "--pump-reach", f"{drill.pump_reach_m:g}",
             "--extinguish-time", f"{drill.extinguish_time_s:g}",
             "--wind", f"{drill.wind_m_s:g},{drill.wind_from_deg:g}"],
            nice=drill.world_nice,
        )  # fmt: skip
        connections = []
        rovers = []
        for i, cell in enumerate(drill.vehicles):
            port = int(free_tcp_endpoint().rsplit(":", 1)[1])
            lat, lon = cell_to_latlon(georef, cell)
            args = ["sitl", "-I", str(i), "--port", str(port),
                    f"--home={lat:.7f},{lon:.7f},0,0", *common, *tclock, *geo]  # fmt: skip
            rovers.append(sup.start(f"sitl{i}", args, nice=drill.world_nice))
            connections.append(f"tcp:127.0.0.1:{port}")
        # Ground control backs off 1, 2, 4, 8 s while a rover is not yet listening: waiting
        # for every rover to say it listens saves that wait in every drill.
        await _listening(sup, rovers, time.monotonic() + ready_timeout_s)
        link: Any = importlib.import_module("gcs.link")
        config = GcsConfig(
            grid=grid,
            connections=tuple(connections),
            zenoh=ZenohOptions(site=site, mode="client", connect=(router,)),
            planner=drill.planner,
            state_file=str(run_dir / "gcs-state.json"),
            extinguish_s=drill.pumping_s,
            check_s=drill.check_s,
            join_cells=drill.gcs_join_cells,
            cells_per_vehicle=drill.gcs_cells_per_vehicle,
        )
        ready: asyncio.Future[GroundControl] = asyncio.get_running_loop().create_future()

        def serving(g: GroundControl) -> None:
            if not ready.done():
                ready.set_result(g)

        gcs_task = asyncio.create_task(
            run_ground_control(
                config,
                lambda c: link.connect(c),
                rule=rule,
                started=serving,
            )
        )
        try:
            gcs = await asyncio.wait_for(asyncio.shield(ready), ready_timeout_s)
            deadline = time.monotonic() + ready_timeout_s
            # Ready: every vehicle linked, and the simulator publishing its world. Ground control
            # knows a vehicle only once it has linked: count them, or an empty table is "all".
            while (
                len(gcs.vehicles) < len(drill.vehicles)
                or not all(t.state.link == "ok" for t in gcs.vehicles.values())
                or not observer.world
            ):
                _check(sup)
                if time.monotonic() > deadline:
                    raise TimeoutError("the vehicles never linked")
                await asyncio.sleep(0.2)
            # The drill's time zero is the first fire step after ready: the fire steps every
            # ``fire_step_s`` of the clock from its epoch, and an ignition's phase within a step
            # (whether the fire spreads once more before a vehicle arrives) otherwise varies
            # with the start-up time from run to run -- at one vehicle and one fire, 1 cell
            # burnt in one run and 5 in the next.
            ready_s = math.ceil(clock.sim_s() / drill.fire_step_s) * drill.fire_step_s
            events = sorted((ready_s + at, c) for c, at in drill.ignitions)
            seen_timings = 0
            last_world = None
            last_print = 0.0
            last_rss = 0.0
            while True:
                _check(sup)
                now = clock.sim_s()
                while events and events[0][0] <= now:
                    _, cell = events.pop(0)
                    reply = await asyncio.to_thread(_ignite, session, site, cell)
                    if not reply or not reply.get("ok"):
                        raise RuntimeError(f"the simulator refused to ignite {cell}: {reply}")
                    ignited.append((cell, now))
                    lit_ns = time.time_ns()
                timings = list(gcs.timings)
                for t in timings[seen_timings:]:
                    if not t.received_perf_ns:
                        continue  # an incident restored from a state file: no alert timed
                    mission = gcs.vehicles[t.sysid].mission
                    decision_ms.append(t.latency_s * 1e3)
                    if t.first:
                        first_ms.append(t.latency_s * 1e3)
                    decide_ms.append(t.decision_s * 1e3)
                    dispatches.append(
                        {
                            "incident": t.incident,
                            "sysid": t.sysid,
                            "first": t.first,
                            "repointed_from": t.repointed_from,
                            "latency_ms": t.latency_s * 1e3,
                            "decision_ms": t.decision_s * 1e3,
                            "waited_ms": max(0, t.ready_perf_ns - t.received_perf_ns) / 1e6,
                            "plan_ms": t.plan_s * 1e3,
                            "stages_ms": t.stages_ms(),
                            "received_perf_ns": t.received_perf_ns,
                            "upload_started_perf_ns": t.upload_started_perf_ns,
                        }
                    )
                    accepted.append(
                        {
                            "incident": t.incident,
                            "sysid": t.sysid,
                            "received_wall_ns": t.received_perf_ns + perf_to_wall,
                            "items": len(mission.items) if mission else None,
                            "plan_s": t.plan_s,
                        }
                    )
                seen_timings = len(timings)
                with observer.lock:
                    w_now = observer.world.get("sim_s")
                if w_now is not None and w_now != last_world:
                    world_lag.append(clock.sim_s() - float(w_now))
                    last_world = w_now
                # The world's time moves in fire steps; a step later than its time shows the
                # simulator falling behind the clock (counted once it has caught up with the
                # clock it started behind).
                if w_now is not None and float(w_now) >= ready_s - drill.fire_step_s:
                    step_late = max(step_late, clock.sim_s() - float(w_now) - drill.fire_step_s)
                backlog = max(backlog, gcs.inbox.peak)
                if time.monotonic() - last_rss >= 1.0:
                    parts = {c.name: _rss_mib(c.process.pid) for c in sup.children}
                    parts["lab (router, ground control)"] = _rss_mib(os.getpid())
                    total = sum(parts.values())
                    if total > rss_peak:
                        rss_peak, rss_parts = total, parts
                    last_rss = time.monotonic()
                if _all_out(observer, lit_ns, len(ignited), len(drill.ignitions)):
                    outcome = "all out"
                    out_at_s = now - ready_s
                    break
                if now >= ready_s + drill.horizon_s:
                    break
                if stop_above_cells is not None and _burnt_ever(observer) > stop_above_cells:
                    outcome = "cut off"
                    break
                if progress and time.monotonic() - last_print > 5:
                    with observer.lock:
                        w = dict(observer.world)
                    states = [i.state.value for i in gcs.book.all()]
                    progress(
                        f"drill {now - ready_s:7.0f} s | burning {w.get('burning_count', '?')} "
                        f"burnt {w.get('burnt_count', '?')} | incidents {states}"
                    )
                    last_print = time.monotonic()
                await asyncio.sleep(0.05)
            for d in dispatches:
                # This dispatch's own MISSION_ACK: the first of that vehicle for that fire
                # after its upload began.
                mine, since = (d["incident"], d["sysid"]), d["upload_started_perf_ns"]
                acks = [
                    m
                    for m in gcs.acceptances
                    if (m.incident, m.sysid) == mine and m.accepted_perf_ns >= since
                ]
                ack = acks[0] if acks else None
                d["items"] = None if ack is None else ack.items
                d["accepted_ms"] = (
                    None if ack is None else (ack.accepted_perf_ns - d["received_perf_ns"]) / 1e6
                )
                d["upload_ms"] = (
                    None
                    if ack is None
                    else (ack.accepted_perf_ns - d["upload_started_perf_ns"]) / 1e6
                )
            for a in accepted:
                inc = gcs.book.get(a["incident"])
                acc = getattr(inc, "accepted_ns", None)
                a["alert_to_accepted_ms"] = (
                    (acc - a["received_wall_ns"]) / 1e6 if acc and a["received_wall_ns"] else None
                )
            alert_counts = dict(gcs.intake.counts)
            incidents = [
                {"id": i.id, "state": i.state.value, "vehicle": i.vehicle, "cells": len(i.cells)}
                for i in gcs.book.all()
            ]
        except (TimeoutError, RuntimeError) as exc:
            outcome = f"failed: {exc}"
        finally:
            for s in subs:
                s.undeclare()
            gcs_task.cancel()
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await gcs_task
        drill_s = clock.sim_s() - ready_s
    await asyncio.to_thread(session.close)
    gcs_log.removeHandler(handler)
    handler.close()
    ever = _burnt_ever(observer)
    with observer.lock:
        world = dict(observer.world)
        rows = list(observer.growth)
        gap = observer.gap_max_s
    return LabResult(
        outcome=outcome,
        drill_s=drill_s,
        wall_s=time.monotonic() - wall0,
        ever_burning=ever,
        burnt=int(world.get("burnt_count", 0)),
        burning_at_end=int(world.get("burning_count", len(world.get("burning", [])))),
        incidents=incidents,
        decision_ms=decision_ms,
        first_ms=first_ms,
        decide_ms=decide_ms,
        dispatches=dispatches,
        accepted=accepted,
        peak_rss_mib=rss_peak,
        rss_by_part_mib=rss_parts,
        world_rows=rows,
        world_lag_s=world_lag,
        alert_counts=alert_counts,
        alert_backlog_max=backlog,
        alerts_sent=int(world.get("alerts_sent", 0)),
        step_late_max_s=max(0.0, step_late),
        world_gap_max_s=gap,
        out_at_s=out_at_s,
    )


async def _listening(sup: Supervisor, rovers: list[Any], deadline: float) -> None:
    """Wait until every rover has printed its ``fireline sitl: rover ... on tcp:`` line."""
    waiting = list(rovers)
    while waiting:
        _check(sup)
        waiting = [
            c
            for c in waiting
            if "fireline sitl: rover" not in c.log_path.read_text(errors="replace")
        ]
        if waiting and time.monotonic() > deadline:
            raise TimeoutError(f"{waiting[0].name} never listened")
        await asyncio.sleep(0.1)


def _check(sup: Supervisor) -> None:
    dead = sup.dead()
    if dead:
        c = dead[0]
        tail = c.log_path.read_text(errors="replace").strip().splitlines()[-5:]
        raise RuntimeError(f"{c.name} exited with {c.process.returncode}: " + " | ".join(tail))


def _ignite(session: Any, site: str, cell: Cell) -> dict[str, Any] | None:
    """Strike a match through ``sim/cmd/ignite``; the simulator's reply (None: no answer)."""
    request = json.dumps({"version": 1, "cells": [list(cell)]}).encode()
    for _ in range(3):  # a loaded machine can miss a query's timeout; the reply says why
        # A million-node simulator answers between its steps: give it the drill's patience.
        for reply in session.get(key(site, "sim/cmd/ignite"), payload=request, timeout=30.0):
            sample = reply.ok if reply.ok is not None else reply.err
            try:
                out: dict[str, Any] = json.loads(bytes(sample.payload.to_bytes()))
            except ValueError:
                break  # Zenoh's own error reply (a timeout): not the simulator's; ask again
            return out
    return None


def _burnt_ever(observer: _World) -> int:
    """Cells that ever burnt by the last world sample: burnt (extinguished too) plus burning."""
    with observer.lock:
        w = observer.world
        return int(w.get("burnt_count", 0)) + int(w.get("burning_count", len(w.get("burning", []))))


def _all_out(observer: _World, lit_ns: int, ignited: int, want: int) -> bool:
    """Every ignition struck, and a world sample computed after the last shows no fire.

    The sample's ``stamp_ns`` (wall clock, taken as it is built) orders it after the
    simulator's answer to the last ignition; its ``sim_s`` cannot, as it moves in fire steps.
    A fire put out before any sample showed it burning still counts (in ``burnt_count``).
    """
    if ignited < want:
        return False
    with observer.lock:
        world = observer.world
        if not world or int(world["stamp_ns"]) <= lit_ns:
            return False
        return not world.get("burning_count", len(world["burning"]))
