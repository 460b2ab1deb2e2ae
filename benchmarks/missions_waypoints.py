"""How many waypoints the planner's cells become, and what building a mission costs.

Runs A* on the longest Moving AI scenarios of a few maps, then simplifies each path by turning
points and by line-of-sight shortcuts, and builds the full fire-response mission (10 m cells,
rotated 20 degrees). Run by hand:

    PYTHONPATH=. python benchmarks/missions_waypoints.py --per-map 20
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
from pathlib import Path

from missions import fire_response_mission, simplify
from planners import Georef, Grid, plan, read_scenarios

DATA = Path(__file__).resolve().parent.parent / "tests" / "data" / "movingai"
MAPS = ("arena2", "den312d", "Berlin_0_512", "random512-10-0", "maze512-1-0")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--per-map", type=int, default=20, help="scenarios per map (longest)")
    args = parser.parse_args()
    georef = Georef(
        origin_lat_deg=-35.363261, origin_lon_deg=149.165230, cell_size_m=10.0, rotation_deg=20.0
    )
    print(f"python {platform.python_version()}, {args.per_map} longest scenarios per map")
    print("map              cells  turning  shortcut  simplify ms  shortcut ms  build ms")
    for name in MAPS:
        grid = Grid.from_file(str(DATA / f"{name}.map"), georef=georef)
        scen = sorted(read_scenarios(DATA / f"{name}.map.scen"), key=lambda s: -s.optimal_length)
        rows = []
        for s in scen[: args.per_map]:
            path = plan(grid, s.start, s.goal)
            t0 = time.perf_counter()
            turning = simplify(grid, path)
            t1 = time.perf_counter()
            short = simplify(grid, path, shortcut=True)
            t2 = time.perf_counter()
            fire_response_mission(grid, path, fire=path.goal, shortcut=True)
            t3 = time.perf_counter()
            rows.append(
                (
                    len(path.cells),
                    turning.waypoints,
                    short.waypoints,
                    (t1 - t0) * 1e3,
                    (t2 - t1) * 1e3,
                    (t3 - t2) * 1e3,
                )
            )
        cols = list(zip(*rows, strict=True))
        med = [statistics.median(c) for c in cols]
        print(
            f"{name:<16} {med[0]:5.0f}  {med[1]:7.0f}  {med[2]:8.0f}  {med[3]:11.1f}  "
            f"{med[4]:11.1f}  {med[5]:8.1f}"
        )
    print("(medians)")


if __name__ == "__main__":
    main()
