"""The operator's commands during a drill: they talk to a running ground control (``gcs/cmd``)
and simulator (``sim/cmd``) over Zenoh, from this machine or another.

Every command takes ``--site`` and ``--connect ENDPOINT`` (default: the drill's documented
endpoint), prints a short table or ``--json``, and exits 0 on success, 1 on bad input or a
refusal, 3 when nobody answers.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from typing import Any

from gcs.cli._args import EXIT_BAD_INPUT, EXIT_OK, cell, fail, floats

EXIT_NO_ANSWER = 3


def _common(p: argparse.ArgumentParser) -> None:
    from logs import DEFAULT_ENDPOINT, DEFAULT_SITE

    p.add_argument("--site", default=DEFAULT_SITE, help=f"site name (default {DEFAULT_SITE})")
    p.add_argument(
        "--connect",
        action="append",
        default=[],
        metavar="ENDPOINT",
        help=f"Zenoh endpoint of the drill or a router (default {DEFAULT_ENDPOINT})",
    )
    p.add_argument("--zenoh-config", metavar="FILE", help="Zenoh JSON5 configuration file")
    p.add_argument("--timeout", type=float, default=5.0, metavar="S", help="wait for an answer")
    p.add_argument("--json", action="store_true", help="print the raw reply as JSON")


def _add(
    sub: argparse._SubParsersAction[argparse.ArgumentParser],
    name: str,
    help_text: str,
    example: str,
    build: Callable[[argparse.ArgumentParser], None],
    run: Callable[[argparse.Namespace], int],
) -> None:
    p = sub.add_parser(
        name,
        help=help_text,
        description=help_text[0].upper() + help_text[1:] + ".",
        epilog=f"example: {example}",
    )
    build(p)
    _common(p)
    p.set_defaults(run=run)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    none: Callable[[argparse.ArgumentParser], None] = lambda p: None  # noqa: E731

    def vehicle(p: argparse.ArgumentParser) -> None:
        p.add_argument("vehicle", type=int, help="vehicle system id (see 'fireline vehicles')")

    def optional_vehicle(p: argparse.ArgumentParser) -> None:
        p.add_argument("vehicle", type=int, nargs="?", help="one vehicle (default: all)")

    def dispatch(p: argparse.ArgumentParser) -> None:
        vehicle(p)
        p.add_argument("target", help="a cell X,Y or an incident id (see 'fireline incidents')")

    def planner(p: argparse.ArgumentParser) -> None:
        p.add_argument("name", nargs="?", help="planner to use from now on (omit to show it)")

    def cells(p: argparse.ArgumentParser) -> None:
        p.add_argument("cells", type=cell, nargs="+", metavar="X,Y", help="one or more cells")

    def wind(p: argparse.ArgumentParser) -> None:
        p.add_argument(
            "wind",
            type=floats(2, "SPEED,FROM_DEG"),
            metavar="SPEED,FROM_DEG",
            help="wind speed in m/s and the compass direction it blows from",
        )

    _add(sub, "status", "show ground control's status", "fireline status", none, _gcs("status"))
    _add(
        sub,
        "incidents",
        "list the fires ground control knows",
        "fireline incidents",
        none,
        _gcs("incidents"),
    )
    _add(
        sub,
        "vehicles",
        "list the vehicles and what they are doing",
        "fireline vehicles",
        none,
        _gcs("vehicles"),
    )
    _add(
        sub,
        "dispatch",
        "send a vehicle to a fire now",
        "fireline dispatch 1 42,57",
        dispatch,
        _gcs("dispatch"),
    )
    _add(
        sub,
        "recall",
        "bring a vehicle home (RTL); its fire goes to another",
        "fireline recall 1",
        vehicle,
        _gcs("recall"),
    )
    _add(
        sub,
        "hold",
        "stop a vehicle where it is (or, with no vehicle, stop auto-dispatch)",
        "fireline hold 2",
        optional_vehicle,
        _gcs("hold"),
    )
    _add(
        sub, "resume", "undo hold or recall", "fireline resume 2", optional_vehicle, _gcs("resume")
    )
    _add(
        sub,
        "planner",
        "show or set the planner ground control uses",
        "fireline planner jps",
        planner,
        _gcs("planner"),
    )
    _add(
        sub,
        "ignite",
        "drills only: set cells on fire",
        "fireline ignite 60,70",
        cells,
        _sim("ignite"),
    )
    _add(
        sub,
        "block",
        "drills only: put an obstacle on cells (a fallen tree)",
        "fireline block 30,31 30,32",
        cells,
        _sim("block"),
    )
    _add(sub, "wind", "drills only: change the wind", "fireline wind 6,270", wind, _sim("wind"))
    _add(
        sub,
        "watch",
        "a live map of fire, vehicles and paths",
        "fireline watch",
        _watch_args,
        run_watch,
    )


def _options(args: argparse.Namespace) -> Any:
    from logs import DEFAULT_ENDPOINT, ZenohOptions

    return ZenohOptions(
        site=args.site,
        mode="client",
        connect=tuple(args.connect) or (DEFAULT_ENDPOINT,),
        config_file=args.zenoh_config,
        connect_timeout_s=args.timeout,
    )


def query(args: argparse.Namespace, suffix: str, request: dict[str, Any]) -> dict[str, Any] | None:
    """Send one query and return the first reply's JSON (ok or error), None if nobody answers."""
    from logs import key, open_session

    try:
        session = open_session(_options(args))
    except Exception:  # zenoh's ZError: nothing listens at the endpoint
        return None
    with session:
        replies = session.get(
            key(args.site, suffix), payload=json.dumps(request).encode(), timeout=args.timeout
        )
        for reply in replies:
            sample = reply.ok if reply.ok is not None else reply.err
            try:
                out: dict[str, Any] = json.loads(bytes(sample.payload.to_bytes()))
            except (ValueError, AttributeError):
                continue
            return out
    return None


