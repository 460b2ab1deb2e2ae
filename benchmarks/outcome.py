"""Outcome: the area burnt before every fire is out, per dispatch rule and planner.

Seeded drills (``--scenarios`` of them, 20 by default): generated forests of several sizes,
densities and seeds, wind of 0-6 m/s from any side, 1-3 vehicles at a base, 1-5 ignitions at
random free cells and times. Each scenario is run once per variant, the same seed and events
each time:

- ``fireline``: ground control's own rule (greedy on planned path cost) with planner ``auto``;
- ``thesis:NAME``: the same rule, every path planned by one of the thesis's planners
  (``gcs --planner NAME``);
- ``straight_line``: greedy on straight-line distance instead of path cost (planner ``auto``).

The drill is ``benchmarks/_drill_lab.py`` (the drill's processes, ground control in this one,
so that its assignment rule can be swapped), with the bundled drill's fire, pump and check,
and ground control started as ``fireline drill`` starts it (alerts within the sensors' heat
radius join one fire; a vehicle per what its pump covers).
A drill runs until every fire is out (the simulator's ground truth shows nothing burning after
the last ignition); ``--horizon`` is only a safety stop, and a run that reaches it says so.
The burnt area is the cells that ever burnt, from the world's own counters (extinguished
cells included). A run whose simulator fell behind the clock or stopped publishing is
*stalled* and is never reported as a result, nor is a failed one; see the last paragraph.

Runs are one at a time (the parts of one drill already share the machine). ``fireline`` and
``straight_line`` run on every scenario first, then the thesis planners scenario by scenario.
A thesis run stops once it has burnt ``--cutoff`` times (and 10 cells more than) what
``fireline`` burnt in the same scenario (it has lost; its number is then a lower bound).
Results go to a JSON-lines file as they come (``--results``), each with the revision of the
code it measured (a hash of the packages and the lab); a re-run skips the (scenario, variant,
run) rows already there for the same revision, speed-up and horizon, so it resumes after an
interruption or re-measures after a change. A run whose ground control lost a vehicle link
(its process starved for 3 s) or failed a mission (uploads timed out) is stalled as well.

    PYTHONPATH=$PWD .venv/bin/python benchmarks/outcome.py --results FILE [--quick] [--write]
"""

from __future__ import annotations

import argparse
import hashlib
import importlib.util
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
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
lab = _sibling("_drill_lab")

HEADING = "Outcome"
THESIS = ("trigonometry", "direction", "neural", "genetic", "line", "aco")
VARIANTS = ("fireline", "straight_line", *(f"thesis:{n}" for n in THESIS))
# What a drill's result depends on: the packages it runs and the lab that runs them.
CODE = ("gcs", "planners", "sitl_bridge", "missions", "logs", "benchmarks/_drill_lab.py")
# A stalled run: the fire's steps more than this many sim seconds behind the clock, or no
# world sample for this many wall seconds (the simulator publishes one every 0.5 s).
STALL_LATE_S = 90.0
STALL_GAP_S = 5.0


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scenarios", type=int, default=20)
    p.add_argument("--seed", type=int, default=2026)
    p.add_argument(
        "--variants",
        default=",".join(VARIANTS),
        help=f"comma-separated, of {', '.join(VARIANTS)}",
    )
    p.add_argument("--only", help="comma-separated scenario numbers to run (default: all)")
    p.add_argument("--runs", type=int, default=1, help="runs of each (scenario, variant)")
    p.add_argument("--speedup", type=float, default=20.0)
    p.add_argument("--horizon", type=float, default=1800.0, help="drill seconds after ready")
    p.add_argument(
        "--cutoff",
        type=float,
        default=2.0,
        help="stop a thesis run once it burnt this many times fireline's area (0: never)",
    )
    p.add_argument("--quick", action="store_true", help="3 scenarios, fireline and straight line")
    p.add_argument(
        "--walled",
        action="store_true",
        help="instead: 4 drills where a wall makes straight-line dispatch choose wrong",
    )
    p.add_argument("--results", type=Path, help="JSON lines, appended; runs already in it are kept")
    p.add_argument("--report-only", action="store_true", help="only tabulate --results")
    p.add_argument("--keep", type=Path, help="keep each run's logs under this folder")
    p.add_argument(
        "--write",
        type=Path,
        nargs="?",
        const=sections.REPO / "BENCHMARKS.md",
        help="replace the '## Outcome' section of BENCHMARKS.md (default: the repo's)",
    )


