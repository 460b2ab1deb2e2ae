"""``fireline mission``: build, show and convert mission files.

``register(sub)`` adds the ``mission`` group; :func:`add_subcommands` adds this module's
subcommands to the group's subparsers. Another module extends the group the same way: give it
an ``add_subcommands(msub)`` and list it in :data:`EXTENSIONS`.
"""

from __future__ import annotations

import argparse
import math
from types import ModuleType
from typing import TYPE_CHECKING, Any

from gcs.cli._args import EXIT_BAD_INPUT, EXIT_NO_RESULT, EXIT_OK, cell, fail, floats

if TYPE_CHECKING:
    from missions import Mission
    from planners import Grid, Path

    SubParsers = argparse._SubParsersAction[argparse.ArgumentParser]

# Modules adding more ``fireline mission ...`` subcommands (each has add_subcommands(msub)).
EXTENSIONS: tuple[ModuleType, ...] = ()

# ArduPilot SITL's default location (CMAC, Canberra), so a built mission drives in Rover SITL
# as it is.
DEFAULT_ORIGIN = (-35.363261, 149.165230)


def register(sub: SubParsers) -> None:
    p = sub.add_parser(
        "mission",
        help="build, show and convert MAVLink mission files",
        description="Turn a planned path into a MAVLink mission, and read or convert "
        "mission files (QGC WPL 110 .waypoints/.txt, QGroundControl .plan).",
    )
    msub = p.add_subparsers(dest="mission_command", metavar="SUBCOMMAND")

    def no_subcommand(args: argparse.Namespace) -> int:
        p.print_help()
        return EXIT_BAD_INPUT

    p.set_defaults(run=no_subcommand)
    add_subcommands(msub)
    for module in EXTENSIONS:
        module.add_subcommands(msub)


def add_subcommands(msub: SubParsers) -> None:
    """Add ``build``, ``show`` and ``convert`` to the ``mission`` group."""
    b = msub.add_parser(
        "build",
        help="plan a path to a fire and write it as a mission",
        description="Plan from START to the FIRE cell, georeference the cells (the origin is "
        "the grid's south-west corner), simplify, and write the fire-response mission.",
        epilog="example: fireline mission build --map forest.map --start 2,3 --fire 40,31 "
        "--origin=-35.3632,149.1652 --cell-size 5 --out fire.plan --plot fire.png",
    )
    b.add_argument("--map", required=True, help="a Moving AI .map, ASCII .txt or .npy file")
    b.add_argument("--start", required=True, type=cell, metavar="X,Y", help="the vehicle's cell")
    b.add_argument("--fire", required=True, type=cell, metavar="X,Y", help="the burning cell")
    b.add_argument("--planner", default="astar", help="planner name (see 'fireline planners')")
    b.add_argument("--corner-cutting", action="store_true", help="allow diagonals past corners")
    b.add_argument("--connectivity", type=int, default=8, choices=(4, 8))
    b.add_argument("--seed", type=int, default=0, help="seed of the stochastic planners")
    b.add_argument(
        "--origin",
        type=floats(2, "LAT,LON"),
        default=DEFAULT_ORIGIN,
        metavar="LAT,LON",
        help="the grid's south-west corner; write --origin=-35.36,149.16 when the latitude "
        "is negative (default: ArduPilot SITL's home, %(default)s)",
    )
    b.add_argument("--origin-alt", type=float, default=0.0, metavar="M", help="its altitude AMSL")
    b.add_argument("--cell-size", type=float, default=1.0, metavar="M", help="cell size in metres")
    b.add_argument(
        "--rotation",
        type=float,
        default=0.0,
        metavar="DEG",
        help="the grid's x axis, degrees anticlockwise from east",
    )
    b.add_argument("--shortcut", action="store_true", help="shortcut the path by line of sight")
    b.add_argument(
        "--clearance",
        type=float,
        default=0.0,
        metavar="M",
        help="margin a shortcut keeps from obstacles, metres",
    )
    b.add_argument("--autopilot", choices=("ardupilot", "px4"), default="ardupilot")
    b.add_argument("--speed", type=float, default=2.0, metavar="M/S", help="ground speed")
    b.add_argument(
        "--acceptance",
        type=float,
        default=None,
        metavar="M",
        help="waypoint acceptance radius (default: half a cell)",
    )
    b.add_argument("--pump", choices=("relay", "servo"), default="relay")
    b.add_argument("--relay", type=int, default=0, metavar="N", help="relay number (from 0)")
    b.add_argument("--servo", type=int, default=9, metavar="N", help="servo output (from 1)")
    b.add_argument("--pwm-on", type=int, default=1900, metavar="US")
    b.add_argument("--pwm-off", type=int, default=1100, metavar="US")
    b.add_argument(
        "--extinguish",
        type=float,
        default=30.0,
        metavar="S",
        help="seconds at the fire with the pump on",
    )
    b.add_argument(
        "--pump-reach",
        type=float,
        default=0.0,
        metavar="M",
        help="how far from the fire cell the path may end",
    )
    b.add_argument(
        "--no-return-path", action="store_true", help="return by RTL alone, not along the path"
    )
    b.add_argument(
        "--fence",
        choices=("polygon", "circle"),
        default=None,
        help="add the grid outline and obstacles as a geofence",
    )
    b.add_argument("--rally", action="store_true", help="add the base as a rally point")
    b.add_argument("--out", metavar="FILE", help="FILE.waypoints, FILE.txt or FILE.plan")
    b.add_argument("--plot", metavar="FILE.png", help="write a picture of path and waypoints")
    b.set_defaults(run=run_build)

    s = msub.add_parser(
        "show",
        help="print a mission file's items, length and bounds",
        description="Print a mission file's items as a table, its route length and bounds.",
        epilog="example: fireline mission show fire.waypoints",
    )
    s.add_argument("file", help="a .waypoints/.txt (QGC WPL 110) or .plan file")
    s.set_defaults(run=run_show)

    c = msub.add_parser(
        "convert",
        help="convert between .waypoints and .plan",
        description="Read a mission file in either format and write it in the format OUT's "
        "suffix names.",
        epilog="example: fireline mission convert fire.plan fire.waypoints",
    )
    c.add_argument("input", metavar="IN")
    c.add_argument("output", metavar="OUT")
    c.add_argument(
        "--autopilot",
        choices=("ardupilot", "px4"),
        default="ardupilot",
        help="the firmwareType a .plan records",
    )
    c.set_defaults(run=run_convert)


