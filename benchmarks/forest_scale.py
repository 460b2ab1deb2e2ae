"""Forest scale: a 1000 x 1000 forest of 10 m cells, 8 vehicles, 20 ignitions, at 10x.

The drill's parts (``fireline sim`` with its million sensor nodes in bulk, one ``fireline sitl``
per vehicle, ``fireline record``) run as their own processes, joined through a Zenoh router on
loopback; ground control runs in this process (``benchmarks/_drill_lab.py``) so that its own
decision timings can be read. Measured:

- real-time factor: the drill clock runs at ``--speedup``; how far the world's published time
  falls behind it (a simulator that cannot keep up lags more and more);
- decision latency: ground control's Zenoh callback receiving the alert to the chosen
  vehicle's mission upload starting (``GroundControl.timings``), median / p99 / max;
- alert to mission accepted (the vehicle's MISSION_ACK), against the pacing floor of an
  ArduPilot rover (its items x 21 ms, the figure the issue gives);
- memory: the peak over the drill of the summed RSS of every process (the parts, and this
  process with the router and ground control), sampled every second from /proc.

Run (about 3-5 minutes wall at the defaults)::

    PYTHONPATH=$PWD .venv/bin/python benchmarks/forest_scale.py [--quick] [--write]

or ``fireline bench --only forest_scale``.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import statistics
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

# Run as a script, benchmarks/ is first on the path, and its planners.py would shadow the
# planners package: the repository root takes its place.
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

HEADING = "Forest scale"
ARDUPILOT_S_PER_ITEM = 0.021


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--size", type=int, default=1000, help="map cells a side (default 1000)")
    p.add_argument("--vehicles", type=int, default=8)
    p.add_argument("--ignitions", type=int, default=20)
    p.add_argument("--speedup", type=float, default=10.0)
    p.add_argument("--every", type=float, default=30.0, help="drill seconds between ignitions")
    p.add_argument("--horizon", type=float, default=1200.0, help="drill seconds after ready")
    p.add_argument("--seed", type=int, default=12)
    p.add_argument("--quick", action="store_true", help="200 x 200, 4 vehicles, 5 fires")
    p.add_argument("--json", type=Path, help="write the raw numbers here")
    p.add_argument(
        "--write",
        type=Path,
        nargs="?",
        const=sections.REPO / "BENCHMARKS.md",
        help="replace the '## Forest scale' section of BENCHMARKS.md (default: the repo's)",
    )


def drill_for(args: argparse.Namespace) -> Any:
    size, nveh, nign, horizon = args.size, args.vehicles, args.ignitions, args.horizon
    if args.quick:
        size, nveh, nign, horizon = 200, 4, 5, 300.0
    rng = np.random.default_rng(args.seed)
    # Vehicles at bases spread over the forest (a 10 km forest is not served from one corner);
    # fires anywhere, each at least 20 cells from any base.
    side = int(np.ceil(np.sqrt(nveh)))
    step = size / side
    vehicles = tuple(
        (int(step * (i % side + 0.5)), int(step * (i // side + 0.5))) for i in range(nveh)
    )
    fires: list[tuple[tuple[int, int], float]] = []
    while len(fires) < nign:
        c = (int(rng.integers(5, size - 5)), int(rng.integers(5, size - 5)))
        if min(np.hypot(c[0] - v[0], c[1] - v[1]) for v in vehicles) >= 20:
            fires.append((c, 5.0 + args.every * len(fires)))
    return lab.LabDrill(
        width=size,
        height=size,
        map_seed=args.seed,
        vehicles=vehicles,
        ignitions=tuple(fires),
        speedup=args.speedup,
        horizon_s=horizon,
        fire_step_s=10.0,
        burn_time_s=60.0,
    )


def pct(values: list[float], q: float) -> float:
    return float(np.percentile(np.asarray(values), q)) if values else float("nan")


def main(args: argparse.Namespace) -> int:
    drill = drill_for(args)
    with tempfile.TemporaryDirectory(prefix="fireline-forest-") as tmp:
        result = lab.run_lab(
            drill, Path(tmp), progress=lambda m: print(m, file=sys.stderr, flush=True)
        )
    if result.outcome.startswith("failed"):
        print(f"forest_scale: {result.outcome}", file=sys.stderr)
        return 1
    dec = result.decision_ms
    acc = [a for a in result.accepted if a.get("alert_to_accepted_ms") is not None]
    ratios = [
        a["alert_to_accepted_ms"] / (a["items"] * ARDUPILOT_S_PER_ITEM * 1e3)
        for a in acc
        if a["items"]
    ]
    lag = result.world_lag_s
    raw = {
        "drill": {
            "size": drill.width,
            "vehicles": len(drill.vehicles),
            "ignitions": len(drill.ignitions),
            "speedup": drill.speedup,
            "horizon_s": drill.horizon_s,
        },
        "outcome": result.outcome,
        "drill_s": result.drill_s,
        "wall_s": result.wall_s,
        "decision_ms": dec,
        "accepted": result.accepted,
        "world_lag_s": lag,
        "peak_rss_mib": result.peak_rss_mib,
        "rss_by_part_mib": result.rss_by_part_mib,
        "ever_burning": result.ever_burning,
        "incidents": result.incidents,
        "alert_counts": result.alert_counts,
        "alert_backlog_max": result.alert_backlog_max,
    }
    if args.json:
        args.json.write_text(json.dumps(raw, indent=1) + "\n", encoding="utf-8")
    n = drill.width
    rows = [
        ("what", "how measured", "result", "target"),
        (
            "real time",
            f"drill clock at {drill.speedup:g}x; drill clock minus the world's time on each "
            "sim/world (published every 0.5 s wall)",
            f"lag median {pct(lag, 50):.1f} s, max {max(lag, default=float('nan')):.1f} s "
            f"drill time over {result.drill_s:.0f} s ({result.wall_s:.0f} s wall incl. start)",
            f"{drill.speedup:g}x kept: lag bounded",
        ),
        (
            "decision latency",
            "ground control's alert callback to mission upload start (GroundControl.timings), "
            f"{len(dec)} dispatches",
            f"median {pct(dec, 50):.0f} ms, p99 {pct(dec, 99):.0f} ms, max "
            f"{max(dec, default=float('nan')):.0f} ms",
            "p99 < 50 ms",
        ),
        (
            "alert to mission accepted",
            "alert callback to the rover's MISSION_ACK (incident accepted_ns); ratio to the "
            f"items x 21 ms an ArduPilot rover paces, {len(acc)} missions",
            f"median {pct([a['alert_to_accepted_ms'] for a in acc], 50):.0f} ms "
            f"(median {statistics.median([a['items'] for a in acc]) if acc else 0:.0f} items); "
            f"ratio median {pct(ratios, 50):.2f}, max {max(ratios, default=float('nan')):.2f}",
            "ratio < 1.2",
        ),
        (
            "memory",
            "peak over the drill of the summed VmRSS of every process, sampled each second",
            f"{result.peak_rss_mib / 1024:.2f} GiB",
            "< 4 GiB",
        ),
    ]
    alerts = sum(result.alert_counts.values())
    rows.append(
        (
            "alert intake",
            "ground control's AlertIntake.counts (every alert it read, by outcome) and the "
            "deepest its queue got (sampled every 50 ms)",
            f"{alerts:,} alerts ({alerts / max(result.wall_s, 1e-9):,.0f}/s wall); "
            + ", ".join(f"{k} {v:,}" for k, v in sorted(result.alert_counts.items()))
            + f"; queue up to {result.alert_backlog_max:,}",
            "-",
        )
    )
    parts = ", ".join(f"{k} {v:.0f}" for k, v in sorted(result.rss_by_part_mib.items()))
    body = "\n".join(
        [
            f"A {n} x {n} forest of {drill.cell_size_m:g} m cells ({n * n:,} sensor nodes "
            f"simulated in bulk by `fireline sim`), {len(drill.vehicles)} vehicles (one "
            f"`fireline sitl` each, at bases spread over the forest), "
            f"{len(drill.ignitions)} ignitions {args.every:g} s apart over `sim/cmd/ignite`, "
            f"wind {drill.wind_m_s:g} m/s, fire step {drill.fire_step_s:g} s, drill horizon "
            f"{drill.horizon_s:g} s at {drill.speedup:g}x; every part its own process joined "
            "through one Zenoh router on loopback (clients), ground control in the benchmark's "
            f"process (to read its timings). Outcome: {result.outcome}; "
            f"{result.ever_burning:,} cells burnt, {result.burning_at_end:,} burning at the end, "
            f"{sum(i['state'] == 'out' for i in result.incidents)}/{len(result.incidents)} "
            "incidents out.",
            "",
            "| " + " | ".join(rows[0]) + " |",
            "|---|---|---|---|",
            *("| " + " | ".join(r) + " |" for r in rows[1:]),
            "",
            f"Memory at the peak, MiB by process: {parts}.",
            "",
            sections.machine(),
            "",
            "Reproduce: `PYTHONPATH=$PWD .venv/bin/python benchmarks/forest_scale.py --write` "
            "(or `fireline bench --only forest_scale`).",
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
