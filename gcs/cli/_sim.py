"""``fireline sim``: the burning forest and its sensor network, on Zenoh."""

from __future__ import annotations

import argparse
import math
import signal
import threading
from pathlib import Path
from typing import Any

from gcs.cli._args import EXIT_OK, fail, floats

# The counts table printed at the end is cut to this many rows (evenly spaced).
MAX_TABLE_ROWS = 12

# The model's numbers: flag, default, metavar, help (defaults and sources in docs/world.md).
_NUMBERS = (
    ("--cell-size", 1.0, "M", "cell side in metres"),
    ("--step", 10.0, "S", "sim seconds per fire step"),
    ("--burn-time", 30.0, "S", "how long a cell burns, sim seconds"),
    ("--threshold", 57.0, "C", "fixed-threshold alert, deg C"),
    ("--rise", 8.3, "C/MIN", "rate-of-rise alert, deg C per minute"),
    ("--repeat", 10.0, "S", "alert repeat until acknowledged, sim seconds"),
    ("--readings", 0.0, "S", "readings period, sim seconds (0: off)"),
    ("--failure-rate", 0.0, "PER_H", "random node failures per node-hour"),
    ("--battery", 2.0, "J", "node battery, joules"),
    ("--pump-reach", 3.0, "M", "a pump's reach, metres"),
    ("--extinguish-time", 20.0, "S", "pumping it takes to put a cell out, sim seconds"),
    ("--world-period", 0.5, "S", "sim/world every S wall seconds"),
)


def ignition(text: str) -> tuple[int, int, float]:
    """``X,Y`` or ``X,Y@T`` (T in sim seconds) -> (x, y, t)."""
    where, _, when = text.partition("@")
    parts = where.split(",")
    try:
        x, y = int(parts[0]), int(parts[1])
        t = float(when) if when else 0.0
    except (ValueError, IndexError):
        raise argparse.ArgumentTypeError(f"expected X,Y or X,Y@SECONDS, got {text!r}") from None
    if len(parts) != 2 or not (math.isfinite(t) and t >= 0):
        raise argparse.ArgumentTypeError(f"expected X,Y or X,Y@SECONDS, got {text!r}")
    return (x, y, t)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    import logs

    p = sub.add_parser(
        "sim",
        help="run the simulated forest fire and its sensor network",
        description="Run the world (Alexandridis et al. 2008 fire spread) and the wireless "
        "sensor network that reports it over Zenoh; drill commands arrive on sim/cmd/*.",
        epilog="example: fireline sim --map forest.map --wind 5,270 --ignite 20,30@0 "
        "--speedup 20 --duration 600 --plot out/",
    )
    p.add_argument("--map", required=True, help="a Moving AI .map, ASCII .txt or .npy file")
    p.add_argument(
        "--wind",
        type=floats(2, "SPEED,DIR (m/s, compass degrees it blows from)"),
        default=(0.0, 0.0),
        metavar="SPEED,DIR",
        help="wind speed in m/s and the direction it blows from (grid north 0, east 90)",
    )
    p.add_argument(
        "--ignite",
        type=ignition,
        action="extend",
        nargs="+",
        default=[],
        metavar="X,Y@T",
        help="light cell X,Y at sim second T (several, or repeat the flag; @T defaults to 0)",
    )
    p.add_argument("--speedup", type=float, default=1.0, help="sim seconds per wall second")
    p.add_argument(
        "--epoch-ns", type=int, default=None, help="UTC ns at sim time zero (default: now)"
    )
    p.add_argument("--duration", type=float, default=None, metavar="S", help="sim seconds to run")
    p.add_argument("--plot", metavar="DIR", help="write PNGs of the fire's growth here")
    p.add_argument("--seed", type=int, default=0, help="seed of the fire and the sensors")
    p.add_argument("--relay", choices=("cluster_head", "corner", "direct"), default="cluster_head")
    for flag, default, metavar, help_ in _NUMBERS:
        p.add_argument(flag, type=float, default=default, metavar=metavar, help=help_)
    p.add_argument(
        "--alert-keys",
        metavar="FILE",
        help="JSON of sensor-node keys (the file given to fireline gcs --alert-keys): "
        "each node signs its alerts with its own key, or the file's shared key",
    )
    logs.add_zenoh_arguments(p)
    p.set_defaults(run=run_sim)