def _fmt(value: float) -> str:
    if math.isnan(value):
        return "-"
    return f"{value:.7f}".rstrip("0").rstrip(".") if value != int(value) else f"{int(value)}"


def format_table(mission: Mission) -> str:
    """The mission as a table, numbered as ArduPilot numbers it (home is 0)."""
    from missions import Frame, command_name

    rows = [("seq", "command", "frame", "p1", "p2", "p3", "p4", "lat", "lon", "alt")]
    if mission.home is not None:
        h = mission.home
        rows.append(
            (
                "0",
                "HOME",
                "GLOBAL",
                "",
                "",
                "",
                "",
                f"{h.lat_deg:.7f}",
                f"{h.lon_deg:.7f}",
                _fmt(h.alt_m),
            )
        )
    for seq, item in enumerate(mission.items, start=1):
        frame = Frame(item.frame).name if item.frame in Frame._value2member_map_ else item.frame
        rows.append(
            (
                str(seq),
                command_name(item.command),
                str(frame),
                _fmt(item.param1),
                _fmt(item.param2),
                _fmt(item.param3),
                _fmt(item.param4),
                _fmt(item.lat_deg),
                _fmt(item.lon_deg),
                _fmt(item.alt_m),
            )
        )
    widths = [max(len(r[k]) for r in rows) for k in range(len(rows[0]))]
    return "\n".join(
        "  ".join(
            v.ljust(w) if k < 3 else v.rjust(w)
            for k, (v, w) in enumerate(zip(r, widths, strict=True))
        ).rstrip()
        for r in rows
    )


def describe(mission: Mission) -> str:
    """Item counts, route length, bounds, fence and rally."""
    from missions import mission_bounds, route_length_m

    lines = [f"{len(mission.items)} items" + ("" if mission.home else " (no home)")]
    lines.append(f"route length {route_length_m(mission):.1f} m")
    box = mission_bounds(mission)
    if box is not None:
        lines.append(
            f"bounds lat {box.south_deg:.7f} .. {box.north_deg:.7f}, "
            f"lon {box.west_deg:.7f} .. {box.east_deg:.7f}"
        )
    f = mission.fence
    if not f.empty:
        inc = sum(p.inclusion for p in f.polygons) + sum(c.inclusion for c in f.circles)
        exc = len(f.polygons) + len(f.circles) - inc
        lines.append(
            f"fence: {len(f.polygons)} polygons, {len(f.circles)} circles "
            f"({inc} inclusion, {exc} exclusion)"
        )
    if mission.rally:
        lines.append(f"rally: {len(mission.rally)} points")
    return "\n".join(lines)