def scenarios(count: int, seed: int, speedup: float, horizon_s: float) -> list[tuple[str, Any]]:
    """``count`` seeded drills: map size, density and seed, wind, 1-3 vehicles, 1-5 fires."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(count):
        size = int(rng.choice([50, 70, 90]))
        vehicles = 1 + k % 3
        fires = 1 + (k * 7 // 3) % 5
        base = (3, 3) if k % 2 == 0 else (size // 2, 3)
        cells = tuple((base[0] + 2 * i, base[1]) for i in range(vehicles))
        ign: list[tuple[tuple[int, int], float]] = []
        while len(ign) < fires:
            c = (int(rng.integers(8, size - 3)), int(rng.integers(8, size - 3)))
            if all(c != f for f, _ in ign):
                ign.append((c, float(rng.uniform(5, 240))))
        drill = lab.LabDrill(
            width=size,
            height=size,
            map_seed=int(rng.integers(1, 10_000)),
            obstacle_density=float(rng.choice([0.08, 0.12, 0.18])),
            vehicles=cells,
            ignitions=tuple(ign),
            wind_m_s=float(rng.choice([0.0, 2.0, 4.0, 6.0])),
            wind_from_deg=float(rng.choice([0, 90, 180, 225, 270])),
            seed=k + 1,
            speedup=speedup,
            horizon_s=horizon_s,
            record=False,
        )
        drill = _open_base(drill)
        name = f"s{k:02d} {size}x{size} w{drill.wind_m_s:g} v{vehicles} f{fires}"
        out.append((name, drill))
    return out


def walled_scenarios(speedup: float, horizon_s: float) -> list[tuple[str, Any]]:
    """Drills where straight-line distance misleads: a long wall with a gap at one end lies
    between the fire and the vehicle nearest to it as the crow flies; the other vehicle is
    farther as the crow flies but on the fire's side. Sparse forest (5 %) otherwise."""
    out = []
    for k, (wind, from_deg) in enumerate([(0.0, 0.0), (2.0, 225.0), (4.0, 90.0), (6.0, 180.0)]):
        size = 90
        wall_y = 60
        fire = (40 + 3 * k, 72 + k)
        behind = (fire[0], wall_y - 4)  # 16 cells from the fire as the crow flies
        beside = (8, 84 - k)  # 32-35 cells away, no wall between
        drill = lab.LabDrill(
            width=size,
            height=size,
            map_seed=500 + k,
            obstacle_density=0.05,
            vehicles=(behind, beside),
            ignitions=((fire, 10.0),),
            wind_m_s=wind,
            wind_from_deg=from_deg,
            seed=100 + k,
            speedup=speedup,
            horizon_s=horizon_s,
            record=False,
            walls=(((0, wall_y), (size - 6, wall_y)),),  # the gap: the last 5 cells, east
        )
        out.append((f"w{k:02d} {size}x{size} wall w{wind:g} v2 f1", drill))
    return out


def _open_base(drill: Any) -> Any:
    """The drill with a map whose base is not walled in.

    A base in a pocket of obstacles (s01's first map: 35 cells) lets no vehicle reach any fire,
    whatever the rule or planner, and so measures nothing. Such a map is replaced by the next
    seed (the scenario's other draws unchanged) until the base's region holds half the map.
    A fire in a pocket stays: that is a fire no vehicle can reach, which ground control must
    handle.
    """
    from gcs._dispatch import region
    from planners import Grid

    with tempfile.TemporaryDirectory(prefix="fireline-outcome-map-") as tmp:
        while True:
            grid = Grid.from_file(str(lab.write_map(drill, Path(tmp) / "forest.map")))
            if len(region(grid, drill.vehicles[0]) or ()) >= drill.width * drill.height // 2:
                return drill
            drill = replace(drill, map_seed=drill.map_seed % 9_999 + 1)


def code_revision(root: Path = sections.REPO) -> str:
    """A hash of every file a drill runs (``CODE``), as they are on disk now."""
    h = hashlib.sha256()
    for part in CODE:
        path = root / part
        files = sorted(path.rglob("*.py")) if path.is_dir() else [path]
        for f in files:
            h.update(str(f.relative_to(root)).encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()[:12]


def git_revision(root: Path = sections.REPO) -> str:
    """``git rev-parse --short HEAD``, with ``+changes`` when a ``CODE`` file differs from it."""
    try:
        head = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "--short", "HEAD"],
            capture_output=True, text=True, check=True,
        ).stdout.strip()  # fmt: skip
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--", *CODE],
            capture_output=True, text=True, check=True,
        ).stdout.strip()  # fmt: skip
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+changes" if dirty else "")


