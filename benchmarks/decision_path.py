"""Ground control's decision path at forest scale, in process, stage by stage.

The forest scale drill's map (a generated 1000 x 1000 forest, its 8 bases and its ignitions,
``forest_scale.layout``), with two large fires already in ground control's book (discs of
``--big`` and a third of that radius: about 20,000 and 2,000 burning cells, as the drill has
them a few minutes in), then one new one-cell fire at each further ignition. Ground control is
the real ``GroundControl`` with the gcs tests' in-process rovers standing at the bases (no
Zenoh, no MAVLink: what is timed is ground control's own work). Each decision is one call of
its decision round's assignment step (``_assign``, as ``_round`` calls it), and its stages
come from ground control's own stamps (``DecisionTiming.stages_ms``): ``prepare`` (the round's
work on the loop before planning), ``plan`` (on the planning thread, and back), ``build``
(the mission) and ``start`` (the book, to the upload's start). Once every rover is out, new
fires take re-pointed ones (initial attack).

Cheap enough to iterate with (a few seconds after the map is built), unlike the drill; the
alert intake and the loop's other work (the rovers' telemetry) are the drill's
(``forest_scale.py --lab``). ``--loop-load`` stands in for that other work: a task on the
loop spends that fraction of every 10 ms in Python bytecode, as parsing 8 links' MAVLink
would, so that the planning thread and the loop contend for the GIL as in the drill.

``--lag`` then times the loop itself while the planning thread plans: every base to every
fire on the drill's map, once on the uniform map (``auto``: JPS, JPS+) and once on the
planning grid with the first fire burning (its edge costly: compiled A*), each batch one
``asyncio.to_thread`` call as ground control makes it, while a task on the loop sleeps 1 ms
at a time and records how late it wakes. A search that holds the GIL holds the loop for as
long as it runs.

    PYTHONPATH=$PWD .venv/bin/python benchmarks/decision_path.py [--rounds 3] [--loop-load 0.5]
        [--lag]
"""

from __future__ import annotations

import argparse
import asyncio
import importlib.util
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

_HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(_HERE.parent))  # the checkout's packages (and tests' helpers) first

from gcs._alerts import Alert  # noqa: E402
from gcs._app import (  # noqa: E402
    SWITCH_INTERVAL_S,
    DecisionTiming,
    GcsConfig,
    GroundControl,
    _Tracked,
)
from gcs._dispatch import planning_grid  # noqa: E402
from planners import Georef, Grid, PlanningError, plan  # noqa: E402
from tests.gcs._gcscore_rover import FakeRover  # noqa: E402


def _sibling(name: str) -> Any:
    mod = f"fireline_bench_{name}"
    if mod not in sys.modules:
        spec = importlib.util.spec_from_file_location(mod, _HERE / f"{name}.py")
        assert spec is not None
        assert spec.loader is not None
        sys.modules[mod] = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(sys.modules[mod])
    return sys.modules[mod]


GROWTH = 30  # cells the large fires grow by between two new fires


def _disc(grid: Grid, centre: tuple[int, int], radius: int) -> list[tuple[int, int]]:
    cx, cy = centre
    return [
        (x, y)
        for y in range(max(0, cy - radius), min(grid.height, cy + radius + 1))
        for x in range(max(0, cx - radius), min(grid.width, cx + radius + 1))
        if (x - cx) ** 2 + (y - cy) ** 2 <= radius**2 and grid.is_free((x, y))
    ]


def _alert(cell: tuple[int, int], seq: int) -> Alert:
    now = time.time_ns()
    return Alert(cell=cell, seq=seq, stamp_ns=now, sim_s=0.0, temperature_c=95.0,
                 rule="threshold", via="bench", received_ns=now)  # fmt: skip


async def _busy(load: float) -> None:
    """Keep the loop busy in Python for ``load`` of every 10 ms (the drill's MAVLink)."""
    period_s = 0.010
    while True:
        end = time.perf_counter() + load * period_s
        while time.perf_counter() < end:
            pass
        await asyncio.sleep((1.0 - load) * period_s)


