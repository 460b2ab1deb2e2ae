"""``fireline compare``: every planner side by side, on the thesis's protocol or a map's scenarios.

The logic is :mod:`planners._compare`; this module parses, prints the tables, writes the JSON
and draws the pictures in the spirit of the thesis's Figs. 10.4.1-10.4.6 (time and path cost
against the number of obstacles, one line per planner).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
from collections.abc import Callable
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Any

from gcs.cli._args import EXIT_BAD_INPUT, EXIT_OK, fail

if TYPE_CHECKING:
    from planners._compare import CurvePoint, Report


def _ints(text: str) -> tuple[int, ...]:
    try:
        values = tuple(int(p) for p in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated integers, got {text!r}"
        ) from None
    if not values or any(v < 1 for v in values):
        raise argparse.ArgumentTypeError(f"expected positive integers, got {text!r}")
    return values


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "compare",
        help="run every planner side by side and compare them with the optimum",
        description=(
            "Run every planner on one scenario set and print, per grid, the success rate, "
            "failures by kind, path cost over A*'s optimum (hops and octile) and median time. "
            "By default the set is the thesis's protocol (ch. 3.2): 5x5, 10x10 and 20x20 grids, "
            "50/75/100 seeded runs, plus Tables 10.4.1 and 10.4.2."
        ),
        epilog=(
            "examples: fireline compare --seed 1 --plot out/ ; "
            "fireline compare --map arena2.map --scen arena2.map.scen --limit 200 --json"
        ),
    )
    p.add_argument("--map", help="a map file to compare on (with --scen)")
    p.add_argument("--scen", help="a Moving AI .scen file of queries on --map")
    p.add_argument("--limit", type=int, help="use only the first N scenario lines")
    p.add_argument(
        "--sizes", type=_ints, default=None, metavar="N,N,..", help="grid sides (5,10,20)"
    )
    p.add_argument(
        "--runs", type=_ints, default=None, metavar="R,R,..", help="runs per size (50,75,100)"
    )
    p.add_argument("--no-tables", action="store_true", help="leave out the ch. 10 table groups")
    p.add_argument(
        "--planners",
        help="comma-separated planner names (default: all); astar is always added as the reference",
    )
    p.add_argument("--seed", type=int, default=0, help="seeds the scenarios and the planners")
    p.add_argument(
        "--metric",
        default="hops",
        choices=("hops", "octile"),
        help="what optimal planners minimise",
    )
    p.add_argument(
        "--corner-cutting",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="diagonals past blocked corners (default: on for the thesis protocol, off for a map)",
    )
    p.add_argument(
        "--repeats", type=int, default=1, help="time each call this often, keep the best"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of tables")
    p.add_argument("--plot", metavar="DIR", help="write time and cost pictures per grid into DIR")
    p.set_defaults(run=run_compare)


def run_compare(args: argparse.Namespace) -> int:
    from planners import PLANNERS, Grid, PlanningError, read_scenarios
    from planners._compare import THESIS_SIZES, run_compare, scenario_queries, thesis_protocol

    if (args.map is None) != (args.scen is None):
        return fail("--map and --scen go together")
    if args.repeats < 1:
        return fail("--repeats must be at least 1")
    names = None
    if args.planners:
        names = [n.strip() for n in args.planners.split(",") if n.strip()]
        unknown = [n for n in names if n not in PLANNERS]
        if unknown:
            return fail(f"unknown planner(s) {', '.join(unknown)}; known: {', '.join(PLANNERS)}")
        if "astar" not in names:
            names.insert(0, "astar")  # the reference every ratio is taken against
    try:
        if args.map is not None:
            grid = Grid.from_file(args.map)
            scenarios = read_scenarios(args.scen)
            queries = scenario_queries(
                grid, scenarios, group=FsPath(args.map).stem, limit=args.limit
            )
            for q in queries:
                grid.check_endpoint("start", q.start)
                grid.check_endpoint("goal", q.goal)
            corner_cutting = bool(args.corner_cutting)
        else:
            sizes = args.sizes or tuple(n for n, _ in THESIS_SIZES)
            runs = args.runs or tuple(r for _, r in THESIS_SIZES)
            if len(sizes) != len(runs):
                return fail(f"--sizes has {len(sizes)} values but --runs has {len(runs)}")
            queries = thesis_protocol(
                args.seed, tuple(zip(sizes, runs, strict=True)), tables=not args.no_tables
            )
            corner_cutting = True if args.corner_cutting is None else args.corner_cutting
        if not queries:
            return fail("no queries to run")
        report = run_compare(
            queries,
            names,
            metric=args.metric,
            corner_cutting=corner_cutting,
            seed=args.seed,
            repeats=args.repeats,
        )
    except (PlanningError, ValueError) as exc:
        return fail(str(exc), EXIT_BAD_INPUT)

    if args.plot:
        out = FsPath(args.plot)
        out.mkdir(parents=True, exist_ok=True)
        written = plot_report(report, out)
    else:
        written = []
    if args.json:
        print(json.dumps(to_json(report), allow_nan=False))
        return EXIT_OK
    print(format_report(report))
    for path in written:
        print(f"picture written to {path}")
    return EXIT_OK


def _clean(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    return value


def to_json(report: Report) -> dict[str, Any]:
    return {
        "version": 1,
        "planners": list(report.planners),
        "corner_cutting": report.corner_cutting,
        "metric": report.metric,
        "summaries": [_clean(dataclasses.asdict(s)) for s in report.summaries],
        "points": [_clean(dataclasses.asdict(p)) for p in report.points],
        "runs": [_clean(dataclasses.asdict(r)) for r in report.runs],
    }


def _num(value: float | None, digits: int = 3) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value:.{digits}f}"


def format_report(report: Report) -> str:
    """One table per group: success, failures by kind, cost over optimal, median time."""
    lines = []
    header = (
        f"{'planner':<13} {'success':>8} {'in scope':>8}  {'hops/opt':>13}  {'octile/opt':>13}  "
        f"{'median ms':>9}  {'vs A*':>6}  failures"
    )
    sub = f"{'':<13} {'':>8} {'':>8}  {'mean':>6} {'worst':>6}  {'mean':>6} {'worst':>6}"
    for group in report.groups():
        rows = [s for s in report.summaries if s.group == group]
        q, solvable = rows[0].queries, rows[0].solvable
        lines.append(
            f"== {group}: {q} queries, {solvable} solvable, corner cutting "
            f"{'on' if report.corner_cutting else 'off'} =="
        )
        lines.append(header)
        lines.append(sub)
        for s in rows:
            failures = ", ".join(f"{k} {v}" for k, v in s.failures.items()) or "-"
            rate = "-" if math.isnan(s.success_rate) else f"{100 * s.success_rate:.1f}%"
            scope = "-" if math.isnan(s.in_scope_rate) else f"{100 * s.in_scope_rate:.1f}%"
            name = s.planner + ("*" if s.optimal else "")
            lines.append(
                f"{name:<13} {rate:>8} {scope:>8}  "
                f"{_num(s.mean_hops_ratio):>6} {_num(s.worst_hops_ratio):>6}  "
                f"{_num(s.mean_octile_ratio):>6} {_num(s.worst_octile_ratio):>6}  "
                f"{s.median_time_ms:>9.3f}  {_num(s.time_vs_astar, 2):>6}  {failures}"
            )
        lines.append("")
    lines.append(
        "* optimal planner. success: paths on solvable queries; in scope: the same, leaving out "
        "queries that break the planner's stated assumptions; failures: over all queries "
        "(no-path is the right answer on an unsolvable one). vs A*: median of time / A*'s time."
    )
    return "\n".join(lines)


def plot_report(report: Report, out: FsPath) -> list[FsPath]:
    """Per group, ``<group>-time.png`` and ``<group>-cost.png`` against the obstacle count, and
    for the groups with one start and goal (ch. 10's tables) ``<group>-no-obstacles.png``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    for group in report.fixed_ends:
        # Figs. 10.4.1 and 10.4.2: each planner's time and path cost without obstacles.
        free = [p for p in report.points if p.group == group and p.obstacles == 0]
        if not free:
            continue
        fig, (left, right) = plt.subplots(1, 2, figsize=(9.0, 3.8))
        names = [p.planner for p in free]
        left.bar(names, [p.median_time_ms for p in free])
        left.set_ylabel("median time (ms)")
        left.set_yscale("log")
        right.bar(names, [p.mean_hops if p.mean_hops is not None else 0.0 for p in free])
        right.set_ylabel("path cost (hops; 0 = no path)")
        for ax in (left, right):
            ax.tick_params(axis="x", labelrotation=60, labelsize=7)
        fig.suptitle(f"{group}: without obstacles")
        fig.tight_layout()
        path = out / f"{group}-no-obstacles.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        written.append(path)
    for group in report.groups():
        pts = [p for p in report.points if p.group == group]
        cost: tuple[str, str, Callable[[CurvePoint], float | None]] = (
            ("cost", "mean path cost (hops)", lambda p: p.mean_hops)
            if group in report.fixed_ends
            else ("cost", "mean path cost / optimal (hops)", lambda p: p.mean_hops_ratio)
        )
        measures: tuple[tuple[str, str, Callable[[CurvePoint], float | None]], ...] = (
            ("time", "median time (ms)", lambda p: p.median_time_ms),
            cost,
        )
        for what, ylabel, value in measures:
            fig, ax = plt.subplots(figsize=(7.0, 4.5))
            for name in report.planners:
                xy = [
                    (p.obstacles, v)
                    for p in pts
                    if p.planner == name and (v := value(p)) is not None
                ]
                if not xy:
                    continue
                ax.plot(
                    [x for x, _ in xy],
                    [y for _, y in xy],
                    marker="o",
                    markersize=3,
                    linewidth=1.2,
                    label=name,
                )
            ax.set_xlabel("number of obstacles")
            ax.set_ylabel(ylabel)
            if what == "time":
                ax.set_yscale("log")
            ax.set_title(f"{group}: {ylabel} against obstacles")
            ax.grid(True, linewidth=0.3)
            ax.legend(fontsize=7, ncol=2)
            fig.tight_layout()
            path = out / f"{group}-{what}.png"
            fig.savefig(path, dpi=100)
            plt.close(fig)
            written.append(path)
    return written
