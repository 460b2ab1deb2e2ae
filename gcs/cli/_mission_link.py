"""``fireline mission upload|download|clear``: missions to and from a vehicle over MAVLink.

:func:`add_link_commands` adds the three commands to the ``fireline mission`` group (the
missions package's CLI owns the group; :func:`register` makes one for them when it is absent).

Exit codes: 0 done; 1 bad input (the file, an option); 3 the vehicle refused (the message names
the MISSION_ACK or COMMAND_ACK result, ``NO_SPACE``, ``DENIED``..., or ``TIMEOUT``); 4 no link
(the connection could not be opened, or no vehicle spoke).
"""

from __future__ import annotations

import argparse
import asyncio
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any

from gcs.cli._args import EXIT_BAD_INPUT, EXIT_OK, fail

EXIT_REFUSED = 3
EXIT_LINK = 4
_TYPES = ("mission", "fence", "rally")


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the link commands to the ``mission`` group, creating the group if no other module
    has (listed after ``gcs.cli._mission`` in ``_COMMANDS``, this extends its group)."""
    group = sub.choices.get("mission")
    if group is None:
        group = sub.add_parser(
            "mission",
            help="upload, download and clear missions on a vehicle",
            description="Mission files and vehicles.",
        )
    existing = [a for a in group._actions if isinstance(a, argparse._SubParsersAction)]
    msub = (
        existing[0]
        if existing
        else group.add_subparsers(dest="mission_command", metavar="SUBCOMMAND", required=True)
    )
    add_link_commands(msub)


def _connect_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--connect",
        required=True,
        metavar="CONN",
        help="tcp:HOST:PORT, udp:/udpin:/udpout:HOST:PORT or serial:DEVICE[:BAUD]",
    )
    p.add_argument("--sysid", type=int, help="the vehicle's system id (default: the first heard)")
    p.add_argument(
        "--signing-key",
        metavar="FILE",
        help="MAVLink 2 signing key file (64 hex, mode 600: fireline keygen)",
    )
    p.add_argument(
        "--timeout", type=float, default=10.0, metavar="S", help="wait this long for the vehicle"
    )
    p.add_argument("--record", metavar="FILE.mcap", help="record this command's MAVLink traffic")
    p.add_argument("--site", default="cli", help="the site name in recorded keys (with --record)")


def add_link_commands(msub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``upload``, ``download`` and ``clear`` to a ``fireline mission`` sub-parser."""
    up = msub.add_parser(
        "upload",
        help="upload a .waypoints or .plan file to a vehicle and verify it",
        description="Upload a mission file, verify it by reading it back, optionally run it.",
        epilog="example: fireline mission upload fire.plan --connect tcp:127.0.0.1:5760 --start",
    )
    up.add_argument("file", metavar="FILE", help="a .waypoints (QGC WPL 110) or .plan file")
    up.add_argument(
        "--type",
        choices=_TYPES,
        help="upload only this part (default: every part the file holds)",
    )
    up.add_argument("--start", action="store_true", help="then set AUTO, arm, start and follow")
    up.add_argument(
        "--via",
        choices=("fireline", "mavsdk"),
        default="fireline",
        help="whose mission client does the transfer (default fireline)",
    )
    up.add_argument(
        "--arm-deadline",
        type=float,
        default=60.0,
        metavar="S",
        help="keep retrying to arm this long (with --start)",
    )
    _connect_args(up)
    up.set_defaults(run=run_upload)

    down = msub.add_parser(
        "download",
        help="download a vehicle's mission into a file",
        description="Download the mission (and fence and rally) into a .waypoints or .plan file.",
        epilog="example: fireline mission download --connect tcp:127.0.0.1:5760 --out got.plan",
    )
    down.add_argument("--out", required=True, metavar="FILE", help="a .waypoints or .plan file")
    down.add_argument("--type", choices=_TYPES, help="download only this part (default: all)")
    down.add_argument("--via", choices=("fireline", "mavsdk"), default="fireline")
    _connect_args(down)
    down.set_defaults(run=run_download)

    clear = msub.add_parser(
        "clear",
        help="delete a vehicle's mission",
        description="Clear the vehicle's mission, fence or rally points.",
        epilog="example: fireline mission clear --connect tcp:127.0.0.1:5760 --type fence",
    )
    clear.add_argument("--type", choices=(*_TYPES, "all"), default="mission")
    clear.add_argument("--via", choices=("fireline", "mavsdk"), default="fireline")
    _connect_args(clear)
    clear.set_defaults(run=run_clear)


