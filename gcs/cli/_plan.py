"""``fireline plan`` and ``fireline planners``."""

from __future__ import annotations

import argparse
import json
import time

from gcs.cli._args import EXIT_NO_RESULT, EXIT_OK, cell, fail

# Wider than this the terminal drawing is skipped: a 512-column map does not fit a terminal,
# and a crop that wide helps no one (use --plot).
MAX_DRAW_COLUMNS = 160


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "plan",
        help="plan a path on a map and draw it",
        description="Plan a path from START to GOAL on a map file.",
        epilog="example: fireline plan --map forest.map --start 2,3 --goal 7,8 --plot path.png",
    )
    p.add_argument("--map", required=True, help="a Moving AI .map, ASCII .txt or .npy file")
    p.add_argument("--start", required=True, type=cell, metavar="X,Y", help="start cell")
    p.add_argument("--goal", required=True, type=cell, metavar="X,Y", help="goal cell")
    p.add_argument(
        "--planner",
        default="auto",
        help="planner name (see 'fireline planners'); auto: JPS+/JPS if uniform, else A*",
    )
    p.add_argument("--metric", default="octile", choices=("octile", "hops"))
    p.add_argument("--corner-cutting", action="store_true", help="allow diagonals past corners")
    p.add_argument("--connectivity", type=int, default=8, choices=(4, 8))
    p.add_argument("--seed", type=int, default=0, help="seed of the stochastic planners")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="FILE.png", help="write a picture of the path")
    p.set_defaults(run=run_plan)

    q = sub.add_parser("planners", help="list the planners", description="List the planners.")
    q.set_defaults(run=run_planners)


def run_planners(args: argparse.Namespace) -> int:
    from planners import PLANNERS

    width = max(len(name) for name in PLANNERS)
    for spec in PLANNERS.values():
        tag = "optimal" if spec.optimal else "heuristic"
        print(f"{spec.name:<{width}}  {tag:<9}  {spec.summary}")
    return EXIT_OK


def run_plan(args: argparse.Namespace) -> int:
    from planners import Grid, NoPathError, PlannerFailedError, PlanningError, plan

    try:
        grid = Grid.from_file(args.map)
        began = time.perf_counter()
        path = plan(
            grid,
            args.start,
            args.goal,
            planner=args.planner,
            metric=args.metric,
            corner_cutting=args.corner_cutting,
            connectivity=args.connectivity,
            seed=args.seed,
        )
        time_ms = (time.perf_counter() - began) * 1e3
    except (NoPathError, PlannerFailedError) as exc:
        if args.json:
            print(json.dumps({"planner": args.planner, "found": False, "error": str(exc)}))
        return fail(f"no path: {exc}", EXIT_NO_RESULT)
    except PlanningError as exc:
        return fail(str(exc))

    if args.plot:
        from gcs.cli._plots import plot_path

        plot_path(grid, path, args.plot)
    if args.json:
        print(
            json.dumps(
                {
                    "planner": path.planner,
                    "found": True,
                    "cost": path.cost,
                    "hops": path.hops,
                    "length_m": path.length_m,
                    "cells": [list(c) for c in path.cells],
                    "expanded": path.expanded,
                    "time_ms": time_ms,
                }
            )
        )
        return EXIT_OK
    print(draw(grid, path.cells))
    print(
        f"{path.planner}: cost {path.cost:.6g} ({path.metric}), {path.hops} hops, "
        f"{path.length_m:.1f} m, {path.expanded} cells expanded, {time_ms:.2f} ms"
    )
    if args.plot:
        print(f"picture written to {args.plot}")
    return EXIT_OK


def draw(grid: object, cells: tuple[tuple[int, int], ...], margin: int = 2) -> str:
    """The part of the grid around the path, north at the top: S, G, * path, # obstacles."""
    from planners import Grid

    assert isinstance(grid, Grid)
    xs = [c[0] for c in cells]
    ys = [c[1] for c in cells]
    x0, x1 = max(0, min(xs) - margin), min(grid.width - 1, max(xs) + margin)
    y0, y1 = max(0, min(ys) - margin), min(grid.height - 1, max(ys) + margin)
    if x1 - x0 + 1 > MAX_DRAW_COLUMNS:
        return f"(the path spans {x1 - x0 + 1} columns: too wide to draw here; use --plot)"
    marks = {c: "*" for c in cells}
    marks[cells[0]] = "S"
    marks[cells[-1]] = "G"
    rows = []
    for y in range(y1, y0 - 1, -1):
        row = "".join(
            marks.get((x, y), "#" if grid.blocked[y, x] else ".") for x in range(x0, x1 + 1)
        )
        rows.append(row)
    crop = (
        ""
        if (x0, y0, x1, y1) == (0, 0, grid.width - 1, grid.height - 1)
        else (f"\n(cells {x0}..{x1} east, {y0}..{y1} north of a {grid.width} x {grid.height} map)")
    )
    return "\n".join(rows) + crop
