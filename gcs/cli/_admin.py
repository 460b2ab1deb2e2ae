"""``fireline keygen`` and ``fireline router``: the set-up commands of a deployment."""

from __future__ import annotations

import argparse
import signal
import threading

from gcs.cli._args import EXIT_OK, fail


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    k = sub.add_parser(
        "keygen",
        help="write a new MAVLink signing key",
        description="Write a 32-byte MAVLink 2 signing secret as 64 hex digits, mode 0600. "
        "Give the same file to the vehicles and to ground control (--signing-key).",
        epilog="example: fireline keygen ~/.fireline/fleet.key",
    )
    k.add_argument("file", help="where to write the key")
    k.add_argument("--force", action="store_true", help="replace an existing key file")
    k.set_defaults(run=run_keygen)

    r = sub.add_parser(
        "router",
        help="run a Zenoh router for a multi-machine deployment",
        description="Run a Zenoh router (a Zenoh session in router mode) with Fireline's "
        "defaults: multicast scouting off, explicit endpoints. Other machines join it with "
        "--connect.",
        epilog="example: fireline router --listen tcp/127.0.0.1:7447",
    )
    r.add_argument(
        "--listen",
        action="append",
        default=[],
        metavar="ENDPOINT",
        help="endpoint to listen on (repeatable; default tcp/127.0.0.1:7447)",
    )
    r.add_argument(
        "--connect",
        action="append",
        default=[],
        metavar="ENDPOINT",
        help="another router to link with (repeatable)",
    )
    r.add_argument("--zenoh-config", metavar="FILE", help="Zenoh JSON5 configuration file")
    r.set_defaults(run=run_router)


def run_keygen(args: argparse.Namespace) -> int:
    from logs import KeyFileError, generate_key_file

    try:
        path = generate_key_file(args.file, overwrite=args.force)
    except KeyFileError as exc:
        return fail(str(exc))
    print(f"wrote a new signing key to {path} (mode 600)")
    return EXIT_OK


def run_router(args: argparse.Namespace) -> int:
    from logs import DEFAULT_ENDPOINT, ZenohOptions, open_session

    listen = tuple(args.listen) or (DEFAULT_ENDPOINT,)
    options = ZenohOptions(
        mode="router", listen=listen, connect=tuple(args.connect), config_file=args.zenoh_config
    )
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    try:
        session = open_session(options)
    except Exception as exc:  # zenoh raises ZError for a busy port or a bad config
        return fail(f"cannot start the router on {', '.join(listen)}: {exc}")
    with session:
        print(f"router listening on {', '.join(listen)}", flush=True)
        stop.wait()
    print("router stopped", flush=True)
    return EXIT_OK