def run_show(args: argparse.Namespace) -> int:
    from missions import MissionError, read_mission

    try:
        mission = read_mission(args.file)
    except MissionError as exc:
        return fail(str(exc))
    print(format_table(mission))
    print(describe(mission))
    return EXIT_OK


def run_convert(args: argparse.Namespace) -> int:
    from missions import MissionError, read_mission, write_mission

    try:
        mission = read_mission(args.input)
        written = write_mission(args.output, mission, autopilot=args.autopilot)
    except MissionError as exc:
        return fail(str(exc))
    for path in written:
        print(f"wrote {path}")
    return EXIT_OK


def run_build(args: argparse.Namespace) -> int:
    from missions import (
        MissionError,
        RelayPump,
        ServoPump,
        VehicleProfile,
        fire_response_mission,
        write_mission,
    )
    from planners import Georef, Grid, Moves, NoPathError, PlannerFailedError, PlanningError, plan

    try:
        georef = Georef(
            origin_lat_deg=args.origin[0],
            origin_lon_deg=args.origin[1],
            origin_alt_m=args.origin_alt,
            cell_size_m=args.cell_size,
            rotation_deg=args.rotation,
        )
    except ValueError as exc:
        return fail(str(exc))
    try:
        pump: Any = (
            RelayPump(relay=args.relay)
            if args.pump == "relay"
            else ServoPump(servo=args.servo, on_pwm_us=args.pwm_on, off_pwm_us=args.pwm_off)
        )
        profile = VehicleProfile(
            autopilot=args.autopilot,
            speed_m_s=args.speed,
            acceptance_radius_m=args.acceptance,
            pump=pump,
            extinguish_time_s=args.extinguish,
            pump_reach_m=args.pump_reach,
            return_along_path=not args.no_return_path,
        )
    except MissionError as exc:
        return fail(str(exc))
    try:
        grid = Grid.from_file(args.map, georef=georef)
        path = plan(
            grid,
            args.start,
            args.fire,
            planner=args.planner,
            corner_cutting=args.corner_cutting,
            connectivity=args.connectivity,
            seed=args.seed,
        )
    except (NoPathError, PlannerFailedError) as exc:
        return fail(f"no path: {exc}", EXIT_NO_RESULT)
    except PlanningError as exc:
        return fail(str(exc))
    try:
        built = fire_response_mission(
            grid,
            path,
            fire=args.fire,
            profile=profile,
            moves=Moves(connectivity=args.connectivity, corner_cutting=args.corner_cutting),
            shortcut=args.shortcut,
            clearance_m=args.clearance,
            fence=args.fence,
            rally=args.rally,
        )
        written = (
            write_mission(args.out, built.mission, autopilot=args.autopilot) if args.out else []
        )
    except (MissionError, ValueError) as exc:
        return fail(str(exc))
    if args.plot:
        plot_mission(grid, path, built.simplified.cells, args.plot)
    print(format_table(built.mission))
    print(describe(built.mission))
    print(f"{path.planner}: {built.simplified.summary()}")
    for p in written:
        print(f"wrote {p}")
    if args.plot:
        print(f"picture written to {args.plot}")
    return EXIT_OK


def plot_mission(grid: Grid, path: Path, waypoints: tuple[tuple[int, int], ...], out: str) -> None:
    """A PNG of the map, the planner's cells and the waypoints the vehicle drives."""
    import matplotlib.pyplot as plt

    from gcs.cli._plots import GOAL_COLOUR, PATH_COLOUR, START_COLOUR, _figure

    fig, ax = _figure(grid)
    ax.plot(
        [c[0] for c in path.cells],
        [c[1] for c in path.cells],
        ".",
        color=PATH_COLOUR,
        markersize=4,
        label=f"{path.planner} cells ({len(path.cells)})",
    )
    ax.plot(
        [c[0] for c in waypoints],
        [c[1] for c in waypoints],
        "-o",
        color="#1f3b73",
        linewidth=1.5,
        markersize=5,
        label=f"waypoints ({len(waypoints)})",
    )
    ax.plot(*path.start, "o", color=START_COLOUR, markersize=10, label="base (start)")
    ax.plot(*path.goal, "s", color=GOAL_COLOUR, markersize=10, label="fire")
    ax.set_title(f"{len(path.cells)} cells -> {len(waypoints)} waypoints")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