def run_sim(args: argparse.Namespace) -> int:
    import logs
    from planners import Georef, PlanningError
    from sitl_bridge import (
        FireParams,
        Ignition,
        PumpParams,
        SensorParams,
        SimConfig,
        SimProcess,
        Wind,
        read_terrain,
    )

    try:
        terrain = read_terrain(args.map, georef=Georef(cell_size_m=args.cell_size))
        config = SimConfig(
            seed=args.seed,
            fire=FireParams(step_s=args.step, burn_time_s=args.burn_time),
            sensors=SensorParams(
                relay=args.relay,
                threshold_c=args.threshold,
                rise_c_per_min=args.rise,
                repeat_s=args.repeat,
                failure_rate_per_h=args.failure_rate,
                battery_j=args.battery,
            ),
            pump=PumpParams(reach_m=args.pump_reach, extinguish_time_s=args.extinguish_time),
            wind=Wind(speed_m_s=args.wind[0], from_deg=args.wind[1] % 360.0),
            ignitions=tuple(Ignition(cell=(x, y), at_s=t) for x, y, t in args.ignite),
            duration_s=args.duration,
            world_period_s=args.world_period,
            readings_period_s=args.readings,
            snapshot_every_s=_snapshot_every(args) if args.plot else None,
        )
        clock = (
            logs.SimClock(speedup=args.speedup)
            if args.epoch_ns is None
            else logs.SimClock(epoch_ns=args.epoch_ns, speedup=args.speedup)
        )
        options = logs.options_from_args(args)
        signer = (
            logs.AlertSigner(logs.read_alert_keys(args.alert_keys)) if args.alert_keys else None
        )
    except (PlanningError, ValueError, FileNotFoundError, logs.LogError) as exc:
        return fail(str(exc))
    for x, y, _ in args.ignite:
        if not (0 <= x < terrain.width and 0 <= y < terrain.height):
            return fail(f"--ignite {x},{y} is outside the {terrain.width} x {terrain.height} map")
        if not terrain.has_fuel[y, x]:
            return fail(f"--ignite {x},{y} is a cell without fuel (rock, water or out of bounds)")

    stop = threading.Event()
    previous = {s: signal.signal(s, lambda *_: stop.set()) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        with SimProcess(
            terrain, config=config, options=options, clock=clock, sign_alert=signer
        ) as sim:
            print(
                f"fireline sim: {terrain.width} x {terrain.height} cells, "
                f"{sim.network.size} nodes, site {options.site!r}, speed-up {clock.speedup:g}",
                flush=True,
            )
            summary = sim.run(stop)
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    _print_summary(summary)
    if args.plot:
        written = plot_fire(terrain, summary, Path(args.plot))
        print(f"{len(written)} pictures written to {args.plot}")
    return EXIT_OK


def _snapshot_every(args: argparse.Namespace) -> float:
    # Eight pictures over a run of known length, else one every ten steps.
    step = float(args.step)
    if args.duration:
        return max(step, float(args.duration) / 8)
    return 10 * step


def _print_summary(summary: Any) -> None:
    history = summary.history
    if history:
        every = max(1, math.ceil(len(history) / MAX_TABLE_ROWS))
        rows = list(history[::every])
        if rows[-1] is not history[-1]:
            rows.append(history[-1])
        print(f"{'sim s':>9} {'burning':>9} {'burnt':>9} {'put out':>9}")
        for s in rows:
            print(f"{s.sim_s:9.0f} {s.burning:9d} {s.burnt:9d} {s.extinguished:9d}")
    print(
        f"alerts sent {summary.alerts_sent} (undeliverable {summary.alerts_undeliverable}), "
        f"readings {summary.readings_sent}, nodes alive {summary.nodes_alive}/"
        f"{summary.nodes_total}, bad payloads {summary.bad_payloads}; step "
        f"{summary.step_ms_mean:.2f} ms mean, {summary.step_ms_max:.2f} ms max; "
        f"lag {summary.max_lag_s:.1f} sim s"
    )


def plot_fire(terrain: Any, summary: Any, out: Path) -> list[Path]:
    """PNGs of the fire at each snapshot, the failed nodes (when any failed), and the burning
    and burnt counts over time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.colors import ListedColormap

    out.mkdir(parents=True, exist_ok=True)
    # No fuel grey, unburnt green, burning red, burnt black (the fire's states 0-3).
    cmap = ListedColormap(["#9e9e9e", "#2e7d32", "#e53935", "#212121"])
    written = []
    for sim_s, state in summary.snapshots:
        fig, ax = plt.subplots(figsize=(6, 6 * terrain.height / terrain.width + 0.5))
        ax.imshow(state, origin="lower", cmap=cmap, vmin=0, vmax=3, interpolation="nearest")
        burning, burnt = int((state == 2).sum()), int((state == 3).sum())
        ax.set_title(f"t = {sim_s:.0f} s: {burning} burning, {burnt} burnt")
        ax.set_xlabel("x (cells east)")
        ax.set_ylabel("y (cells north)")
        path = out / f"fire_{int(sim_s):07d}s.png"
        fig.tight_layout()
        fig.savefig(path, dpi=100)
        plt.close(fig)
        written.append(path)
    if not summary.node_alive.all():
        fig, ax = plt.subplots(figsize=(6, 6 * terrain.height / terrain.width + 0.5))
        holes = ListedColormap(["#d81b60", "#e0e0e0"])
        ax.imshow(summary.node_alive, origin="lower", cmap=holes, vmin=0, vmax=1)
        dead = int((~summary.node_alive).sum())
        ax.set_title(f"sensor coverage: {dead} failed nodes (magenta)")
        ax.set_xlabel("x (cells east)")
        ax.set_ylabel("y (cells north)")
        path = out / "nodes.png"
        fig.tight_layout()
        fig.savefig(path, dpi=100)
        plt.close(fig)
        written.append(path)
    if summary.history:
        t = np.array([s.sim_s for s in summary.history])
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.plot(t, [s.burning for s in summary.history], color="#e53935", label="burning")
        ax.plot(t, [s.burnt for s in summary.history], color="#212121", label="burnt")
        ax.plot(t, [s.extinguished for s in summary.history], color="#1e88e5", label="put out")
        ax.set_xlabel("sim time (s)")
        ax.set_ylabel("cells")
        ax.legend()
        fig.tight_layout()
        path = out / "counts.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        written.append(path)
    return written
