"""``fireline drill``: the whole fire-response system on one machine, every part real.

The drill starts each part as its own ``fireline`` process on loopback -- the recorder, the
world and sensor simulator, one simulated rover per vehicle, ground control -- joined only by
Zenoh (through the drill's own router, which operators can join, or with ``--router`` through a
running ``fireline router``, every part its client) and MAVLink (ground control to each rover
over TCP). It then plays the scenario's events (ignitions, new obstacles, failed
sensors) through the simulator's ``sim/cmd`` queryables, exactly as an operator's ``fireline
ignite`` would, watches the drill over Zenoh, and ends when every fire is out and every vehicle
is home (or the scenario's time is up). Then it stops everything, newest first, and writes the
report.

Drill time is the shared simulation clock: every process gets the same ``--epoch-ns`` and
``--speedup``. Scenario times count from the moment every part is ready, so a slow start
shifts the whole drill rather than squeezing it.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import shutil
import signal
import sys
import time
from pathlib import Path
from typing import Any

from gcs.cli._args import EXIT_BAD_INPUT, EXIT_NO_RESULT, EXIT_OK, fail

READY_TIMEOUT_S = 90.0
# A forest of a million cells takes minutes to build before the simulator's first world.
WORLD_TIMEOUT_S = 300.0
# The simulator answers sim/cmd/* between fire steps; a step of a 1000 x 1000 forest takes
# seconds on a loaded machine, so a command waits this long before the drill calls it failed.
SIM_QUERY_TIMEOUT_S = 30.0
# How long the drill waits for --router to accept it before saying it cannot reach it.
ROUTER_TIMEOUT_S = 10.0
# How long the recorder may take to stop: it drains its backlog (at most 32 MiB, some 70,000
# alerts) and writes the summary of every channel. The parts' 5 s is too short on a loaded
# machine: a 1-hour soak at load 12 ended with a recording whose summary was unreadable.
RECORD_GRACE_S = 60.0
# Within this many cells of where it started, a vehicle counts as home.
HOME_RADIUS_CELLS = 2.5
# How many steps of CPU priority (nice) the simulated world -- the simulator and every rover --
# runs below the drill, ground control and the recorder (--world-nice; 0: the same). In the
# field the sensors and the rovers are other machines; on one machine they take the CPU from
# ground control's decisions. Off by default: at forest scale on 2 cores a lowered world fell
# further behind the clock (at 10: 35-51 s of wall time against 5-11 s; at 3: 14 s) and the
# lowered rovers slowed the uploads (docs/scale.md, BENCHMARKS.md "Forest scale").
WORLD_NICE = 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    from logs import DEFAULT_ENDPOINT, DEFAULT_SITE

    p = sub.add_parser(
        "drill",
        help="run a whole fire-response drill on this machine",
        description="Run a fire-response drill: the simulated forest and sensors, simulated "
        "rovers, ground control and the recorder, each its own process, joined by Zenoh and "
        "MAVLink. With no arguments it runs the bundled scenario (two rovers, one spreading "
        "fire, a 1 km forest) in about a minute.",
        epilog="example: fireline drill --speedup 40 --record drill.mcap --report report.json "
        "--plot out/",
    )
    p.add_argument("--scenario", metavar="FILE", help="scenario TOML (default: the bundled one)")
    p.add_argument("--speedup", type=float, help="simulation speed-up (default: the scenario's)")
    p.add_argument("--vehicles", type=int, metavar="N", help="number of rovers at the base")
    p.add_argument("--planner", help="ground control's planner (default: the scenario's)")
    p.add_argument("--record", metavar="FILE.mcap", help="recording (default: in the run folder)")
    p.add_argument("--report", metavar="FILE.json", help="report (default: in the run folder)")
    p.add_argument("--plot", metavar="DIR", help="write PNGs of the burnt area, paths and growth")
    p.add_argument("--out", metavar="DIR", help="run folder (default: out/drill-<time>)")
    p.add_argument("--site", default=DEFAULT_SITE, help=f"site name (default {DEFAULT_SITE})")
    p.add_argument(
        "--listen",
        metavar="ENDPOINT",
        help=f"where the drill's Zenoh router listens, for operators (default {DEFAULT_ENDPOINT})",
    )
    p.add_argument(
        "--router",
        metavar="ENDPOINT",
        help="join this running 'fireline router' instead of being the router: the drill and "
        "every part are its Zenoh clients (no --listen)",
    )
    p.add_argument(
        "--zenoh-mode",
        choices=("peer", "client"),
        help="how the parts join the router: peer (default with the drill's own router) or "
        "client (only through the router; the default with --router)",
    )
    p.add_argument(
        "--signing-key",
        metavar="FILE",
        help="sign MAVLink between ground control "
        "and the rovers with this key (see 'fireline keygen')",
    )
    p.add_argument(
        "--alert-keys",
        metavar="FILE",
        help="sensor-node keys (JSON, mode 0600): the simulator signs every alert, ground "
        "control refuses any alert not signed by one (see docs/security.md)",
    )
    p.add_argument(
        "--world-nice",
        type=int,
        default=WORLD_NICE,
        metavar="N",
        help="run the simulated world (the simulator and every rover) N steps of CPU priority "
        "below ground control and the recorder, 0..19; 0: the same priority "
        f"(default {WORLD_NICE})",
    )
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.set_defaults(run=run_drill)


def run_drill(args: argparse.Namespace) -> int:
    from gcs.cli._scenario import ScenarioError, load_scenario
    from gcs.cli._supervisor import NICE_MAX
    from logs import LogError, read_alert_keys, read_key_file
    from planners import PlanningError

    if not 0 <= args.world_nice <= NICE_MAX:
        return fail(
            f"--world-nice {args.world_nice} must be 0..{NICE_MAX} (0: the simulated world at "
            "the drill's own priority): the drill only lowers it, it never raises a priority",
            EXIT_BAD_INPUT,
        )
    if args.router and args.listen:
        return fail(
            "--router joins a running router and --listen makes the drill one: give one of them",
            EXIT_BAD_INPUT,
        )
    try:
        # A bad key file is the user's to fix now, not a part's exit status half a minute in.
        if args.signing_key:
            read_key_file(args.signing_key)
        if args.alert_keys:
            read_alert_keys(args.alert_keys)
    except LogError as exc:
        return fail(str(exc), EXIT_BAD_INPUT)
    try:
        scenario = load_scenario(args.scenario)
        run_dir = Path(args.out or f"out/drill-{time.strftime('%Y%m%d-%H%M%S')}")
        drill = _Drill.prepare(scenario, args, run_dir)
    except (ScenarioError, PlanningError, ValueError, OSError) as exc:
        return fail(str(exc), EXIT_BAD_INPUT)
    return drill.run()


class _Drill:
    """One drill run: the prepared world, the processes, the observer and the report."""

    def __init__(
        self,
        *,
        scenario: Any,
        args: argparse.Namespace,
        run_dir: Path,
        map_path: Path,
        grid: Any,
        georef: Any,
    ) -> None:
        from logs import SimClock

        self.scenario, self.args, self.run_dir = scenario, args, run_dir
        self.map_path, self.grid, self.georef = map_path, grid, georef
        self.clock = SimClock(speedup=scenario.speedup)
        self.observer: Any = None
        self.ignited: list[tuple[tuple[int, int], float]] = []
        self.ready_s = 0.0

    @property
    def endpoint(self) -> str:
        """Where every part (and an operator) joins Zenoh: a running router, or the drill's."""
        from logs import DEFAULT_ENDPOINT

        return str(self.args.router or self.args.listen or DEFAULT_ENDPOINT)

    @property
    def parts_mode(self) -> str:
        return str(self.args.zenoh_mode or ("client" if self.args.router else "peer"))

    @classmethod
    def prepare(cls, scenario: Any, args: argparse.Namespace, run_dir: Path) -> _Drill:
        from dataclasses import replace

        from gcs.cli._scenario import ScenarioError, VehicleSpec
        from planners import Georef, Grid
        from sitl_bridge._forest import generate_forest

        if args.speedup is not None:
            if not 0 < args.speedup <= 1000:
                raise ValueError(f"--speedup {args.speedup} must be in (0, 1000]")
            scenario = replace(scenario, speedup=args.speedup)
        if args.planner:
            scenario = replace(scenario, planner=args.planner)
        if args.vehicles is not None:
            if not 1 <= args.vehicles <= 16:
                raise ValueError(f"--vehicles {args.vehicles} must be 1..16")
            bx, by = scenario.base
            specs = [
                scenario.vehicles[i]
                if i < len(scenario.vehicles)
                else VehicleSpec(cell=(bx + 2 * (i % 4), by + 2 * (i // 4)))
                for i in range(args.vehicles)
            ]
            scenario = replace(scenario, vehicles=tuple(specs))
        georef = Georef(
            origin_lat_deg=scenario.origin_lat_deg,
            origin_lon_deg=scenario.origin_lon_deg,
            cell_size_m=scenario.cell_size_m,
            rotation_deg=scenario.rotation_deg,
        )
        run_dir.mkdir(parents=True, exist_ok=True)
        map_path = run_dir / "forest.map"
        if scenario.map_file is not None:
            shutil.copyfile(scenario.map_file, map_path.with_suffix(scenario.map_file.suffix))
            map_path = map_path.with_suffix(scenario.map_file.suffix)
        else:
            gen = scenario.generate
            keep = [
                scenario.base,
                *(v.cell for v in scenario.vehicles),
                *(i.cell for i in scenario.ignitions),
            ]
            map_path.write_text(
                generate_forest(
                    gen["width"],
                    gen["height"],
                    seed=gen.get("seed", scenario.seed),
                    obstacle_density=gen.get("obstacle_density", 0.12),
                    clear=keep,
                ),
                encoding="ascii",
            )
        grid = Grid.from_file(str(map_path), georef=georef)
        for what, cells in (
            ("base", [scenario.base]),
            ("vehicles", [v.cell for v in scenario.vehicles]),
            ("ignitions", [i.cell for i in scenario.ignitions]),
            ("obstacles", [o.cell for o in scenario.obstacles]),
            ("sensor_failures", [f.cell for f in scenario.sensor_failures]),
        ):
            for c in cells:
                if not grid.in_bounds(c):
                    raise ScenarioError(
                        source=scenario.source,
                        reason=(
                            f"{what}: cell {c[0]},{c[1]} is outside the {grid.width} x "
                            f"{grid.height} map"
                        ),
                    )
        for v in scenario.vehicles:
            if not grid.is_free(v.cell):
                raise ScenarioError(
                    source=scenario.source,
                    reason=f"vehicles: cell {v.cell[0]},{v.cell[1]} is blocked",
                )
        return cls(
            scenario=scenario,
            args=args,
            run_dir=run_dir,
            map_path=map_path,
            grid=grid,
            georef=georef,
        )

    # -- the run ------------------------------------------------------------------------------

    def run(self) -> int:
        """The drill; SIGINT (Ctrl-C) or SIGTERM stops it cleanly (exit 128 + the signal)."""
        from gcs.cli._supervisor import interrupted_by

        with interrupted_by((signal.SIGINT, signal.SIGTERM)) as caught:
            code = self._run()
        return 128 + caught[0] if caught and code == 130 else code

    def _run(self) -> int:
        from gcs.cli._drill_observer import KEYS, Observer
        from gcs.cli._supervisor import Supervisor
        from logs import ZenohOptions, key, open_session

        sc, args = self.scenario, self.args
        mcap_path = Path(args.record) if args.record else self.run_dir / "drill.mcap"
        report_path = Path(args.report) if args.report else self.run_dir / "report.json"
        clock = self.clock
        observer = self.observer = Observer(site=args.site, clock=clock)
        try:
            if args.router:
                session = open_session(
                    ZenohOptions(
                        site=args.site,
                        mode="client",
                        connect=(args.router,),
                        connect_timeout_s=ROUTER_TIMEOUT_S,
                    )
                )
            else:
                session = open_session(
                    ZenohOptions(site=args.site, mode="router", listen=(self.endpoint,))
                )
        except Exception as exc:  # zenoh's ZError: the port is taken, the router is not there
            if args.router:
                return fail(
                    f"cannot reach the router at {args.router} ({exc}); start one with "
                    f"'fireline router --listen {args.router}'"
                )
            return fail(
                f"cannot listen on {self.endpoint} ({exc}); is another drill running? "
                "choose another with --listen tcp/127.0.0.1:PORT"
            )
        wall_start = time.monotonic()
        outcome = "interrupted"
        with session, Supervisor(self.run_dir / "logs") as sup:
            print(
                f"fireline drill: site {args.site!r}, scenario {sc.name!r}, speed-up "
                f"{sc.speedup:g}x, {len(sc.vehicles)} vehicles, planner {sc.planner}"
            )
            via = f"the router at {args.router}" if args.router else "the drill's own router"
            print(f"  zenoh: through {via}, the parts join as {self.parts_mode}s")
            print(f"  operators: fireline status --site {args.site} --connect {self.endpoint}")
            print(
                f"  run folder {self.run_dir} (process logs in {self.run_dir / 'logs'})", flush=True
            )
            subs = [session.declare_subscriber(key(args.site, k), observer.on_sample) for k in KEYS]
            try:
                self._launch(sup, mcap_path)
                ready_s = self._wait_ready(session, sup)
                outcome = self._play(session, sup, observer, ready_s)
            except _PartFailedError as exc:
                outcome = f"failed: {exc}"
            except KeyboardInterrupt:
                outcome = "interrupted"
            finally:
                for s in subs:
                    s.undeclare()
            if not args.quiet:
                print(flush=True)
        wall_s = time.monotonic() - wall_start
        report = self._report(observer, outcome, mcap_path, wall_s)
        report_path.parent.mkdir(parents=True, exist_ok=True)
        report_path.write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
        self._print_report(report, report_path, mcap_path)
        if args.plot:
            from gcs.cli._drill_report import plot_drill

            plot_drill(self.grid, observer, Path(args.plot), clock)
            print(f"pictures in {args.plot}")
        if outcome == "interrupted":
            return 130
        return EXIT_OK if report["summary"]["all_out"] else EXIT_NO_RESULT

    def _launch(self, sup: Any, mcap_path: Path) -> None:
        from gcs._dispatch import cells_per_pump
        from logs import free_tcp_endpoint
        from missions import cell_to_latlon

        sc, args = self.scenario, self.args
        common = ["--site", args.site, "--connect", self.endpoint, "--zenoh-mode", self.parts_mode]
        clock = ["--speedup", f"{sc.speedup:g}", "--epoch-ns", str(self.clock.epoch_ns)]
        geo = [
            "--map",
            str(self.map_path),
            f"--origin={sc.origin_lat_deg},{sc.origin_lon_deg}",
            "--cell-size",
            f"{sc.cell_size_m:g}",
        ]
        sup.start(
            "record",
            [
                "record",
                *common,
                "--out",
                str(mcap_path),
                "--speedup",
                f"{sc.speedup:g}",
                "--map",
                str(self.map_path),
                "--planner",
                sc.planner,
                "--scenario",
                sc.name,
                "--cell-size",
                f"{sc.cell_size_m:g}",
            ],
            grace_s=RECORD_GRACE_S,
        )
        # The same file on both sides: the simulator's nodes sign, ground control verifies.
        alert_keys = ["--alert-keys", args.alert_keys] if args.alert_keys else []
        self._start_world(
            sup,
            "sim",
            [
                "sim",
                *common,
                *clock,
                "--map",
                str(self.map_path),
                "--cell-size",
                f"{sc.cell_size_m:g}",
                "--seed",
                str(sc.seed),
                "--step",
                f"{sc.fire_step_s:g}",
                "--burn-time",
                f"{sc.burn_time_s:g}",
                "--pump-reach",
                f"{sc.pump_reach_m:g}",
                "--extinguish-time",
                f"{sc.extinguish_time_s:g}",
                "--wind",
                f"{sc.wind_speed_m_s:g},{sc.wind_from_deg:g}",
                *alert_keys,
            ],
        )
        signing = ["--signing-key", args.signing_key] if args.signing_key else []
        vehicles = []
        for i, v in enumerate(sc.vehicles):
            port = int(free_tcp_endpoint().rsplit(":", 1)[1])
            lat, lon = cell_to_latlon(self.georef, v.cell)
            impair = []
            link = sc.link
            if link.drop or link.latency_ms or link.duplicate or link.reorder:
                impair = [
                    "--drop",
                    f"{link.drop:g}",
                    "--latency-ms",
                    f"{link.latency_ms:g}",
                    "--duplicate",
                    f"{link.duplicate:g}",
                    "--reorder",
                    f"{link.reorder:g}",
                    "--impair-seed",
                    str(sc.seed + i),
                ]
            self._start_world(
                sup,
                f"sitl{i}",
                [
                    "sitl",
                    "-I",
                    str(i),
                    "--port",
                    str(port),
                    f"--home={lat:.7f},{lon:.7f},0,0",
                    "--steering",
                    v.steering,
                    *common,
                    *clock,
                    *geo,
                    *impair,
                    *signing,
                ],
            )
            vehicles += ["--vehicle", f"tcp:127.0.0.1:{port}"]
        sup.start(
            "gcs",
            [
                "gcs",
                *common,
                *geo,
                *vehicles,
                "--planner",
                sc.planner,
                "--extinguish-s",
                f"{sc.pumping_s:g}",
                "--cells-per-vehicle",
                str(cells_per_pump(sc.pump_reach_m, sc.cell_size_m)),
                # The simulator's nodes read fire up to their heat radius away: a front is
                # reported that far ahead of it, and each report is the same fire.
                "--join-cells",
                str(_heat_radius_cells()),
                # A node senses every 10 s (sim) and repeats an unacknowledged alert every 10 s:
                # four of those, in wall time, let a cell still burning after the pump be
                # reported again before its fire is called out.
                "--check-s",
                f"{max(1.5, 40.0 / sc.speedup):g}",
                "--state",
                str(self.run_dir / "gcs-state.json"),
                *signing,
                *alert_keys,
            ],
        )

    def _start_world(self, sup: Any, name: str, args: list[str]) -> None:
        """Start a part of the simulated world (the simulator, a rover) ``--world-nice`` steps
        of CPU priority below the drill; a kernel that refuses leaves it at the drill's own
        priority, with a warning: the drill still runs, only slower to decide under load."""
        try:
            sup.start(name, args, nice=self.args.world_nice)
        except OSError as exc:
            print(
                f"fireline drill: warning: could not lower {name}'s CPU priority ({exc}); it "
                "runs at the drill's own",
                file=sys.stderr,
            )

    def _check_alive(self, sup: Any) -> None:
        dead = sup.dead()
        if dead:
            c = dead[0]
            tail = c.log_path.read_text(errors="replace").strip().splitlines()[-5:]
            raise _PartFailedError(
                f"{c.name} exited with status {c.process.returncode}: " + " | ".join(tail)
            )

    def _query(
        self, session: Any, suffix: str, request: dict[str, Any], timeout_s: float = 3.0
    ) -> dict[str, Any] | None:
        from logs import key

        replies = session.get(
            key(self.args.site, suffix), payload=json.dumps(request).encode(), timeout=timeout_s
        )
        for reply in replies:
            sample = reply.ok if reply.ok is not None else reply.err
            try:
                out: dict[str, Any] = json.loads(bytes(sample.payload.to_bytes()))
            except (ValueError, AttributeError):
                continue
            return out
        return None

    def _wait_ready(self, session: Any, sup: Any) -> float:
        """Wait until ground control answers with every vehicle linked and the simulator has
        published its first world; the drill time then.

        The world matters at forest scale: a simulator still building a million sensor nodes
        answers no ``sim/cmd/ignite``, and a drill that lit its first fire then would fail. So
        the world has its own, longer deadline (the simulator is alive, just busy).
        """
        began = time.monotonic()
        want = len(self.scenario.vehicles)
        linked = world = False
        while True:
            self._check_alive(sup)
            if not linked:
                reply = self._query(session, "gcs/cmd/status", {"version": 1}, timeout_s=1.0)
                if reply and reply.get("ok"):
                    links = [v.get("link") for v in reply["result"].get("vehicles", {}).values()]
                    linked = len(links) == want and all(link == "ok" for link in links)
            with self.observer.lock:
                world = bool(self.observer.world)
            if linked and world:
                return self.clock.sim_s()
            waited_s = time.monotonic() - began
            if (not linked and waited_s > READY_TIMEOUT_S) or waited_s > WORLD_TIMEOUT_S:
                missing = "ground control linked to every vehicle" if not linked else (
                    "a world from the simulator"
                )  # fmt: skip
                raise _PartFailedError(
                    f"not ready after {waited_s:.0f} s: waiting for {missing} "
                    "(see the process logs)"
                )
            time.sleep(0.2)

    def _play(self, session: Any, sup: Any, observer: Any, ready_s: float) -> str:
        sc = self.scenario
        events = sorted(
            [(ready_s + e.at_s, "ignite", e.cell) for e in sc.ignitions]
            + [(ready_s + e.at_s, "block", e.cell) for e in sc.obstacles]
            + [(ready_s + e.at_s, "fail", e.cell) for e in sc.sensor_failures],
            key=lambda e: e[0],
        )
        self.ready_s = ready_s
        end_s = ready_s + sc.duration_s
        homes: dict[int, tuple[float, float]] = {}
        last_print = 0.0
        while True:
            self._check_alive(sup)
            now = self.clock.sim_s()
            while events and events[0][0] <= now:
                _, verb, cell = events.pop(0)
                reply = self._query(
                    session,
                    f"sim/cmd/{verb}",
                    {"version": 1, "cells": [list(cell)]},
                    timeout_s=SIM_QUERY_TIMEOUT_S,
                )
                if reply is None or not reply.get("ok"):
                    raise _PartFailedError(f"the simulator refused {verb} {cell}: {reply}")
                if verb == "ignite":
                    self.ignited.append((cell, round(now, 3)))
            with observer.lock:
                for sysid, track in observer.vehicles.items():
                    if track.points_m and sysid not in homes:
                        homes[sysid] = track.points_m[0]
                done = self._finished(observer, homes) and not events
            if not self.args.quiet and time.monotonic() - last_print >= 0.5:
                self._progress(observer, now)
                last_print = time.monotonic()
            if done:
                return "complete"
            if now >= end_s:
                return "timed out"
            time.sleep(0.1)

    def _finished(self, observer: Any, homes: dict[int, tuple[float, float]]) -> bool:
        if len(self.ignited) < len(self.scenario.ignitions) or not observer.world:
            return False
        # The world must have been seen burning where it was lit, and since the last ignition:
        # a "nothing burns" from before the match was struck means nothing.
        if any(cell not in observer.ever_burning for cell, _ in self.ignited):
            return False
        if self.ignited and observer.world["sim_s"] <= max(at for _, at in self.ignited):
            return False
        if observer.world.get("burning_count", len(observer.world["burning"])):
            return False
        if any(i.state not in ("out", "unreachable") for i in observer.incidents.values()):
            return False
        radius = HOME_RADIUS_CELLS * self.scenario.cell_size_m
        for sysid, track in observer.vehicles.items():
            home = homes.get(sysid)
            if home is None or not track.last:
                return False
            if math.hypot(track.last["x_m"] - home[0], track.last["y_m"] - home[1]) > radius:
                return False
        return bool(observer.vehicles)

    def _progress(self, observer: Any, now: float) -> None:
        with observer.lock:
            burning = observer.world.get("burning_count", len(observer.world.get("burning", [])))
            burnt = observer.world.get("burnt_count", 0)
            states = [i.state for i in observer.incidents.values()]
            vehicles = " ".join(
                f"v{s}:{(t.gcs.get('mode') or '?').lower()}"
                + (f"->{t.gcs['incident']}" if t.gcs.get("incident") else "")
                for s, t in sorted(observer.vehicles.items())
            )
        open_ = sum(s not in ("out", "unreachable") for s in states)
        line = (
            f"drill {now:7.1f} s | burning {burning:4d} burnt {burnt:4d} | incidents "
            f"{open_} open, {states.count('out')} out | {vehicles}"
        )
        if sys.stdout.isatty():
            print(
                "\r" + line[: shutil.get_terminal_size((120, 20)).columns - 1].ljust(80),
                end="",
                flush=True,
            )
        else:
            print(line, flush=True)

    # -- the report ---------------------------------------------------------------------------

    def _report(
        self, observer: Any, outcome: str, mcap_path: Path, wall_s: float
    ) -> dict[str, Any]:
        from logs import LogError, message_count

        ignited = self.ignited
        incidents = []
        with observer.lock:
            for rec in sorted(observer.incidents.values(), key=lambda r: r.first_alert_s or 0):
                incidents.append(
                    {
                        "id": rec.id,
                        "cells": [list(c) for c in rec.cells],
                        "state": rec.state,
                        "vehicle": rec.vehicle,
                        **rec.report_fields(),
                        "reason": rec.reason,
                        "ignited_s": _ignition_of(rec.cells, ignited),
                        "first_alert_s": None
                        if rec.first_alert_s is None
                        else round(rec.first_alert_s, 3),
                        **rec.times,
                    }
                )
            driven = {str(s): round(t.distance_m, 1) for s, t in sorted(observer.vehicles.items())}
            world = dict(observer.world)
            burnt_area = len(observer.ever_burning)
        try:
            messages = message_count(mcap_path)
        except (LogError, OSError):
            messages = None
        optimal = self._optimal_distances(incidents)
        all_out = (
            bool(incidents)
            and len(ignited) == len(self.scenario.ignitions)
            and all(i["state"] == "out" for i in incidents)
            and not world.get("burning_count", len(world.get("burning", [1])))
        )
        return {
            "version": 1,
            "scenario": self.scenario.name,
            "site": self.args.site,
            "planner": self.scenario.planner,
            "speedup": self.scenario.speedup,
            "outcome": outcome,
            "ready_s": round(self.ready_s, 3),
            "ended_s": round(self.clock.sim_s(), 3),
            "wall_s": round(wall_s, 1),
            "incidents": incidents,
            "summary": {
                "all_out": all_out,
                "fires": len(ignited),
                "incidents": len(incidents),
                "incidents_out": sum(i["state"] == "out" for i in incidents),
                "cells_burnt": world.get("burnt_count"),
                "cells_extinguished": world.get("extinguished_count"),
                "cells_ever_burning": burnt_area,
                "burning_at_end": world.get("burning_count", len(world.get("burning", []))),
                "distance_driven_m": driven,
                "optimal_distance_m": optimal,
                "messages_recorded": messages,
                "recording": str(mcap_path),
            },
        }

    def _optimal_distances(self, incidents: list[dict[str, Any]]) -> dict[str, float | None]:
        """Per vehicle: the shortest drive from its start through its fires and back home."""
        from planners import PlanningError, plan

        out: dict[str, float | None] = {}
        for i, spec in enumerate(self.scenario.vehicles):
            sysid = i + 1
            stops = (
                [spec.cell]
                + [
                    (inc["cells"][0][0], inc["cells"][0][1])
                    for inc in incidents
                    if sysid in (inc["vehicles"] or [inc["vehicle"]]) and inc["cells"]
                ]
                + [spec.cell]
            )
            total = 0.0
            try:
                for a, b in itertools.pairwise(stops):
                    if a != b:
                        target = b if self.grid.is_free(b) else _nearest_free(self.grid, b)
                        total += plan(self.grid, a, target).length_m
            except PlanningError:
                out[str(sysid)] = None
                continue
            out[str(sysid)] = round(total, 1)
        return out

    def _print_report(self, report: dict[str, Any], report_path: Path, mcap_path: Path) -> None:
        from gcs.cli._operator import table

        s = report["summary"]
        print(
            f"drill {report['outcome']} at drill time {report['ended_s']:.1f} s "
            f"({report['wall_s']:.1f} s wall)"
        )
        rows = [
            (
                i["id"],
                i["state"],
                ",".join(map(str, i["vehicles"])) or i["vehicle"],
                *(
                    i[k]
                    for k in (
                        "ignited_s",
                        "first_alert_s",
                        "dispatched_s",
                        "mission_accepted_s",
                        "arrived_s",
                        "out_s",
                    )
                ),
            )
            for i in report["incidents"]
        ]
        if rows:
            print(
                table(
                    rows,
                    (
                        "incident",
                        "state",
                        "vehicles",
                        "ignited",
                        "alert",
                        "dispatched",
                        "accepted",
                        "arrived",
                        "out",
                    ),
                )
            )
        print(
            f"cells burnt {s['cells_burnt']}, extinguished {s['cells_extinguished']}, "
            f"burning at the end {s['burning_at_end']}"
        )
        for sysid, metres in s["distance_driven_m"].items():
            print(
                # The optimum is the shortest 8-connected path through the vehicle's fires and
                # back; a vehicle driving straight between waypoints can beat it.
                f"vehicle {sysid}: drove {metres:.0f} m (shortest grid path "
                f"{s['optimal_distance_m'].get(sysid)} m)"
            )
        print(f"{s['messages_recorded']} messages recorded in {mcap_path}; report {report_path}")


class _PartFailedError(Exception):
    """A drill process died or never became ready."""


def _ignition_of(
    cells: list[tuple[int, int]], ignited: list[tuple[tuple[int, int], float]]
) -> float | None:
    """The ignition an incident is about: one of its cells, else the nearest."""
    if not ignited or not cells:
        return None
    for cell, at in ignited:
        if cell in cells:
            return at
    best = min(ignited, key=lambda ig: min(math.dist(ig[0], c) for c in cells))
    return best[1]


def _nearest_free(grid: Any, cell: tuple[int, int]) -> tuple[int, int]:
    for r in range(1, max(grid.width, grid.height)):
        for dx in range(-r, r + 1):
            for dy in range(-r, r + 1):
                c = (cell[0] + dx, cell[1] + dy)
                if grid.is_free(c):
                    return c
    return cell


def _heat_radius_cells() -> int:
    # Imported here: every ``fireline`` command imports this module to build its parser.
    from sitl_bridge import SensorParams

    return SensorParams().heat_radius_cells