def run_variant(drill: Any, variant: str, tmp: Path, stop_above_cells: int | None = None) -> Any:
    rule = lab.RULES["straight_line" if variant == "straight_line" else "path_cost"]
    planner = variant.split(":", 1)[1] if variant.startswith("thesis:") else "auto"
    return lab.run_lab(
        replace(drill, planner=planner), tmp, rule=rule, stop_above_cells=stop_above_cells
    )


# Lines of ground control's log counted per run: the load shows in cancelled uploads (a rover
# under a speed-up cancels an upload whose next item is late) before it stalls anything.
LOG_COUNTS = {
    "upload_cancels": "upload cancelled by the vehicle",
    "missions_failed": "failed the mission",
    "pumped_again": "still burns at",
    "blocked": "marked as an obstacle",
    "links_lost": "link lost",
    # The mission builder refused a planned path (ground control then never offers that
    # vehicle that fire again): the aim cell out of the pump's reach, say.
    "missions_refused": "no mission for vehicle",
}


def _log_counts(path: Path) -> dict[str, int]:
    text = path.read_text(errors="replace") if path.exists() else ""
    # A kept folder run again holds the earlier run's log first: count from the last start.
    text = text[text.rfind("ground control up") :] if "ground control up" in text else text
    return {name: text.count(needle) for name, needle in LOG_COUNTS.items()}


def verdict(r: Any, log: dict[str, int]) -> str:
    """The run's outcome, or ``stalled: ...`` when the machine could not keep the pace.

    Ground control's process starved for 3 s loses its vehicle links; a rover whose upload
    waits 8 sim s for an item cancels it, and three such failures take the vehicle off that
    fire: either changes what the rule decided, so the run is not a result.
    """
    if r.outcome.startswith("failed"):
        return str(r.outcome)
    if log.get("links_lost"):
        return f"stalled: {log['links_lost']} vehicle links lost (ground control starved)"
    if log.get("missions_failed"):
        return f"stalled: {log['missions_failed']} missions failed (uploads timed out)"
    if r.step_late_max_s > STALL_LATE_S:
        return f"stalled: fire steps {r.step_late_max_s:.0f} sim s behind the clock"
    if r.world_gap_max_s > STALL_GAP_S:
        return f"stalled: no world sample for {r.world_gap_max_s:.1f} s"
    return str(r.outcome)


def _result(row: dict[str, Any]) -> bool:
    """A row that is a result: the drill ran at pace and ended (out, horizon or cut off)."""
    return row["outcome"] in ("all out", "horizon", "cut off")


def _key(row: dict[str, Any]) -> tuple[Any, ...]:
    return (row["seed"], row["scenario"], row["variant"], row["run"], row["code"],
            row["speedup"], row["horizon_s"])  # fmt: skip


def load(path: Path) -> list[dict[str, Any]]:
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines() if line]


def plan_runs(names: list[str], variants: list[str], runs: int) -> list[tuple[int, str, str]]:
    """(run, scenario, variant) in the order to run them: run 0 before repeats; within a run,
    ``fireline`` and ``straight_line`` on every scenario, then the thesis planners scenario by
    scenario (a scenario's row fills before the next one starts)."""
    first = [v for v in variants if not v.startswith("thesis:")]
    thesis = [v for v in variants if v.startswith("thesis:")]
    order = []
    for run in range(runs):
        order += [(run, n, v) for n in names for v in first]
        order += [(run, n, v) for n in names for v in thesis]
    return order