async def _one_drill(grid: Grid, bases: list[tuple[int, int]], fires: list[tuple[int, int]],
                     big: int, verbose: bool, load: float) -> list[DecisionTiming]:  # fmt: skip
    connections = tuple(f"fake:{i + 1}" for i in range(len(bases)))
    config = GcsConfig(grid=grid, connections=connections, planner="auto", join_cells=3)
    gcs = GroundControl(config, session=None)
    gcs.warm_map()  # as GroundControl.run does before it serves
    async with asyncio.TaskGroup() as tg:
        gcs._tg = tg
        busy = tg.create_task(_busy(load)) if load > 0 else None
        for i, cell in enumerate(bases):
            rover = FakeRover(sysid=i + 1, grid=grid, cell=cell)
            gcs.vehicles[i + 1] = _Tracked(control=rover, connection=connections[i])
        seq = 0
        # Each large fire is dispatched while small (60 and 40 cells: three vehicles and two),
        # then grows to its size with its vehicles on the way, as in the drill; three rovers
        # stay idle (one of them walled in by the generated forest).
        grown = []
        for centre, radius, small in ((fires[0], big, 60), (fires[1], max(1, big // 3), 40)):
            cells = sorted(
                _disc(grid, centre, radius),
                key=lambda c: (c[0] - centre[0]) ** 2 + (c[1] - centre[1]) ** 2,
            )
            for cell in cells[:small]:
                seq += 1
                gcs._file(_alert(cell, seq), time.perf_counter_ns())
            await gcs._assign()
            await asyncio.sleep(0.05)  # their uploads (5 ms each in the test rover) finish
            grown += cells[small:]
        # All but the outermost cells now; those come GROWTH a decision: the front moves on
        # between decisions, as in the drill (a fire's cells, and its ring, are new each time).
        ahead = grown[-GROWTH * len(fires) :]
        for cell in grown[: len(grown) - len(ahead)]:
            seq += 1
            gcs._file(_alert(cell, seq), time.perf_counter_ns())
        for k, cell in enumerate(fires[2:]):
            for grow in ahead[k * GROWTH : (k + 1) * GROWTH]:
                seq += 1
                gcs._file(_alert(grow, seq), time.perf_counter_ns())
            await gcs._assign()  # the round the growth sets off, as in the drill
            await asyncio.sleep(0.05)
            seq += 1
            gcs._file(_alert(cell, seq), time.perf_counter_ns())
            await gcs._assign()
            await asyncio.sleep(0.05)
        out = list(gcs.timings)
        if verbose:
            for t in out:
                print(
                    t.incident,
                    t.sysid,
                    t.first,
                    t.repointed_from,
                    {k: round(v, 1) for k, v in t.stages_ms().items()},
                    f"{t.plan_s:.3f}",
                )
        for vehicle in gcs.vehicles.values():
            if vehicle.task is not None:
                vehicle.task.cancel()
        if busy is not None:
            busy.cancel()
    return out


def _plan_all(grid: Grid, pairs: list[tuple[tuple[int, int], tuple[int, int]]]) -> int:
    found = 0
    for start, goal in pairs:
        try:
            plan(grid, start, goal, planner="auto")
            found += 1
        except PlanningError:
            pass  # a walled-in base: searched all the same
    return found


async def _loop_lag(grid: Grid, pairs: list[tuple[tuple[int, int], tuple[int, int]]]) -> str:
    """One batch of plans on the planning thread, and how late the loop's 1 ms sleeps woke."""
    late_ms: list[float] = []
    done = asyncio.Event()

    async def ticker() -> None:
        while not done.is_set():
            t = time.perf_counter()
            await asyncio.sleep(0.001)
            late_ms.append((time.perf_counter() - t) * 1e3 - 1.0)

    task = asyncio.create_task(ticker())
    began = time.perf_counter()
    found = await asyncio.to_thread(_plan_all, grid, pairs)
    took_ms = (time.perf_counter() - began) * 1e3
    done.set()
    await task
    a = np.asarray(late_ms)
    return (f"{found} of {len(pairs)} found | {took_ms:.0f} | {len(a)} | {np.median(a):.1f} / "
            f"{np.percentile(a, 99):.1f} / {a.max():.1f}")  # fmt: skip


def _lag_table(grid: Grid, bases: list[tuple[int, int]], fires: list[tuple[int, int]],
               big: int) -> None:  # fmt: skip
    pairs = [(b, f) for b in bases for f in fires[2:8]]
    burning = planning_grid(grid, set(_disc(grid, fires[0], big)))
    print("\n| plans on the thread | paths | thread ms | loop ticks | loop late, median / p99 / "
          "max ms |\n|---|---|---|---|---|")  # fmt: skip
    for name, g in (("uniform map (auto: JPS, JPS+)", grid), ("planning grid (auto: A*)", burning)):
        _plan_all(g, pairs[:2])  # the grid's workspace and JPS+ table, as a second query has
        print(f"| {name} | " + asyncio.run(_loop_lag(g, pairs)) + " |")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rounds", type=int, default=3, help="drills (each with fresh state)")
    p.add_argument("--big", type=int, default=80, help="the first fire's radius, cells")
    p.add_argument("--verbose", action="store_true", help="print every decision's stages")
    p.add_argument("--lag", action="store_true",
                   help="also time the loop while the planning thread plans")  # fmt: skip
    p.add_argument("--loop-load", type=float, default=0.0,
                   help="fraction (0-1) of the loop's time spent in other Python work")  # fmt: skip
    p.add_argument("--switch-interval", type=float, default=SWITCH_INTERVAL_S, metavar="S",
                   help="the GIL switch interval (default ground control's, "
                   f"{SWITCH_INTERVAL_S:g} s; Python's own is 0.005)")  # fmt: skip
    args = p.parse_args(argv)
    if not args.switch_interval > 0:
        p.error("--switch-interval is seconds, more than 0")
    sys.setswitchinterval(args.switch_interval)
    if not 0.0 <= args.loop_load < 1.0:
        p.error("--loop-load is a fraction of the loop's time, from 0 up to (not including) 1")
    forest = _sibling("forest_scale")
    lab = _sibling("_drill_lab")
    fs = argparse.Namespace(size=1000, vehicles=8, ignitions=20, horizon=900.0, every=30.0,
                            seed=12, quick=False)  # fmt: skip
    bases, ignitions = forest.layout(fs)
    fires = [c for c, _ in ignitions]
    drill = lab.LabDrill(width=1000, height=1000, map_seed=12, vehicles=tuple(bases),
                         ignitions=tuple(ignitions))  # fmt: skip
    with tempfile.TemporaryDirectory(prefix="fireline-decision-") as tmp:
        path = lab.write_map(drill, Path(tmp) / "forest.map")
        georef = Georef(origin_lat_deg=lab.ORIGIN[0], origin_lon_deg=lab.ORIGIN[1],
                        cell_size_m=10.0)  # fmt: skip
        grid = Grid.from_file(str(path), georef=georef)
    lab._warm_up(grid, drill)  # the compiled planners' first load, as the drill lab does
    timings: list[DecisionTiming] = []
    for _ in range(args.rounds):
        timings += asyncio.run(
            _one_drill(grid, bases, fires, args.big, args.verbose, args.loop_load)
        )
    names = ("prepare", "plan", "build", "start")
    rows: dict[str, list[tuple[float, ...]]] = {"idle": [], "re-pointed": []}
    for t in timings:
        st = t.stages_ms()
        if not st or not t.first:
            continue
        total = (t.upload_started_perf_ns - t.round_perf_ns) / 1e6
        rows["idle" if t.repointed_from is None else "re-pointed"].append(
            (*(st[n] for n in names), t.plan_s * 1e3, total)
        )
    print("| decisions | n | " + " | ".join(names) + " | of plan, the thread | round to upload |")
    print("|---|---|" + "---|" * (len(names) + 2))
    for kind, values in rows.items():
        if not values:
            continue
        a = np.asarray(values)
        cells = [f"{np.median(a[:, k]):.1f} / {np.percentile(a[:, k], 99):.1f}"
                 for k in range(a.shape[1])]  # fmt: skip
        print(f"| {kind} (median / p99 ms) | {len(values)} | " + " | ".join(cells) + " |")
    if args.lag:
        _lag_table(grid, bases, fires, args.big)
    return 0


if __name__ == "__main__":
    sys.exit(main())
