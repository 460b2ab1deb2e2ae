"""Forest scale: a 1000 x 1000 forest of 10 m cells, 8 vehicles, 20 ignitions, at 10x.

``fireline drill`` itself, on a scenario written here (a generated 1000 x 1000 map, a million
sensor nodes simulated in bulk by ``fireline sim``, 8 rovers at bases spread over the forest,
20 ignitions), every part its own process joined through the drill's Zenoh router on loopback.
Measured from outside, as an operator would:

- real time: drill seconds reached against wall seconds (the drill clock runs at
  ``--speedup``; the report's ``ended_s`` against its ``wall_s``), how many of the
  ignitions the drill got to strike, and whether the simulated world kept up with the clock
  (each world's time against the clock as it arrives, beyond one fire step, and the longest
  wall gap between two worlds);
- decision latency, from the drill's report: the first alert's sensor stamp
  (``first_alert_s``) to ground control's dispatch stamp (``dispatched_s``, taken as the
  mission upload starts), in wall milliseconds (drill seconds / speed-up). It includes the
  alert's trip through the router, so it bounds ground control's own decision time from above;
- alert to mission accepted (``mission_accepted_s``, the rover's MISSION_ACK), the same way,
  against an ArduPilot rover's pacing floor (items x 21 ms, the issue's figure);
- memory: the peak over the drill of the summed RSS of the drill's whole process tree,
  sampled every second from /proc.

With ``--lab`` the same scenario runs a second time through ``benchmarks/_drill_lab.py``, ground
control in this process, to report its alert intake from inside: what it counted under each
reason, the most payloads that waited in its inbox at once, the alerts the simulator sent, and
its own decision and planning times.

    PYTHONPATH=$PWD .venv/bin/python benchmarks/forest_scale.py [--quick] [--lab] [--write]

or ``fireline bench --only forest_scale``.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

_HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(_HERE.parent))  # the checkout's packages (and tests' helpers) first


def _sibling(name: str) -> Any:
    # benchmarks/ is not a package, nor on the path when `fireline bench` loads this file.
    mod = f"fireline_bench_{name}"
    if mod not in sys.modules:
        spec = importlib.util.spec_from_file_location(mod, Path(__file__).with_name(f"{name}.py"))
        assert spec is not None
        assert spec.loader is not None
        sys.modules[mod] = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(sys.modules[mod])
    return sys.modules[mod]


sections = _sibling("_sections")

HEADING = "Forest scale"
ARDUPILOT_S_PER_ITEM = 0.021
DENSITY = 0.12  # the generated forest's share of obstacle cells


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--size", type=int, default=1000, help="map cells a side (default 1000)")
    p.add_argument("--vehicles", type=int, default=8)
    p.add_argument("--ignitions", type=int, default=20)
    p.add_argument("--speedup", type=float, default=10.0)
    p.add_argument("--every", type=float, default=30.0, help="drill seconds between ignitions")
    p.add_argument("--horizon", type=float, default=900.0, help="drill seconds (duration_s)")
    p.add_argument("--seed", type=int, default=12)
    p.add_argument("--quick", action="store_true", help="200 x 200, 4 vehicles, 5 fires")
    p.add_argument("--json", type=Path, help="write the raw numbers here")
    p.add_argument(
        "--lab",
        action="store_true",
        help="then run the same scenario with ground control in this process "
        "(benchmarks/_drill_lab.py) and report its alert intake from inside",
    )
    p.add_argument("--lab-only", action="store_true", help="only the --lab run, its dispatches")
    p.add_argument(
        "--lab-dir",
        type=Path,
        help="keep the --lab run's folder (its parts' logs, ground control's among them) here",
    )
    p.add_argument(
        "--world-nice",
        type=int,
        default=None,
        metavar="N",
        help="the drill's --world-nice, in both runs (default: the drill's own default)",
    )
    p.add_argument(
        "--write",
        type=Path,
        nargs="?",
        const=sections.REPO / "BENCHMARKS.md",
        help="replace the '## Forest scale' section of BENCHMARKS.md (default: the repo's)",
    )


def _sizes(args: argparse.Namespace) -> tuple[int, int, int, float]:
    if args.quick:
        return 200, 4, 5, 300.0
    return args.size, args.vehicles, args.ignitions, args.horizon


def layout(
    args: argparse.Namespace,
) -> tuple[list[tuple[int, int]], list[tuple[tuple[int, int], float]]]:
    """The rovers' bases and the ignitions (cell, drill s) of the scenario."""
    size, nveh, nign, _ = _sizes(args)
    rng = np.random.default_rng(args.seed)
    # Bases spread over the forest (a 10 km forest is not served from one corner); fires
    # anywhere at least 20 cells from every base.
    side = int(np.ceil(np.sqrt(nveh)))
    step = size / side
    spread = [(int(step * (i % side + 0.5)), int(step * (i // side + 0.5))) for i in range(nveh)]
    vehicles = _on_open_ground(spread, size, args.seed)
    fires: list[tuple[tuple[int, int], float]] = []
    while len(fires) < nign:
        c = (int(rng.integers(5, size - 5)), int(rng.integers(5, size - 5)))
        if min(np.hypot(c[0] - v[0], c[1] - v[1]) for v in vehicles) >= 20:
            fires.append((c, 5.0 + args.every * len(fires)))
    return vehicles, fires


def _on_open_ground(bases: list[tuple[int, int]], size: int, seed: int) -> list[tuple[int, int]]:
    """Each base moved, if the generated forest walls it into a pocket, to the nearest cell of
    the forest's largest open region.

    A rover in a pocket can reach no fire and measures nothing (seed 12's eighth base was one).
    The drill clears a margin around every base and ignition, which only removes obstacles, so
    a base on the largest region of this forest (cleared around the bases alone) stays on it
    once the ignitions are cleared too.
    """
    from gcs._dispatch import region_labels
    from planners._mapfiles import parse_movingai
    from sitl_bridge._forest import generate_forest

    text = generate_forest(size, size, seed=seed, obstacle_density=DENSITY, clear=bases)
    labels = region_labels(parse_movingai(text))  # a vehicle's region: 4-connected
    largest = int(np.argmax(np.bincount(labels.ravel())[1:])) + 1
    cells = np.argwhere(labels == largest)  # (y, x)
    moved = []
    for x, y in bases:
        if labels[y, x] != largest:
            ny, nx = cells[int(np.argmin((cells[:, 0] - y) ** 2 + (cells[:, 1] - x) ** 2))]
            x, y = int(nx), int(ny)
        moved.append((x, y))
    return moved


def scenario_toml(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    size, nveh, nign, horizon = _sizes(args)
    vehicles, fires = layout(args)
    lines = [
        'name = "forest-scale"',
        f"seed = {args.seed}",
        f"speedup = {args.speedup:g}",
        f"duration_s = {horizon:g}",
        'planner = "auto"',
        "[map]",
        f"generate = {{ width = {size}, height = {size}, seed = {args.seed}, "
        f"obstacle_density = {DENSITY:g} }}",
        "origin = [-35.363261, 149.165230]",
        "cell_size_m = 10.0",
        "[base]",
        f"cell = [{vehicles[0][0]}, {vehicles[0][1]}]",
        *(f"[[vehicles]]\ncell = [{x}, {y}]" for x, y in vehicles),
        *(f"[[ignitions]]\ncell = [{x}, {y}]\nat_s = {t:g}" for (x, y), t in fires),
        "[wind]\nspeed_m_s = 2.0\nfrom_deg = 225.0",
        "[fire]\nstep_s = 10.0\nburn_time_s = 60.0",
        "[pump]\nreach_m = 40.0\nextinguish_time_s = 5.0\npumping_s = 30.0",
    ]
    meta = {"size": size, "vehicles": nveh, "ignitions": nign, "horizon_s": horizon}
    return "\n".join(lines) + "\n", meta


# ``fireline drill`` as a library, with two changes for a million cells: it is ready only once
# the simulator has published its first world (building a 1000 x 1000 world takes longer than
# ground control and the rovers take to link, and the first ignition then went unanswered:
# "the simulator refused ignite ...: None", measured), and its queries to the simulator wait
# up to QUERY_S instead of 3 s (the simulator answers between steps of a million nodes).
QUERY_S = 30.0
_PATIENT_DRILL = f"""
import json, sys, threading, time
from gcs.cli import _drill
from gcs.cli._main import main
from logs import key

class Patient(_drill._Drill):
    def _query(self, session, suffix, request, timeout_s=3.0):
        return super()._query(session, suffix, request, timeout_s=max(timeout_s, {QUERY_S}))

    def _wait_ready(self, session, sup):
        # Also wait for the simulator's first world: a million cells take longer to build
        # than ground control and the rovers take to link.
        seen = threading.Event()
        # How far the simulated world falls behind the drill clock once the drill is ready, as
        # the lab measures it: each world's time against the clock when it arrives (beyond
        # one fire step), and the longest wall gap between two worlds. Kept for the run: the
        # session ends the subscriber.
        self.world_late = {{"step_late_max_s": 0.0, "gap_max_s": 0.0}}
        step, lock, last = self.scenario.fire_step_s, threading.Lock(), [0.0]

        def on_world(sample):
            seen.set()
            if not self.ready_s:
                return
            sim_s = float(json.loads(bytes(sample.payload.to_bytes()))["sim_s"])
            now, late = time.monotonic(), self.clock.sim_s() - sim_s - step
            with lock:
                w = self.world_late
                if last[0]:
                    w["gap_max_s"] = max(w["gap_max_s"], now - last[0])
                last[0] = now
                if sim_s >= self.ready_s - step:
                    w["step_late_max_s"] = max(w["step_late_max_s"], late)

        self.world_sub = session.declare_subscriber(key(self.args.site, "sim/world"), on_world)
        super()._wait_ready(session, sup)
        deadline = time.monotonic() + 300
        while not seen.wait(0.5):
            self._check_alive(sup)
            if time.monotonic() > deadline:
                raise _drill._PartFailedError("the simulator never published its world")
        self.ready_s = self.clock.sim_s()
        return self.ready_s

    def _report(self, observer, outcome, mcap_path, wall_s):
        report = super()._report(observer, outcome, mcap_path, wall_s)
        report["world_late"] = {{k: round(v, 3) for k, v in self.world_late.items()}}
        return report

_drill._Drill = Patient
sys.exit(main(["drill", *sys.argv[1:]]))
"""


def _tree(root: int) -> list[int]:
    """``root`` and every process descended from it (from /proc)."""
    children: dict[int, list[int]] = {}
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        children.setdefault(int(fields[1]), []).append(int(d.name))
    out, todo = [], [root]
    while todo:
        pid = todo.pop()
        out.append(pid)
        todo.extend(children.get(pid, []))
    return out


def _rss_mib(pid: int) -> float:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return 0.0


def _name(pid: int) -> str:
    try:
        argv = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
    except OSError:
        return "?"
    words = [a.decode(errors="replace") for a in argv if a]
    if "gcs.cli" in words:
        i = words.index("gcs.cli")
        return " ".join(
            words[i + 1 : i + 2]
            + (words[i + 2 : i + 4] if words[i + 1 : i + 2] == ["sitl"] else [])
        )
    return words[0].rsplit("/", 1)[-1] if words else "?"


def lab_run(args: argparse.Namespace) -> dict[str, Any]:
    """The scenario through ``benchmarks/_drill_lab.py``: ground control in this process, so
    its intake's counts, its inbox and its own decision times can be read."""
    lab = _sibling("_drill_lab")
    size, _, _, horizon = _sizes(args)
    vehicles, fires = layout(args)
    nice = {} if args.world_nice is None else {"world_nice": args.world_nice}
    drill = lab.LabDrill(
        width=size, height=size, map_seed=args.seed, vehicles=tuple(vehicles),
        ignitions=tuple(fires), seed=args.seed, speedup=args.speedup, horizon_s=horizon,
        fire_step_s=10.0, burn_time_s=60.0, pump_reach_m=40.0, extinguish_time_s=5.0,
        pumping_s=30.0, obstacle_density=DENSITY, **nice,
    )  # fmt: skip
    with tempfile.TemporaryDirectory(prefix="fireline-forest-lab-") as tmp:
        r = lab.run_lab(drill, args.lab_dir or Path(tmp), ready_timeout_s=600.0)
    return {
        "outcome": r.outcome, "drill_s": r.drill_s, "wall_s": r.wall_s,
        "alert_counts": r.alert_counts, "inbox_peak": r.alert_backlog_max,
        "alerts_sent": r.alerts_sent, "decision_ms": r.decision_ms, "first_ms": r.first_ms,
        "decide_ms": r.decide_ms, "accepted": r.accepted,
        "plan_s": [a.get("plan_s") for a in r.accepted], "peak_rss_mib": r.peak_rss_mib,
        "dispatches": r.dispatches, "world_nice": drill.world_nice,
        "step_late_max_s": r.step_late_max_s, "world_gap_max_s": r.world_gap_max_s,
    }  # fmt: skip


STAGES = ("intake", "wait", "prepare", "plan", "build", "start")


def _ms(values: list[float]) -> str:
    if not values:
        return "none"
    return (f"median {pct(values, 50):.0f} ms, p99 {pct(values, 99):.0f} ms, "
            f"max {max(values):.0f} ms")  # fmt: skip


def dispatch_text(dispatches: list[dict[str, Any]]) -> str:
    """Ground control's dispatches from inside: split by whether a vehicle was free, stage by
    stage, re-pointings, and alert to mission accepted against the pacing floor."""
    first = [d for d in dispatches if d["first"]]
    free = [d for d in first if d["repointed_from"] is None and d["waited_ms"] < 1.0]
    repointed = [d for d in first if d["repointed_from"] is not None]
    waited = [d for d in first if d["repointed_from"] is None and d["waited_ms"] >= 1.0]
    later = [d for d in dispatches if not d["first"]]
    stages = []
    for name in STAGES:
        values = [d["stages_ms"][name] for d in free + repointed if d["stages_ms"]]
        if values:
            stages.append(f"{name} {pct(values, 50):.1f} / {pct(values, 99):.1f}")
    acc = [d for d in first if d.get("accepted_ms") is not None and d.get("items")]
    within = [d for d in acc
              if d["accepted_ms"] <= 1.2 * d["items"] * ARDUPILOT_S_PER_ITEM * 1e3]  # fmt: skip
    upload = [d["upload_ms"] for d in acc]
    return (
        f"Each incident's first dispatch, from when it could be taken (`decision_s`): with a "
        f"vehicle free, {len(free)}: {_ms([d['decision_ms'] for d in free])}; re-pointed "
        f"(initial attack), {len(repointed)}: {_ms([d['decision_ms'] for d in repointed])}; "
        f"fires that waited for a vehicle, {len(waited)}: waited "
        f"{_ms([d['waited_ms'] for d in waited])}, then decided in "
        f"{_ms([d['decision_ms'] for d in waited])}. Stages of the free and re-pointed ones "
        f"(median / p99 ms; `DecisionTiming.stages_ms`): {', '.join(stages) or 'none'}. "
        f"Other dispatches (extra places of large fires, fires sent out again), {len(later)}: "
        f"{_ms([d['decision_ms'] for d in later])}. Alert to mission accepted (the rover's "
        f"MISSION_ACK) for first dispatches, {len(acc)}: "
        f"{_ms([d['accepted_ms'] for d in acc])}, {len(within)} within 1.2 x items x 21 ms; "
        f"the upload itself (upload start to ACK) {_ms(upload)}, missions of "
        f"{min((d['items'] for d in acc), default=0)}-{max((d['items'] for d in acc), default=0)}"
        " items."
    )


def pct(values: list[float], q: float) -> float:
    return float(np.percentile(np.asarray(values), q)) if values else float("nan")


def main(args: argparse.Namespace) -> int:
    from logs import free_tcp_endpoint

    if args.lab_only:
        alone = lab_run(args)
        if args.json:
            args.json.write_text(json.dumps(alone, indent=1) + "\n", encoding="utf-8")
        print(dispatch_text(alone["dispatches"]))
        return 0

    toml, meta = scenario_toml(args)
    with tempfile.TemporaryDirectory(prefix="fireline-forest-") as tmp:
        scenario = Path(tmp) / "forest.toml"
        scenario.write_text(toml, encoding="utf-8")
        report_path = Path(tmp) / "report.json"
        command = [sys.executable, "-c", _PATIENT_DRILL, "--scenario", str(scenario),
                   "--out", str(Path(tmp) / "run"), "--report", str(report_path),
                   "--listen", free_tcp_endpoint(), "--quiet"]  # fmt: skip
        if args.world_nice is not None:
            command += ["--world-nice", str(args.world_nice)]
        wall_limit_s = meta["horizon_s"] / args.speedup + 300.0
        began = time.monotonic()
        drill = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        peak, peak_parts = 0.0, {}
        interrupted = False
        try:
            while drill.poll() is None:
                parts: dict[str, float] = {}
                for pid in _tree(drill.pid):
                    name = "drill (its router, the observer)" if pid == drill.pid else _name(pid)
                    parts[name] = parts.get(name, 0.0) + _rss_mib(pid)
                total = sum(parts.values())
                if total > peak:
                    peak, peak_parts = total, parts
                if time.monotonic() - began > wall_limit_s and not interrupted:
                    # The drill stops its parts on SIGINT and still writes its report.
                    drill.send_signal(signal.SIGINT)
                    interrupted = True
                time.sleep(1.0)
        finally:
            if drill.poll() is None:
                drill.send_signal(signal.SIGINT)
                drill.wait(60)
        output = drill.stdout.read().decode(errors="replace") if drill.stdout else ""
        if not report_path.exists():
            print(f"forest_scale: the drill wrote no report:\n{output[-3000:]}", file=sys.stderr)
            return 1
        report = json.loads(report_path.read_text())
    if report["outcome"].startswith("failed"):
        print(f"forest_scale: the drill {report['outcome']}", file=sys.stderr)
        return 1
    s = report["summary"]
    late = report.get("world_late", {"step_late_max_s": float("nan"), "gap_max_s": float("nan")})
    speed = report["speedup"]
    dec, acc, n_acc = [], [], 0
    for inc in report["incidents"]:
        a = inc.get("first_alert_s")
        if a is None:
            continue
        if inc.get("dispatched_s") is not None:
            dec.append((inc["dispatched_s"] - a) / speed * 1e3)
        if inc.get("mission_accepted_s") is not None:
            acc.append((inc["mission_accepted_s"] - a) / speed * 1e3)
            n_acc += 1
    inside = lab_run(args) if args.lab else None
    raw = {"meta": meta, "report": report, "peak_rss_mib": peak, "rss_parts_mib": peak_parts,
           "decision_ms": dec, "accepted_ms": acc, "lab": inside}  # fmt: skip
    if args.json:
        args.json.write_text(json.dumps(raw, indent=1) + "\n", encoding="utf-8")
    n = meta["size"]
    floor_ms = 15 * ARDUPILOT_S_PER_ITEM * 1e3
    rows = [
        (
            "real time",
            "the drill clock runs at the speed-up from the wall clock; the drill's outcome "
            "says whether it reached its duration, `wall_s` how long the whole run took "
            "(start-up and the orderly stop of every part included); the world's steps late "
            "behind the clock (beyond one step) and the longest gap between two worlds",
            f"{report['outcome']} at {meta['horizon_s']:g} drill s, {report['wall_s']:.0f} s "
            f"wall; {s['fires']}/{meta['ignitions']} ignitions struck; world late at most "
            f"{late['step_late_max_s']:.1f} drill s, gap at most {late['gap_max_s']:.1f} s wall",
            f"{args.speedup:g}x or faster",
        ),
        (
            "decision latency",
            "report: first alert's sensor stamp to ground control's dispatch stamp (mission "
            f"upload start), drill s / speed-up; {len(dec)} dispatches",
            f"median {pct(dec, 50):.0f} ms, p99 {pct(dec, 99):.0f} ms, max "
            f"{max(dec, default=float('nan')):.0f} ms",
            "p99 < 50 ms",
        ),
        (
            "alert to mission accepted",
            "report: first alert's stamp to the rover's MISSION_ACK (`mission_accepted_s`); "
            f"{n_acc} missions",
            f"median {pct(acc, 50):.0f} ms, p99 {pct(acc, 99):.0f} ms (ArduPilot's floor for "
            f"a 15-item mission: {floor_ms:.0f} ms)",
            "< 1.2 x items x 21 ms",
        ),
        (
            "memory",
            "peak over the drill of the summed VmRSS of the drill's process tree, each second",
            f"{peak / 1024:.2f} GiB",
            "< 4 GiB",
        ),
    ]
    parts_text = ", ".join(f"{k} {v:.0f}" for k, v in sorted(peak_parts.items()))
    lab_text = []
    if inside is not None:
        counts = inside["alert_counts"]
        plans = [p for p in inside["plan_s"] if p is not None]
        lab_text = [
            "",
            "Ground control from inside (`--lab`: the same scenario with ground control in the "
            f"benchmark's process, {inside['outcome']} at {inside['drill_s']:.0f} drill s, "
            f"{inside['wall_s']:.0f} s wall; the world late at most "
            f"{inside['step_late_max_s']:.1f} drill s beyond a step, gap at most "
            f"{inside['world_gap_max_s']:.1f} s wall): the simulator sent "
            f"{inside['alerts_sent']} alerts; "
            "ground control counted "
            + ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
            + f"; at most {inside['inbox_peak']} payloads waited in its inbox at once. Its own "
            "decision time, alert received to upload start: median "
            f"{pct(inside['decision_ms'], 50):.0f} ms, p99 {pct(inside['decision_ms'], 99):.0f} "
            f"ms over {len(inside['decision_ms'])} dispatches (re-dispatches of an old fire "
            "included, timed from its first alert); each incident's first dispatch: median "
            f"{pct(inside['first_ms'], 50):.0f} ms, p99 {pct(inside['first_ms'], 99):.0f} ms "
            f"over {len(inside['first_ms'])}; every dispatch from when it could first be taken "
            "(`DecisionTiming.decision_s`: the fire's need, the vehicle free): median "
            f"{pct(inside['decide_ms'], 50):.0f} ms, p99 {pct(inside['decide_ms'], 99):.0f} ms; "
            "of which planning (`dispatch`, on a worker thread) median "
            f"{pct(plans, 50) * 1e3:.0f} ms, max {max(plans, default=float('nan')) * 1e3:.0f} ms.",
            "",
            dispatch_text(inside["dispatches"]),
        ]
    body = "\n".join(
        [
            f"`fireline drill` on a generated {n} x {n} forest of 10 m cells ({n * n:,} sensor "
            f"nodes in bulk in `fireline sim`), {meta['vehicles']} rovers (one `fireline sitl` "
            f"each, at bases spread over the forest), {meta['ignitions']} ignitions "
            f"{args.every:g} s apart, wind 2 m/s, fire step 10 s, duration "
            f"{meta['horizon_s']:g} drill s at {args.speedup:g}x; every part its own process, "
            f"joined by the drill's router on loopback. Cells burnt {s['cells_ever_burning']:,}, "
            f"burning at the end {s['burning_at_end']}, incidents out "
            f"{s['incidents_out']}/{s['incidents']}.",
            "",
            "| what | how measured | result | target |",
            "|---|---|---|---|",
            *("| " + " | ".join(r) + " |" for r in rows),
            "",
            f"Memory at the peak, MiB by process: {parts_text}.",
            *lab_text,
            "",
            sections.machine(),
            "",
            "Reproduce: `PYTHONPATH=$PWD .venv/bin/python benchmarks/forest_scale.py --lab "
            "--write` (or `fireline bench --only forest_scale`, without the `--lab` run).",
        ]
    )
    print(body)
    if args.write:
        sections.write_section(args.write, HEADING, body)
    return 0


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_arguments(parser)
    sys.exit(main(parser.parse_args()))
