"""``fireline gcs``: the ground-control process."""

from __future__ import annotations

import argparse
import asyncio
import logging
import signal
import sys
from typing import Any

from gcs.cli._args import EXIT_BAD_INPUT, EXIT_OK, fail, floats


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    from logs import add_zenoh_arguments

    p = sub.add_parser(
        "gcs",
        help="run ground control: alerts in, missions out",
        description="Run ground control: take fire alerts over Zenoh, send the nearest vehicle "
        "(by planned path), watch it to the fire and back. Operator commands reach it over "
        "Zenoh (fireline status, dispatch, recall...).",
        epilog="example: fireline gcs --site drill --map forest.map --origin=-35.363,149.165 "
        "--cell-size 10 --vehicle tcp:127.0.0.1:5760 --vehicle tcp:127.0.0.1:5770 "
        "--listen tcp/127.0.0.1:7447",
    )
    p.add_argument("--map", required=True, help="a Moving AI .map, ASCII .txt or .npy file")
    p.add_argument(
        "--vehicle",
        action="append",
        required=True,
        metavar="CONN",
        help="MAVLink connection of a vehicle, e.g. tcp:127.0.0.1:5760 (repeatable)",
    )
    p.add_argument("--planner", default="auto", help="planner name (see 'fireline planners')")
    p.add_argument(
        "--origin",
        type=floats(2, "LAT,LON in degrees"),
        metavar="LAT,LON",
        default=(0.0, 0.0),
        help="latitude,longitude of the map's south-west corner (default 0,0); write "
        "--origin=-35.36,149.16 when the latitude is negative",
    )
    p.add_argument("--cell-size", type=float, default=1.0, metavar="M", help="cell size, m")
    p.add_argument("--rotation", type=float, default=0.0, metavar="DEG",
                   help="grid x axis, degrees anticlockwise from east")  # fmt: skip
    p.add_argument("--state", metavar="FILE", help="durable state file (restart recovery)")
    p.add_argument("--extinguish-s", type=float, default=30.0, metavar="S",
                   help="time a vehicle pumps at a fire (default 30)")  # fmt: skip
    p.add_argument(
        "--check-s",
        type=float,
        default=25.0,
        metavar="S",
        help="after pumping, a fire is out when its cells report nothing this long",
    )
    p.add_argument("--cells-per-vehicle", type=int, default=20, metavar="N",
                   help="a fire takes a vehicle per N burning cells (default 20)")  # fmt: skip
    p.add_argument("--join-cells", type=int, default=1, metavar="N",
                   help="an alert within N cells of a live incident joins it (default 1: the "
                   "eight neighbours; the drill passes its sensors' heat radius)")  # fmt: skip
    p.add_argument("--alert-reach-cells", type=float, metavar="R",
                   help="a node alerts to a burning cell within R cells of it: a fire's size "
                   "is its alert area eroded by R (default: the bundled sensors' reach, "
                   "gcs._incidents.ALERT_REACH_CELLS; 0: every alerting cell burns)")  # fmt: skip
    p.add_argument("--max-alert-age", type=float, default=300.0, metavar="S",
                   help="refuse alerts sensed longer ago than this (default 300)")  # fmt: skip
    p.add_argument("--signing-key", metavar="FILE",
                   help="MAVLink 2 signing key file (fireline keygen): sign commands, "
                   "refuse unsigned telemetry")  # fmt: skip
    p.add_argument("--alert-keys", metavar="FILE",
                   help="JSON of sensor-node keys: refuse alerts not signed by one")  # fmt: skip
    p.add_argument("--log-level", default="INFO", choices=("DEBUG", "INFO", "WARNING", "ERROR"))
    add_zenoh_arguments(p)
    p.set_defaults(run=run_gcs)