def main(args: argparse.Namespace) -> int:
    variants = [v.strip() for v in args.variants.split(",") if v.strip()]
    unknown = [v for v in variants if v not in VARIANTS]
    if unknown:
        print(f"unknown variants {unknown}; known: {', '.join(VARIANTS)}", file=sys.stderr)
        return 1
    count = args.scenarios
    if args.quick:
        count, variants = 3, ["fireline", "straight_line"]
    results_path = args.results or Path(tempfile.gettempdir()) / "fireline-outcome.jsonl"
    todo = scenarios(count, args.seed, args.speedup, args.horizon)
    if args.walled:
        todo = walled_scenarios(args.speedup, args.horizon)
    drills = dict(todo)
    picked = [n for n, _ in todo]
    if args.only:
        wanted = {int(k) for k in args.only.split(",") if k.strip()}
        picked = [n for k, n in enumerate(picked) if k in wanted]
    code = code_revision()
    rows = load(results_path)
    done = {_key(r) for r in rows if _result(r)}
    if not args.report_only:
        git = git_revision()
        for run, name, variant in plan_runs(picked, variants, args.runs):
            key = (args.seed, name, variant, run, code, args.speedup, args.horizon)
            if key in done:
                continue
            stop_above = None
            if variant.startswith("thesis:") and args.cutoff > 0:
                base = [r["burnt_cells"] for r in rows if r["outcome"] == "all out"
                        and _key(r)[:2] == key[:2] and r["variant"] == "fireline"
                        and _key(r)[4:] == key[4:]]  # fmt: skip
                if base:
                    # At least 10 cells more: a few cells apart is within the run-to-run spread.
                    stop_above = max(int(args.cutoff * max(base)), max(base) + 10)
            load_before = os.getloadavg()[0]
            began = time.monotonic()
            with tempfile.TemporaryDirectory(prefix="fireline-outcome-") as tmp:
                run_dir = Path(tmp)
                if args.keep:
                    run_dir = args.keep / f"{name.split()[0]}-{variant.replace(':', '-')}-{run}"
                r = run_variant(drills[name], variant, run_dir, stop_above)
                log = _log_counts(run_dir / "logs" / "gcs.log")
            row = {
                "seed": args.seed,
                "scenario": name,
                "variant": variant,
                "run": run,
                "outcome": verdict(r, log),
                "burnt_cells": r.ever_burning,
                "burning_at_end": r.burning_at_end,
                "out_at_s": None if r.out_at_s is None else round(r.out_at_s, 1),
                "drill_s": round(r.drill_s, 1),
                "wall_s": round(time.monotonic() - began, 1),
                "incidents": len(r.incidents),
                "unreachable": sum(i["state"] == "unreachable" for i in r.incidents),
                "dispatches": len(r.decision_ms),
                "cut_off_above": stop_above,
                **log,
                "step_late_max_s": round(r.step_late_max_s, 1),
                "world_gap_max_s": round(r.world_gap_max_s, 2),
                "load": [round(load_before, 1), round(os.getloadavg()[0], 1)],
                "speedup": args.speedup,
                "horizon_s": args.horizon,
                "code": code,
                "git": git,
            }
            rows.append(row)
            if _result(row):
                done.add(key)
            with results_path.open("a", encoding="utf-8") as f:
                f.write(json.dumps(row) + "\n")
            print(json.dumps(row), file=sys.stderr, flush=True)
    current = [
        r for r in rows
        if r.get("code") == code and r.get("seed") == args.seed
        and r.get("speedup") == args.speedup and r.get("horizon_s") == args.horizon
    ]  # fmt: skip
    body = report([n for n, _ in todo], variants, current, args, code)
    print(body)
    if args.write:
        sections.write_section(args.write, HEADING, body)
    return 0


def _bound(r: dict[str, Any] | None) -> int | None:
    """What a run that did not end burnt at least (None: it ended, or is no result)."""
    if r is None:
        return None
    if r["outcome"] == "horizon":
        return int(r["burnt_cells"])
    if r["outcome"] == "cut off":
        return int(r["cut_off_above"]) + 1
    return None


def _cell(r: dict[str, Any] | None) -> tuple[str, int | None]:
    """The table's text for one run, and its burnt area when it is a final result."""
    if r is None:
        return "-", None
    if r["outcome"] == "all out":
        return str(r["burnt_cells"]), r["burnt_cells"]
    if r["outcome"] == "horizon":
        return f"{r['burnt_cells']} (horizon)", None
    if r["outcome"] == "cut off":
        return f">{r['cut_off_above']} (cut off)", None
    return ("stalled" if r["outcome"].startswith("stalled") else "failed"), None