def _request(verb: str, args: argparse.Namespace) -> dict[str, Any]:
    request: dict[str, Any] = {"version": 1}
    if getattr(args, "vehicle", None) is not None:
        request["vehicle"] = args.vehicle
    if verb == "dispatch":
        try:
            request["cell"] = list(cell(args.target))
        except argparse.ArgumentTypeError:
            request["incident"] = args.target
    if verb == "planner" and args.name:
        request["planner"] = args.name
    if verb in ("ignite", "block"):
        request["cells"] = [list(c) for c in args.cells]
    if verb == "wind":
        request["speed_m_s"], request["from_deg"] = args.wind
    return request


def _gcs(verb: str) -> Callable[[argparse.Namespace], int]:
    return lambda args: _run(args, f"gcs/cmd/{verb}", verb, "ground control")


def _sim(verb: str) -> Callable[[argparse.Namespace], int]:
    return lambda args: _run(args, f"sim/cmd/{verb}", verb, "the simulator")


def _run(args: argparse.Namespace, suffix: str, verb: str, who: str) -> int:
    reply = query(args, suffix, _request(verb, args))
    if reply is None:
        where = ", ".join(args.connect) or "the default endpoint"
        return fail(
            f"no answer from {who} at site {args.site!r} via {where} within "
            f"{args.timeout:g} s (is the drill running? check --site and --connect)",
            EXIT_NO_ANSWER,
        )
    if args.json:
        print(json.dumps(reply, indent=2))
    if not reply.get("ok", False):
        error = reply.get("error", {})
        return fail(f"{verb} refused: {error.get('message', error)}", EXIT_BAD_INPUT)
    if not args.json:
        _PRINTERS.get(verb, _print_result)(reply.get("result", {}))
    return EXIT_OK


def table(rows: Sequence[Sequence[Any]], header: Sequence[str]) -> str:
    """A plain left-aligned text table."""
    cells = [[str(h) for h in header]] + [["-" if v is None else str(v) for v in r] for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(header))]
    lines = ["  ".join(v.ljust(w) for v, w in zip(r, widths, strict=True)).rstrip() for r in cells]
    return "\n".join(lines)


def _print_result(result: dict[str, Any]) -> None:
    for k, v in result.items():
        print(f"{k}: {json.dumps(v) if isinstance(v, dict | list) else v}")


def _vehicles_of(incident: dict[str, Any]) -> str | None:
    """The vehicles on an incident (``1,2``); once none is, the one that was (or put it out).

    >>> _vehicles_of({"vehicle": 1, "vehicles": [1, 2]}), _vehicles_of({"vehicle": 2})
    ('1,2', '2')
    """
    on = incident.get("vehicles") or []
    if on:
        return ",".join(str(v) for v in on)
    return None if incident.get("vehicle") is None else str(incident["vehicle"])


def _print_incidents(result: dict[str, Any]) -> None:
    rows = [
        (
            i["id"],
            i["state"],
            _vehicles_of(i),
            len(i["cells"]),
            " ".join(f"{c[0]},{c[1]}" for c in i["cells"][:4])
            + (" ..." if len(i["cells"]) > 4 else ""),
            i.get("reason"),
        )
        for i in result.get("incidents", [])
    ]
    print(
        table(rows, ("incident", "state", "vehicles", "cells", "where", "reason"))
        if rows
        else "no incidents"
    )


def _print_vehicles(result: dict[str, Any]) -> None:
    rows = []
    for v in result.get("vehicles", []):
        where = "-" if v.get("cell") is None else f"{v['cell'][0]},{v['cell'][1]}"
        progress = (
            f"{v['mission_seq']}/{v['mission_total']}"
            if v.get("mission_total") is not None
            else None
        )
        rows.append(
            (
                v["sysid"],
                v["link"],
                v["mode"],
                "armed" if v["armed"] else "disarmed",
                where,
                v.get("incident"),
                progress,
            )
        )
    print(
        table(rows, ("vehicle", "link", "mode", "armed", "cell", "incident", "mission"))
        if rows
        else "no vehicles"
    )


_PRINTERS: dict[str, Callable[[dict[str, Any]], None]] = {
    "incidents": _print_incidents,
    "vehicles": _print_vehicles,
}


def _watch_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--once", action="store_true", help="draw one frame and exit")
    p.add_argument("--period", type=float, default=1.0, metavar="S", help="redraw interval")


def run_watch(args: argparse.Namespace) -> int:
    from gcs.cli._watch import watch

    return watch(args, _options(args), out=sys.stdout)
