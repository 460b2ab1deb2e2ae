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
so that its assignment rule can be swapped). A drill ends when every fire is out or at the
horizon; the burnt area is the number of cells that ever burnt, counted from ``sim/world``.
Results go to a JSON-lines file as they come (``--results``), so a long run can be resumed
and reported at any point.

    PYTHONPATH=$PWD .venv/bin/python benchmarks/outcome.py [--quick] [--write]
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _HERE]
sys.path.insert(0, str(_HERE.parent))


def _sibling(name: str) -> Any:
    # benchmarks/ is not a package, and its planners.py would shadow the planners package.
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
VARIANTS = ("fireline", *(f"thesis:{n}" for n in THESIS), "straight_line")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scenarios", type=int, default=20)
    p.add_argument("--seed", type=int, default=2026)
    p.add_argument(
        "--variants",
        default=",".join(VARIANTS),
        help=f"comma-separated, of {', '.join(VARIANTS)}",
    )
    p.add_argument("--speedup", type=float, default=60.0)
    p.add_argument("--horizon", type=float, default=1800.0, help="drill seconds after ready")
    p.add_argument("--quick", action="store_true", help="3 scenarios, fireline and straight line")
    p.add_argument("--results", type=Path, help="JSON lines, appended; runs already in it are kept")
    p.add_argument("--report-only", action="store_true", help="only tabulate --results")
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
        ign = []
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
        name = f"s{k:02d} {size}x{size} w{drill.wind_m_s:g} v{vehicles} f{fires}"
        out.append((name, drill))
    return out


def run_variant(drill: Any, variant: str, tmp: Path) -> Any:
    from dataclasses import replace

    rule = lab.RULES["straight_line" if variant == "straight_line" else "path_cost"]
    planner = variant.split(":", 1)[1] if variant.startswith("thesis:") else "auto"
    return lab.run_lab(replace(drill, planner=planner), tmp, rule=rule)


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
    done: dict[tuple[str, str], dict[str, Any]] = {}
    if results_path.exists():
        for line in results_path.read_text(encoding="utf-8").splitlines():
            row = json.loads(line)
            done[(row["scenario"], row["variant"])] = row
    todo = scenarios(count, args.seed, args.speedup, args.horizon)
    if not args.report_only:
        for name, drill in todo:
            for variant in variants:
                if (name, variant) in done:
                    continue
                began = time.monotonic()
                with tempfile.TemporaryDirectory(prefix="fireline-outcome-") as tmp:
                    r = run_variant(drill, variant, Path(tmp))
                row = {
                    "scenario": name,
                    "variant": variant,
                    "outcome": r.outcome,
                    "burnt_cells": r.ever_burning,
                    "burning_at_end": r.burning_at_end,
                    "drill_s": round(r.drill_s, 1),
                    "wall_s": round(time.monotonic() - began, 1),
                    "incidents": len(r.incidents),
                    "unreachable": sum(i["state"] == "unreachable" for i in r.incidents),
                }
                done[(name, variant)] = row
                with results_path.open("a", encoding="utf-8") as f:
                    f.write(json.dumps(row) + "\n")
                print(json.dumps(row), file=sys.stderr, flush=True)
    body = report([n for n, _ in todo], variants, done, args, results_path)
    print(body)
    if args.write:
        sections.write_section(args.write, HEADING, body)
    return 0


def report(
    names: list[str],
    variants: list[str],
    done: dict[tuple[str, str], dict[str, Any]],
    args: argparse.Namespace,
    results_path: Path,
) -> str:
    shown = [v for v in variants if any((n, v) in done for n in names)]
    header = ["scenario", *shown, "least"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    wins = dict.fromkeys(shown, 0)
    ratios: dict[str, list[float]] = {v: [] for v in shown}
    complete = 0
    for n in names:
        cells = []
        row_vals: dict[str, int] = {}
        for v in shown:
            r = done.get((n, v))
            if r is None:
                cells.append("-")
                continue
            mark = "" if r["outcome"] == "all out" else (
                " (failed)" if r["outcome"].startswith("failed") else " (horizon)"
            )  # fmt: skip
            cells.append(f"{r['burnt_cells']}{mark}")
            if not r["outcome"].startswith("failed"):
                row_vals[v] = r["burnt_cells"]
        if not row_vals:
            continue
        if len(row_vals) == len(shown):
            complete += 1
        least = min(row_vals.values())
        best = [v for v, b in row_vals.items() if b == least]
        for v in best:
            wins[v] += 1
        base = row_vals.get("fireline")
        if base:
            for v, b in row_vals.items():
                ratios[v].append(b / base)
        lines.append("| " + " | ".join([n, *cells, ", ".join(best)]) + " |")
    summary = [
        "| variant | scenarios least burnt (ties count for each) | burnt vs fireline, median |",
        "|---|---|---|",
    ]
    for v in shown:
        med = statistics.median(ratios[v]) if ratios[v] else float("nan")
        summary.append(f"| {v} | {wins[v]} | {med:.2f}x |")
    return "\n".join(
        [
            f"Seeded drills (`--seed {args.seed}`): generated forests of 50-90 cells a side "
            "(10 m cells), obstacle density 8-18 %, wind 0-6 m/s, 1-3 vehicles at a base, 1-5 "
            f"ignitions at random cells in the first 4 drill minutes, at {args.speedup:g}x. "
            "Each scenario is run once per variant with the same events; the number is the "
            "cells that ever burnt (from `sim/world`). A drill ends when every fire is out; "
            f"`(horizon)` marks one stopped at {args.horizon:g} drill seconds with fire still "
            "burning (its count is then the area burnt by the horizon), `(failed)` one whose "
            "drill broke. `fireline` is ground control's rule (greedy on planned path cost) "
            "with planner `auto`; `thesis:NAME` the same rule with that thesis planner; "
            "`straight_line` greedy on straight-line distance. Ground control runs in the "
            "benchmark's process (`benchmarks/_drill_lab.py`) so that the rule can be swapped; "
            "the other parts are the drill's processes.",
            "",
            f"{complete} of {len(names)} scenarios ran with every variant shown.",
            "",
            *lines,
            "",
            *summary,
            "",
            sections.machine(),
            "",
            "Reproduce: `PYTHONPATH=$PWD .venv/bin/python benchmarks/outcome.py --results "
            f"outcome.jsonl --write` (variants: `--variants {','.join(variants)}`).",
        ]
    )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_arguments(parser)
    sys.exit(main(parser.parse_args()))