# The name the ``fireline mission`` group's extension hook (``gcs.cli._mission.EXTENSIONS``)
# calls: listing this module there instead of in ``_COMMANDS`` does the same as register().
add_subcommands = add_link_commands


# -- plumbing ----------------------------------------------------------------------------------


def _say(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def _progress_bar(seq: int, last: int, width: int = 30) -> None:
    done = min(width, round(width * seq / last)) if last else width
    end = "\n" if seq >= last else ""
    print(
        f"\r[{'#' * done}{'.' * (width - done)}] item {seq}/{last}",
        end=end,
        file=sys.stderr,
        flush=True,
    )


def _run(args: argparse.Namespace, body: Callable[[Any], Any]) -> int:
    """Open the link (and the recorder), run ``body(vehicle)``, map errors to exit codes."""
    from gcs._errors import CommandError, LinkError, MissionTransferError
    from logs import LogError
    from missions import MissionError

    try:
        return int(asyncio.run(_session(args, body)))
    except (MissionTransferError, CommandError) as exc:
        return fail(f"the vehicle refused: {exc}", EXIT_REFUSED)
    except LinkError as exc:
        return fail(f"no link: {exc}", EXIT_LINK)
    except (MissionError, LogError) as exc:
        return fail(str(exc))
    except TimeoutError:
        return fail("the mission did not finish in time", EXIT_REFUSED)


async def _session(args: argparse.Namespace, body: Callable[[Any], Any]) -> int:
    from contextlib import ExitStack

    from gcs.link import connect
    from logs import read_key_file

    with ExitStack() as stack:
        on_frame = None
        if args.record:
            on_frame = _recording(stack, args.record, args.site)
        if args.via == "mavsdk":
            if args.signing_key:
                _say("fireline: --signing-key is not available with --via mavsdk")
                return EXIT_BAD_INPUT
            if args.record:
                _say("fireline: --record records Fireline's own link; not with --via mavsdk")
                return EXIT_BAD_INPUT
            from gcs.link._mavsdk import MavsdkMissionRaw

            async with MavsdkMissionRaw(args.connect, timeout_s=args.timeout) as client:
                return int(await body(client))
        key = read_key_file(args.signing_key) if args.signing_key else None
        async with connect(
            args.connect,
            sysid=args.sysid,
            signing_key=key,
            on_frame=on_frame,
            timeout_s=args.timeout,
        ) as vehicle:
            return int(await body(vehicle))
    return EXIT_OK  # unreachable: the with-block returns (mypy cannot see that)


def _recording(stack: Any, path: str, site: str) -> Callable[[str, int, bytes], None]:
    """A frame callback that writes each frame through the recorder's own capture, so the
    file holds the raw frames and their decoded JSON exactly as ``fireline record`` would."""
    from logs import Capture, Recorder, check_site, key

    check_site(site)
    recorder = stack.enter_context(Recorder(path))
    capture = Capture(recorder=recorder, site=site)

    def on_frame(direction: str, sysid: int, data: bytes) -> None:
        capture.handle(key(site, f"gcs/mavlink/{sysid}/{direction}"), data, time.time_ns())

    return on_frame


def _parts(mission: Any, only: str | None) -> list[tuple[Any, list[Any]]]:
    """(type, items) for each part of ``mission`` to upload, fence and rally first (so the
    mission never runs without its fence)."""
    from missions import MissionType, wire_items

    out = []
    for kind in (MissionType.FENCE, MissionType.RALLY, MissionType.MISSION):
        if only is not None and kind.name.lower() != only:
            continue
        items = wire_items(mission, kind, autopilot="ardupilot")
        if kind is MissionType.MISSION and mission.home is None and only is None:
            continue
        if items:  # an empty part is never sent: uploading nothing would clear the vehicle's
            out.append((kind, items))
    return out


# -- the commands ------------------------------------------------------------------------------


def run_upload(args: argparse.Namespace) -> int:
    from missions import MissionError, read_mission

    try:
        mission = read_mission(args.file)
        parts = _parts(mission, args.type)
    except MissionError as exc:
        return fail(str(exc))
    if not parts:
        return fail(
            f"{args.file}: nothing to upload" + (f" of type {args.type}" if args.type else "")
        )
    if args.start and args.via == "mavsdk":
        return fail("--start runs Fireline's own sequence; use it without --via mavsdk")

    async def body(vehicle: Any) -> int:
        from gcs.link import MavsdkMissionRaw, respond_to_fire
        from missions import MissionType, to_item_int

        began = time.perf_counter()
        if isinstance(vehicle, MavsdkMissionRaw):
            for kind, items in parts:
                wire = [to_item_int(it, seq) for seq, it in enumerate(items)]
                await vehicle.upload(wire, kind)
                _say(f"{kind.name.lower()}: {len(items)} items uploaded via MAVSDK")
            return EXIT_OK
        by_kind = dict(parts)
        if args.start:
            if MissionType.MISSION not in by_kind:
                _say("fireline: --start needs a mission to run")
                return EXIT_BAD_INPUT
            report = await respond_to_fire(
                vehicle,
                by_kind[MissionType.MISSION],
                fence=by_kind.get(MissionType.FENCE, ()),
                rally=by_kind.get(MissionType.RALLY, ()),
                arm_deadline_s=args.arm_deadline,
                on_progress=_progress_bar,
                on_statustext=lambda text: _say(f"\rvehicle: {text:<50}"),
            )
            _say(
                f"uploaded and verified in {report.upload_s:.2f} s; "
                f"{report.end_reason} after {report.drive_s:.1f} s"
                + ("; returning to launch" if report.returned else "")
            )
            return EXIT_OK if report.completed else EXIT_REFUSED
        for kind, items in parts:
            await vehicle.upload(items, kind)
            _say(f"{kind.name.lower()}: {len(items)} items uploaded and verified")
        rtt = vehicle.rtt.stats()
        srtt = f"{rtt.srtt_s * 1e3:.1f} ms" if rtt.srtt_s is not None else "not measured"
        _say(f"done in {time.perf_counter() - began:.2f} s (round trip {srtt})")
        return EXIT_OK

    return _run(args, body)


def run_download(args: argparse.Namespace) -> int:
    from missions import MissionType, mission_from_wire, write_mission
    from missions._mission import Mission

    async def body(vehicle: Any) -> int:
        from gcs.link import MavsdkMissionRaw
        from missions import fence_from_items, from_item_int, rally_from_items

        got: dict[MissionType, list[Any]] = {}
        for kind in MissionType:
            if args.type is not None and kind.name.lower() != args.type:
                continue
            if isinstance(vehicle, MavsdkMissionRaw):
                got[kind] = [from_item_int(it) for it in await vehicle.download(kind)]
            else:
                got[kind] = await vehicle.download(kind)
            _say(f"{kind.name.lower()}: {len(got[kind])} items")
        mission = mission_from_wire(got.get(MissionType.MISSION, []), autopilot="ardupilot")
        mission = Mission(
            home=mission.home,
            items=mission.items,
            fence=fence_from_items(got.get(MissionType.FENCE, [])),
            rally=tuple(rally_from_items(got.get(MissionType.RALLY, []))),
        )
        for path in write_mission(args.out, mission):
            _say(f"wrote {path}")
        return EXIT_OK

    return _run(args, body)


def run_clear(args: argparse.Namespace) -> int:
    from missions import MissionType

    kinds: Sequence[MissionType] = (
        list(MissionType) if args.type == "all" else [MissionType[args.type.upper()]]
    )

    async def body(vehicle: Any) -> int:
        from gcs.link import MavsdkMissionRaw

        if isinstance(vehicle, MavsdkMissionRaw):
            await vehicle.clear()
            _say("cleared via MAVSDK (mission, fence and rally)")
            return EXIT_OK
        for kind in kinds:
            await vehicle.clear(kind)
            _say(f"{kind.name.lower()}: cleared")
        return EXIT_OK

    return _run(args, body)
