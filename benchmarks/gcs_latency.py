"""Ground control's decision latency: alert received -> mission upload started.

Runs the real ground-control process (``gcs.run_ground_control``) on a real Zenoh session on
loopback, with in-process vehicles behind ``VehicleControl`` (the rover of the gcs tests, fast
enough that each fire is out before the next alert), and a second Zenoh session publishing one
alert at a time, as a sensor node would. For each alert it takes the time from the moment
ground control's Zenoh callback received the sample to the moment the chosen vehicle's
``upload()`` was entered: validation, incident filing, the planning grid, planning every
(idle vehicle, fire) pair and the assignment. Fires are drawn at random (seeded) among the
free cells the vehicles can reach.

    PYTHONPATH=$PWD .venv/bin/python benchmarks/gcs_latency.py --sizes 100 1000 --trials 40 8

Prints a Markdown table (median, p99, mean planning share) and, with ``--json FILE``, writes
the raw samples.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import platform
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gcs._app import GcsConfig, GroundControl, run_ground_control
from gcs._dispatch import region
from logs import ZenohOptions, free_tcp_endpoint, key, open_session
from planners import Georef, Grid
from tests.gcs._gcscore_harness import alert_payload
from tests.gcs._gcscore_rover import FakeRover, factory_for

SITE = "bench"


def make_grid(size: int, rng: np.random.Generator, density: float) -> Grid:
    occupied = rng.random((size, size)) < density
    return Grid.from_occupancy(
        occupied, georef=Georef(origin_lat_deg=-35.36, origin_lon_deg=149.16, cell_size_m=5.0)
    )


def percentile(values: list[float], q: float) -> float:
    return float(np.percentile(np.asarray(values), q, method="linear"))


async def run_size(
    size: int, trials: int, vehicles: int, seed: int, density: float
) -> dict[str, Any]:
    rng = np.random.default_rng(seed)
    grid = make_grid(size, rng, density)
    free = np.argwhere(~grid.blocked)
    start = tuple(int(v) for v in free[len(free) // 2][::-1])
    reach = sorted(region(grid, start))  # type: ignore[arg-type]
    homes = [reach[int(i)] for i in rng.choice(len(reach), size=vehicles, replace=False)]
    rovers = {
        f"bench:{i + 1}": FakeRover(sysid=i + 1, grid=grid, cell=home, speedup=1e5)
        for i, home in enumerate(homes)
    }
    endpoint = free_tcp_endpoint()
    config = GcsConfig(
        grid=grid,
        connections=tuple(rovers),
        zenoh=ZenohOptions(site=SITE, listen=(endpoint,)),
        extinguish_s=0.0,
    )
    ready: asyncio.Future[GroundControl] = asyncio.get_running_loop().create_future()
    task = asyncio.create_task(
        run_ground_control(config, factory_for(rovers), started=ready.set_result)
    )
    gcs = await asyncio.wait_for(asyncio.shield(ready), 60)
    client = await asyncio.to_thread(open_session, ZenohOptions(site=SITE, connect=(endpoint,)))
    samples: list[dict[str, Any]] = []
    try:
        await asyncio.sleep(1.0)  # routes up
        for k in range(trials):
            cell = reach[int(rng.integers(len(reach)))]
            while gcs.book.at(cell) is not None or any(r.cell() == cell for r in rovers.values()):
                cell = reach[int(rng.integers(len(reach)))]
            before = len(gcs.timings)
            client.put(key(SITE, f"wsan/alerts/{cell[0]}/{cell[1]}"), alert_payload(*cell, seq=k))
            deadline = time.monotonic() + 120
            while len(gcs.timings) == before or not any(
                r.upload_started_ns
                and r.upload_started_ns[-1] >= gcs.timings[-1].upload_started_perf_ns
                for r in rovers.values()
            ):
                if time.monotonic() > deadline:
                    raise TimeoutError(f"no dispatch for the fire at {cell}")
                await asyncio.sleep(0.001)
            timing = gcs.timings[-1]
            rover = rovers[next(c for c, r in rovers.items() if r.state.sysid == timing.sysid)]
            upload_ns = rover.upload_started_ns[-1]
            samples.append(
                {
                    "cell": list(cell),
                    "vehicle": timing.sysid,
                    "latency_s": (upload_ns - timing.received_perf_ns) / 1e9,
                    "plan_s": timing.plan_s,
                }
            )
            # Let the fire go out and the vehicle come free before the next alert.
            incident = timing.incident
            while gcs.book.get(incident).state.value != "out":  # type: ignore[union-attr]
                await asyncio.sleep(0.002)
            while any(t.task is not None for t in gcs.vehicles.values()):
                await asyncio.sleep(0.002)
    finally:
        task.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await task
        await asyncio.to_thread(client.close)
    lat = [s["latency_s"] for s in samples]
    plan = [s["plan_s"] for s in samples]
    return {
        "size": size,
        "trials": trials,
        "vehicles": vehicles,
        "density": density,
        "seed": seed,
        "median_ms": statistics.median(lat) * 1e3,
        "p99_ms": percentile(lat, 99) * 1e3,
        "max_ms": max(lat) * 1e3,
        "plan_median_ms": statistics.median(plan) * 1e3,
        "samples": samples,
    }


def cpu_model() -> str:
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor() or "unknown"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[100, 1000])
    parser.add_argument("--trials", type=int, nargs="+", default=[40, 8])
    parser.add_argument("--vehicles", type=int, default=2)
    parser.add_argument("--density", type=float, default=0.2, help="obstacle fraction")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--json", metavar="FILE")
    args = parser.parse_args()
    trials = args.trials + [args.trials[-1]] * (len(args.sizes) - len(args.trials))
    results = [
        asyncio.run(run_size(size, n, args.vehicles, args.seed, args.density))
        for size, n in zip(args.sizes, trials, strict=False)
    ]
    import os

    print(f"machine: {os.cpu_count()} cores, {cpu_model()}, Python {platform.python_version()}")
    print("| grid | alerts | vehicles | median | p99 | max | planning (median) |")
    print("|---|---|---|---|---|---|---|")
    for r in results:
        print(
            f"| {r['size']} x {r['size']} | {r['trials']} | {r['vehicles']} | "
            f"{r['median_ms']:.1f} ms | {r['p99_ms']:.1f} ms | {r['max_ms']:.1f} ms | "
            f"{r['plan_median_ms']:.1f} ms |"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
