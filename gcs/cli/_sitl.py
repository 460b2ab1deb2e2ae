"""``fireline sitl``: one simulated rover that speaks MAVLink like ArduPilot Rover SITL."""

from __future__ import annotations

import argparse
import sys
import time
from typing import TYPE_CHECKING

from gcs.cli._args import EXIT_BAD_INPUT, fail, floats

if TYPE_CHECKING:
    from sitl_bridge import TraceEvent


def _udp(text: str) -> tuple[str, int]:
    if not text.startswith("udp:"):
        raise argparse.ArgumentTypeError(f"expected udp:127.0.0.1:PORT, got {text!r}")
    host, _, port = text[4:].rpartition(":")
    if host != "127.0.0.1" or not port.isdigit() or not 0 < int(port) < 65536:
        raise argparse.ArgumentTypeError(f"expected udp:127.0.0.1:PORT, got {text!r}")
    return (host, int(port))


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    from logs import add_zenoh_arguments

    p = sub.add_parser(
        "sitl",
        help="run a simulated rover (MAVLink on TCP 5760+10N, like ArduPilot SITL)",
        description=(
            "Run one simulated UGV. Instance N listens on tcp:127.0.0.1:5760+10N as system N+1, "
            "reads the world from the map and sim/world, and publishes sim/vehicles/<sysid>."
        ),
        epilog=(
            "example: fireline sitl -I 0 --map forest.map --origin=-35.3632,149.1652 "
            "--cell-size 10 --speedup 10 --out udp:127.0.0.1:14550"
        ),
    )
    p.add_argument("-I", "--instance", type=int, default=0, help="instance N (default 0)")
    p.add_argument(
        "--home",
        type=floats(4, "LAT,LON,ALT,HDG"),
        metavar="LAT,LON,ALT,HDG",
        help="start position and heading (default: SITL's CMAC, or the map's first free cell)",
    )
    p.add_argument("--speedup", type=float, default=1.0, help="simulation speed-up (default 1)")
    p.add_argument(
        "--epoch-ns", type=int, help="UTC ns at simulation time zero, shared by a drill (now)"
    )
    p.add_argument("--map", help="the world's map file (.map, .txt, .npy)")
    p.add_argument(
        "--origin",
        type=floats(2, "LAT,LON"),
        metavar="LAT,LON",
        help="latitude,longitude of the map's south-west corner (required with --map; "
        "write --origin=-35.36,149.16 when the latitude is negative)",
    )
    p.add_argument("--cell-size", type=float, default=10.0, help="map cell size in metres")
    p.add_argument(
        "--out", type=_udp, metavar="udp:127.0.0.1:PORT", help="also send to this UDP address"
    )
    p.add_argument(
        "--arming-delay",
        type=float,
        default=3.0,
        metavar="S",
        help="simulated seconds until the position estimate is ready (default 3)",
    )
    p.add_argument(
        "--request-int", action="store_true", help="request items with MISSION_REQUEST_INT"
    )
    p.add_argument("--steering", choices=("skid", "ackermann"), default="skid")
    p.add_argument("--port", type=int, help="TCP port instead of 5760+10N (0: any free port)")
    p.add_argument("--drop", type=float, default=0.0, metavar="P", help="drop probability")
    p.add_argument("--latency-ms", type=float, default=0.0, metavar="L", help="added latency")
    p.add_argument("--duplicate", type=float, default=0.0, metavar="P")
    p.add_argument("--reorder", type=float, default=0.0, metavar="P")
    p.add_argument("--impair-seed", type=int, default=0, metavar="N")
    p.add_argument(
        "--signing-key",
        metavar="FILE",
        help="MAVLink 2 signing key file (fireline keygen): sign telemetry, ignore unsigned, "
        "badly signed and replayed commands and missions",
    )
    p.add_argument(
        "--loop-hz",
        type=float,
        metavar="N",
        help="handle MAVLink only at N main-loop ticks per vehicle second, as ArduPilot's "
        "scheduler does (Rover: 50); default: at once",
    )
    p.add_argument(
        "--mission-trace",
        metavar="FILE",
        help="on exit, write when each MISSION_REQUEST was sent and each MISSION_ITEM read "
        "(JSON lines, time.monotonic_ns) to FILE",
    )
    p.add_argument("--no-zenoh", action="store_true", help="do not join Zenoh at all")
    p.add_argument(
        "--attach",
        metavar="tcp:127.0.0.1:PORT",
        help="do not simulate: bridge a running ArduPilot Rover SITL into the world "
        "(needs --origin; see docs/sitl.md)",
    )
    add_zenoh_arguments(p)
    p.set_defaults(run=run_sitl)