def report(
    names: list[str],
    variants: list[str],
    rows: list[dict[str, Any]],
    args: argparse.Namespace,
    code: str,
) -> str:
    first: dict[tuple[str, str], dict[str, Any]] = {}
    every: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in rows:
        k = (r["scenario"], r["variant"])
        every.setdefault(k, []).append(r)
        if r["run"] == 0 and (k not in first or not _result(first[k])):
            first[k] = r
    shown = [v for v in variants if any((n, v) in first for n in names)]
    header = ["scenario", *shown, "least"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    wins = dict.fromkeys(shown, 0)
    finished = dict.fromkeys(shown, 0)
    ratios: dict[str, list[float]] = {v: [] for v in shown}
    for n in names:
        texts, vals = {}, {}
        for v in shown:
            texts[v], vals[v] = _cell(first.get((n, v)))
        final = {v: b for v, b in vals.items() if b is not None}
        if all(t == "-" for t in texts.values()):
            continue
        least = min(final.values()) if final else None
        bounds = [b for v in shown if (b := _bound(first.get((n, v)))) is not None]
        # A run stopped early burnt at least its number: below the least, nobody is best.
        best = [v for v, b in final.items() if b == least]
        if least is not None and any(b < least for b in bounds):
            best = []
        if len(final) + len(bounds) < 2:  # nothing to compare with (a stalled run is none)
            best = []
        for v in final:
            finished[v] += 1
        for v in best:
            wins[v] += 1
            texts[v] = f"**{texts[v]}**"
        base = final.get("fireline")
        if base:
            for v, b in final.items():
                ratios[v].append(b / base)
        cells = [texts[v] for v in shown]
        lines.append("| " + " | ".join([n, *cells, ", ".join(best) or "-"]) + " |")
    summary = [
        "| variant | scenarios run | all out | least burnt (ties count for each) "
        "| burnt vs fireline, median (both out) |",
        "|---|---|---|---|---|",
    ]
    for v in shown:
        ran = sum((n, v) in first for n in names)
        med = f"{statistics.median(ratios[v]):.2f}x" if ratios[v] else "-"
        summary.append(f"| {v} | {ran} | {finished[v]} | {wins[v]} | {med} |")
    spread = ["| scenario | variant | burnt, run by run | spread |", "|---|---|---|---|"]
    for (scenario, variant), rs in sorted(every.items()):
        burnt = [r["burnt_cells"] for r in sorted(rs, key=lambda r: r["run"])
                 if r["outcome"] == "all out"]  # fmt: skip
        if len(burnt) >= 2:
            spread.append(
                f"| {scenario} | {variant} | {', '.join(map(str, burnt))} | "
                f"{max(burnt) - min(burnt)} cells ({(max(burnt) - min(burnt)) / min(burnt):.0%}) |"
            )
    stalled = [r for r in rows if not _result(r)]
    loads = [x for r in rows for x in r.get("load", [])]
    gits = sorted({r["git"] for r in rows})
    walls = [r["wall_s"] for r in rows if _result(r)]
    return "\n".join(
        [
            f"Seeded drills (`--seed {args.seed}`): generated forests of 50-90 cells a side "
            "(10 m cells), obstacle density 8-18 %, wind 0-6 m/s, 1-3 vehicles at a base, 1-5 "
            "ignitions at random cells in the first 4 drill minutes; the bundled drill's fire "
            "(a step of 3 min), pump (60 m reach, 190 s) and check, at "
            f"{args.speedup:g}x. Each number is the cells that ever burnt before every fire "
            "was out (the world's own counters, extinguished cells included); bold is the "
            "least in its row. `(horizon)`: still burning at the "
            f"{args.horizon:g} s safety stop (a lower bound); `(cut off)`: a thesis run "
            f"stopped once it had burnt {args.cutoff:g}x (and 10 cells more than) what `fireline` "
            "burnt (it has lost); "
            "`stalled`/`failed`: the machine could not keep the pace or a part broke (not a "
            "result). `fireline` is ground control's rule (greedy on planned path cost) with "
            "planner `auto`; `straight_line` greedy on straight-line distance (planner "
            "`auto`); `thesis:NAME` ground control's rule with every path planned by that "
            "thesis planner. Ground control runs in the benchmark's process "
            "(`benchmarks/_drill_lab.py`) so that the rule can be swapped; the other parts "
            "are the drill's processes, one drill at a time.",
            "",
            *lines,
            "",
            *summary,
            "",
            "Run-to-run spread (the same scenario, variant and seed run again):",
            "",
            *(spread if len(spread) > 2 else ["(no scenario run twice yet)"]),
            "",
            f"{len(rows) - len(stalled)} runs are results, {len(stalled)} stalled or failed "
            f"(not shown); {sum(walls) / 60:.0f} min of wall time, "
            f"{statistics.median(walls) if walls else float('nan'):.0f} s a drill (median). "
            f"Code revision `{code}` (`git` {', '.join(gits) or '-'}); load average "
            f"{min(loads, default=float('nan')):.1f}-{max(loads, default=float('nan')):.1f} "
            "over the runs.",
            "",
            sections.machine(),
            "",
            "Reproduce: `PYTHONPATH=$PWD .venv/bin/python benchmarks/outcome.py --results "
            "benchmarks/outcome_results.jsonl --write` (resumes: only the missing rows run).",
        ]
    )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_arguments(parser)
    sys.exit(main(parser.parse_args()))