def run_gcs(args: argparse.Namespace) -> int:
    from gcs._app import SWITCH_INTERVAL_S, GcsConfig, GroundControl, run_ground_control
    from gcs._errors import GcsError
    from gcs._incidents import ALERT_REACH_CELLS
    from logs import DEFAULT_ENDPOINT, LogError, options_from_args
    from planners import PLANNERS, Georef, Grid, PlanningError

    if args.planner not in PLANNERS:
        return fail(f"unknown planner {args.planner!r}; known planners: {', '.join(PLANNERS)}")
    try:
        georef = Georef(
            origin_lat_deg=args.origin[0],
            origin_lon_deg=args.origin[1],
            cell_size_m=args.cell_size,
            rotation_deg=args.rotation,
        )
        grid = Grid.from_file(args.map, georef=georef)
        zenoh = options_from_args(args)
        config = GcsConfig(
            grid=grid,
            connections=tuple(args.vehicle),
            zenoh=zenoh,
            planner=args.planner,
            state_file=args.state,
            extinguish_s=args.extinguish_s,
            check_s=args.check_s,
            max_alert_age_s=args.max_alert_age,
            cells_per_vehicle=args.cells_per_vehicle,
            join_cells=args.join_cells,
            alert_reach_cells=(
                ALERT_REACH_CELLS if args.alert_reach_cells is None else args.alert_reach_cells
            ),
        )
    except (ValueError, OSError, PlanningError) as exc:
        return fail(str(exc))
    verify = None
    if args.alert_keys:
        from gcs._signing import NodeKeys

        try:
            verify = NodeKeys.from_file(args.alert_keys)
        except (OSError, ValueError) as exc:
            return fail(str(exc))
    try:
        factory, created = _link_factory(args)
    except LogError as exc:  # the signing key file
        return fail(str(exc))
    except (ImportError, OSError, ValueError) as exc:
        return fail(f"cannot open vehicle links: {exc}")
    logging.basicConfig(
        level=args.log_level, format="%(asctime)s %(name)s %(levelname)s %(message)s"
    )

    def started(gcs: GroundControl) -> None:
        where = ", ".join(zenoh.listen) or "an automatic loopback port"
        print(f"ground control: site {zenoh.site}, listening on {where}, "
              f"{len(gcs.vehicles)} vehicle(s)", flush=True)  # fmt: skip
        if not zenoh.listen and not zenoh.connect:
            print(f"fireline gcs: nothing can reach this ground control: give --listen "
                  f"{DEFAULT_ENDPOINT} or --connect ENDPOINT", file=sys.stderr)  # fmt: skip

    async def main() -> None:
        task = asyncio.current_task()
        assert task is not None
        loop = asyncio.get_running_loop()
        # SIGTERM (a drill stopping its parts) ends the process as cleanly as Ctrl-C.
        loop.add_signal_handler(signal.SIGTERM, task.cancel)
        await run_ground_control(config, factory, verify=verify, started=started, created=created)

    sys.setswitchinterval(SWITCH_INTERVAL_S)  # this process is ground control's alone
    try:
        asyncio.run(main())
    except asyncio.CancelledError:
        return EXIT_OK
    except (GcsError, OSError) as exc:  # a vehicle link that cannot open, a port in use
        return fail(str(exc))
    except ExceptionGroup as group:
        for leaf in _leaves(group):
            print(f"fireline gcs: {leaf}", file=sys.stderr)
        return EXIT_BAD_INPUT
    return EXIT_OK


def _leaves(group: BaseExceptionGroup[Any]) -> list[BaseException]:
    out: list[BaseException] = []
    for exc in group.exceptions:
        out.extend(_leaves(exc) if isinstance(exc, BaseExceptionGroup) else [exc])
    return out


def _link_factory(args: argparse.Namespace) -> tuple[Any, Any]:
    """The MAVLink link (``gcs.link``), with every frame mirrored on ``gcs/mavlink/...``."""
    import importlib

    # Imported by name: the link is another part of the build (gcs.link), plugged in here.
    link: Any = importlib.import_module("gcs.link")

    from logs import read_key_file

    key = read_key_file(args.signing_key) if args.signing_key else None
    # The mirror needs ground control's session, which exists once ground control is created
    # (before any vehicle link opens); the session's close undeclares its publishers.
    mirror: list[Any] = []

    def on_frame(direction: str, sysid: int, frame: bytes) -> None:
        if mirror:
            mirror[0](direction, sysid, frame)

    def factory(connection: str) -> Any:
        return link.connect(connection, signing_key=key, on_frame=on_frame)

    def created(gcs: Any) -> None:
        mirror.append(link.ZenohMirror(gcs.session, site=gcs.site))

    return factory, created
