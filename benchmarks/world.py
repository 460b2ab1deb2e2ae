"""Benchmark: the world's step time at 1000 x 1000, the alerts per second the sensor network
carries over Zenoh, and the delay from ignition to alert.

Run from the repository root::

    PYTHONPATH=$PWD .venv/bin/python benchmarks/world.py [--quick]

It prints a Markdown section for BENCHMARKS.md (``## Fire spread and the sensor network``).
Every Zenoh session is on loopback (``tcp/127.0.0.1``), publisher and subscriber in one process.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import threading
import time
from typing import Any

import numpy as np
import zenoh

import logs
from planners import Grid
from sitl_bridge import (
    FireParams,
    Ignition,
    SensorNetwork,
    SensorParams,
    SimConfig,
    SimProcess,
    Terrain,
    Wind,
    World,
)

SITE = "bench"


def _open_terrain(n: int) -> Terrain:
    return Terrain.from_grid(Grid.from_occupancy(np.zeros((n, n), dtype=bool)))


def bench_step(n: int, steps: int) -> dict[str, Any]:
    """Fire step plus every node sensing, on an n x n forest with a growing fire."""
    terrain = _open_terrain(n)
    world = World.create(
        terrain,
        seed=1,
        fire=FireParams(step_s=10.0, burn_time_s=30.0),
        wind=Wind(speed_m_s=5.0, from_deg=270.0),
    )
    net = SensorNetwork(
        width=n, height=n, cell_size_m=1.0, rng=np.random.default_rng(2), params=SensorParams()
    )
    # A 200-cell line of fire: the front grows into the thousands of cells.
    world.ignite([(n // 4, y) for y in range(n // 2 - 100, n // 2 + 100)])
    fire_ms, sense_ms, fronts = [], [], []
    for _ in range(steps):
        t0 = time.perf_counter()
        world.step()
        t1 = time.perf_counter()
        net.sense(burning=world.fire.burning_flat(), now_s=world.time_s, dt_s=10.0)
        t2 = time.perf_counter()
        fire_ms.append((t1 - t0) * 1e3)
        sense_ms.append((t2 - t1) * 1e3)
        fronts.append(world.fire.burning_count())
    total = [a + b for a, b in zip(fire_ms, sense_ms, strict=True)]
    return {
        "cells": n * n,
        "steps": steps,
        "front_max": max(fronts),
        "burnt": world.fire.burnt_count(),
        "fire_ms_median": statistics.median(fire_ms),
        "fire_ms_max": max(fire_ms),
        "sense_ms_median": statistics.median(sense_ms),
        "sense_ms_max": max(sense_ms),
        "total_ms_median": statistics.median(total),
        "total_ms_p95": float(np.percentile(total, 95)),
        "total_ms_max": max(total),
    }


class _Counter:
    def __init__(self, work_s: float = 0.0) -> None:
        self.work_s = work_s
        self.n = 0
        self.first = 0.0
        self.last = 0.0
        self.lock = threading.Lock()

    def __call__(self, sample: Any) -> None:
        now = time.perf_counter()
        # A subscriber that does work per alert (validating, logging, planning) is slower than
        # the publisher: that is when congestion control decides what is lost.
        while time.perf_counter() - now < self.work_s:
            pass
        with self.lock:
            if self.n == 0:
                self.first = now
            self.n += 1
            self.last = now


def _pair() -> tuple[Any, Any, str]:
    endpoint = logs.free_tcp_endpoint()
    sub = logs.open_session(logs.ZenohOptions(site=SITE, listen=(endpoint,)))
    pub = logs.open_session(logs.ZenohOptions(site=SITE, connect=(endpoint,)))
    time.sleep(0.5)
    return pub, sub, endpoint


def bench_burst_raw(count: int, work_s: float = 0.0) -> dict[str, Any]:
    """The same alert payloads put back to back with congestion control DROP and BLOCK, to a
    subscriber that spends ``work_s`` on each."""
    out: dict[str, Any] = {}
    payload = json.dumps(
        {
            "version": 1,
            "x": 1,
            "y": 2,
            "seq": 0,
            "stamp_ns": 0,
            "sim_s": 0.0,
            "temperature_c": 325.0,
            "threshold_c": 57.0,
            "rise_c_per_min": 200.0,
            "rule": "threshold",
            "relay": {"via": "cluster_head", "cluster_head": 3, "quadrant": 3, "actor": 1},
        }
    ).encode()
    for name, cc in (
        ("drop", zenoh.CongestionControl.DROP),
        ("block", zenoh.CongestionControl.BLOCK),
    ):
        pub, sub, _ = _pair()
        counter = _Counter(work_s)
        try:
            subscriber = sub.declare_subscriber(logs.key(SITE, "wsan/alerts/**"), counter)
            time.sleep(0.3)
            t0 = time.perf_counter()
            for i in range(count):
                pub.put(
                    logs.key(SITE, f"wsan/alerts/{i % 1000}/{i // 1000}"),
                    payload,
                    congestion_control=cc,
                )
            t_sent = time.perf_counter()
            deadline = time.monotonic() + 20.0
            while counter.n < count and time.monotonic() < deadline:
                time.sleep(0.05)
            time.sleep(0.5)
            out[name] = {
                "sent": count,
                "received": counter.n,
                "lost_pct": 100.0 * (count - counter.n) / count,
                "put_per_s": count / (t_sent - t0),
                "received_per_s": counter.n / max(1e-9, counter.last - t0),
            }
            subscriber.undeclare()
        finally:
            pub.close()
            sub.close()
    return out


def bench_network_burst(n: int) -> dict[str, Any]:
    """The simulator itself: n x n nodes alerting in one step, carried to a subscriber."""
    endpoint = logs.free_tcp_endpoint()
    counter = _Counter()
    with logs.open_session(logs.ZenohOptions(site=SITE, listen=(endpoint,))) as client:
        sub = client.declare_subscriber(logs.key(SITE, "wsan/alerts/**"), counter)
        config = SimConfig(
            fire=FireParams(step_s=10.0, burn_time_s=1e6),
            sensors=SensorParams(repeat_s=1e9, max_node_tokens=0),
            ignitions=tuple(Ignition(cell=(x, y)) for x in range(n) for y in range(n)),
            duration_s=10.0,
        )
        with SimProcess(
            _open_terrain(n),
            config=config,
            options=logs.ZenohOptions(site=SITE, connect=(endpoint,)),
            clock=logs.SimClock(speedup=1000.0),
        ) as sim:
            time.sleep(0.5)
            t0 = time.perf_counter()
            summary = sim.run()
            t_done = time.perf_counter()
        deadline = time.monotonic() + 30.0
        while counter.n < summary.alerts_sent and time.monotonic() < deadline:
            time.sleep(0.05)
        sub.undeclare()
    return {
        "nodes": n * n,
        "sent": summary.alerts_sent,
        "received": counter.n,
        "alerts_per_s": counter.n / max(1e-9, counter.last - counter.first),
        "run_s": t_done - t0,
    }


def bench_delay(trials: int, step_s: float) -> dict[str, Any]:
    """Ignite a cell over sim/cmd/ignite and time the first alert from it (speed-up 1)."""
    n = 40
    # Isolated fuel cells on rock, so every ignition is its own fire.
    occupied = np.ones((n, n), dtype=bool)
    cells = [(4 + 8 * (k % 4), 4 + 8 * (k // 4)) for k in range(trials)]
    for x, y in cells:
        occupied[y, x] = False
    terrain = Terrain.from_grid(Grid.from_occupancy(occupied))
    endpoint = logs.free_tcp_endpoint()
    first: dict[tuple[int, int], tuple[float, dict[str, Any]]] = {}
    lock = threading.Lock()

    def on_alert(sample: Any) -> None:
        now = time.time_ns()
        obj = json.loads(sample.payload.to_bytes())
        with lock:
            first.setdefault((obj["x"], obj["y"]), (now, obj))

    clock = logs.SimClock(speedup=1.0)
    config = SimConfig(fire=FireParams(step_s=step_s, burn_time_s=1e6))
    wall_delays, sim_delays, transport_ms = [], [], []
    rng = np.random.default_rng(5)
    with logs.open_session(logs.ZenohOptions(site=SITE, listen=(endpoint,))) as client:
        sub = client.declare_subscriber(logs.key(SITE, "wsan/alerts/**"), on_alert)
        sim = SimProcess(
            terrain,
            config=config,
            options=logs.ZenohOptions(site=SITE, connect=(endpoint,)),
            clock=clock,
        )
        stop = threading.Event()
        thread = threading.Thread(target=sim.run, args=(stop,))
        try:
            time.sleep(0.5)
            thread.start()
            for cell in cells:
                time.sleep(float(rng.uniform(0.0, step_s)))
                t_ign = time.time_ns()
                sim_ign = clock.sim_s(t_ign)
                body = json.dumps({"version": 1, "cells": [list(cell)]}).encode()
                list(client.get(logs.key(SITE, "sim/cmd/ignite"), payload=body, timeout=5.0))
                deadline = time.monotonic() + 5 * step_s
                while cell not in first and time.monotonic() < deadline:
                    time.sleep(0.001)
                got_ns, alert = first[cell]
                wall_delays.append((got_ns - t_ign) / 1e9)
                sim_delays.append(alert["sim_s"] - sim_ign)
                transport_ms.append((got_ns - alert["stamp_ns"]) / 1e6)
        finally:
            stop.set()
            thread.join(30.0)
            sim.close()
            sub.undeclare()
    return {
        "trials": trials,
        "step_s": step_s,
        "wall_s_median": statistics.median(wall_delays),
        "wall_s_max": max(wall_delays),
        "sim_s_median": statistics.median(sim_delays),
        "transport_ms_median": statistics.median(transport_ms),
        "transport_ms_max": max(transport_ms),
    }


def _cpu() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller runs, for a smoke test")
    args = parser.parse_args()
    steps, burst, raw, trials = (30, 30, 5000, 4) if args.quick else (150, 100, 20000, 12)
    step = bench_step(1000, steps)
    raw_burst = bench_burst_raw(raw)
    slow_burst = bench_burst_raw(raw, work_s=100e-6)
    net = bench_network_burst(burst)
    delay = bench_delay(trials, 1.0)
    print("## Fire spread and the sensor network\n")
    print(f"Machine: {os.cpu_count()} cores (`nproc`), {_cpu()}, shared with other jobs.")
    print("Command: `PYTHONPATH=$PWD .venv/bin/python benchmarks/world.py`.\n")
    print(
        f"**World step, 1000 x 1000** ({step['cells']:,} cells and nodes, wind 5 m/s, a "
        f"200-cell line of fire, {step['steps']} steps; front up to {step['front_max']:,} "
        f"burning cells, {step['burnt']:,} burnt at the end):\n"
    )
    print("| part | median ms | max ms |\n|---|---|---|")
    print(f"| fire (Alexandridis CA) | {step['fire_ms_median']:.2f} | {step['fire_ms_max']:.2f} |")
    print(f"| every node senses | {step['sense_ms_median']:.2f} | {step['sense_ms_max']:.2f} |")
    print(
        f"| step total (p95 {step['total_ms_p95']:.1f}) | {step['total_ms_median']:.2f} | "
        f"{step['total_ms_max']:.2f} |\n"
    )
    print(f"**Alert burst, {raw:,} puts back to back** (one alert payload, loopback TCP):\n")
    print(
        "| subscriber | congestion control | received | lost | puts/s | received/s |\n"
        "|---|---|---|---|---|---|"
    )
    for who, result in (("fast", raw_burst), ("100 us per alert", slow_burst)):
        for name in ("drop", "block"):
            r = result[name]
            print(
                f"| {who} | {name.upper()} | {r['received']:,}/{r['sent']:,} | "
                f"{r['lost_pct']:.1f} % | {r['put_per_s']:,.0f} | {r['received_per_s']:,.0f} |"
            )
    print(
        f"\n**The simulator's burst**: {net['nodes']:,} nodes alerting in one step, "
        f"{net['received']:,}/{net['sent']:,} alerts received, "
        f"{net['alerts_per_s']:,.0f} alerts/s end to end (build, encode, BLOCK put, receive).\n"
    )
    print(
        f"**Ignition to alert** ({delay['trials']} ignitions over `sim/cmd/ignite` at random "
        f"moments, speed-up 1, fire step {delay['step_s']:g} s): median "
        f"{delay['wall_s_median'] * 1e3:.0f} ms wall (max {delay['wall_s_max'] * 1e3:.0f} ms), "
        f"of which waiting for the next sensing step is the bulk (median "
        f"{delay['sim_s_median']:.2f} sim s from ignition to the reading); Zenoh transport "
        f"from sensing to the subscriber median {delay['transport_ms_median']:.2f} ms "
        f"(max {delay['transport_ms_max']:.2f} ms)."
    )


if __name__ == "__main__":
    main()