def run_sitl(args: argparse.Namespace) -> int:
    from logs import LogError, SimClock, options_from_args, read_key_file
    from planners import Georef, Grid, PlanningError
    from sitl_bridge import ACKERMANN, SKID_STEER, Impairment, RoverConfig, RoverError, RoverSim
    from sitl_bridge._rover_process import run_rover

    try:
        if args.attach:
            return _attach(args)
        grid = None
        home = args.home
        if args.map:
            if args.origin is None:
                return fail("--map needs --origin LAT,LON (the south-west corner)")
            georef = Georef(
                origin_lat_deg=args.origin[0],
                origin_lon_deg=args.origin[1],
                cell_size_m=args.cell_size,
            )
            grid = Grid.from_file(args.map, georef=georef)
            if home is None:
                from missions import cell_to_latlon

                free = next(
                    ((x, y) for y in range(grid.height) for x in range(grid.width)
                     if grid.is_free((x, y))),
                    None,
                )  # fmt: skip
                if free is None:
                    return fail(f"{args.map} has no free cell to start on")
                lat, lon = cell_to_latlon(georef, free)
                home = (lat, lon, 0.0, 0.0)
        impairment = Impairment(
            drop=args.drop,
            latency_s=args.latency_ms / 1000.0,
            duplicate=args.duplicate,
            reorder=args.reorder,
            seed=args.impair_seed,
        )
        extra = {}
        if home is not None:
            extra = {
                "home_lat_deg": home[0],
                "home_lon_deg": home[1],
                "home_alt_m": home[2],
                "home_heading_deg": home[3],
            }
        config = RoverConfig(
            instance=args.instance,
            grid=grid,
            profile=ACKERMANN if args.steering == "ackermann" else SKID_STEER,
            arming_delay_s=args.arming_delay,
            request_int=args.request_int,
            out_udp=args.out,
            impairment=impairment,
            port=args.port,
            signing_key=read_key_file(args.signing_key) if args.signing_key else None,
            loop_hz=args.loop_hz,
            trace_mission=args.mission_trace is not None,
            **extra,
        )
        clock = SimClock(
            epoch_ns=args.epoch_ns if args.epoch_ns is not None else time.time_ns(),
            speedup=args.speedup,
        )
        zenoh = None if args.no_zenoh else options_from_args(args)

        sims: list[RoverSim] = []

        def ready(sim: RoverSim) -> None:
            sims.append(sim)
            signed = ", signed" if config.signing_key is not None else ""
            print(
                f"fireline sitl: rover sysid {config.sysid} on tcp:127.0.0.1:{sim.port}{signed}",
                flush=True,
            )

        code = run_rover(config, clock, zenoh=zenoh, on_ready=ready)
        if args.mission_trace is not None and sims and sims[0].mission_trace is not None:
            _write_trace(args.mission_trace, sims[0].mission_trace)
        return code
    except (RoverError, PlanningError, LogError, ValueError, OSError) as exc:
        print(f"fireline sitl: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


def _write_trace(path: str, events: list[TraceEvent]) -> None:
    """One JSON object per line, in the order the rover saw them."""
    import dataclasses
    import json

    with open(path, "w", encoding="utf-8") as f:
        for event in events:
            f.write(json.dumps(dataclasses.asdict(event)) + "\n")


def _attach(args: argparse.Namespace) -> int:
    from logs import SimClock, options_from_args
    from planners import Georef, Grid
    from sitl_bridge._rover_process import run_attach

    if args.origin is None:
        return fail("--attach needs --origin LAT,LON (the map's south-west corner)")
    if args.no_zenoh:
        return fail("--attach feeds the world over Zenoh: drop --no-zenoh")
    georef = Georef(
        origin_lat_deg=args.origin[0], origin_lon_deg=args.origin[1], cell_size_m=args.cell_size
    )
    grid = Grid.from_file(args.map, georef=georef) if args.map else None
    clock = SimClock(
        epoch_ns=args.epoch_ns if args.epoch_ns is not None else time.time_ns(),
        speedup=args.speedup,
    )
    print(f"fireline sitl: bridging {args.attach} into the world", flush=True)
    return run_attach(
        args.attach, grid=grid, georef=georef, clock=clock, zenoh=options_from_args(args)
    )
