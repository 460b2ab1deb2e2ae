"""``fireline``: one entry point, a sub-command per job.

Each command module exposes ``register(subparsers)``, which adds its parser and sets ``run``
to a function taking the parsed arguments and returning the exit code. Heavy imports stay
inside the ``run`` functions so ``fireline --help`` answers at once.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from importlib.metadata import PackageNotFoundError, version

from gcs.cli import (
    _admin,
    _bench,
    _compare,
    _drill,
    _gcs,
    _log,
    _mission,
    _mission_link,
    _operator,
    _plan,
    _sim,
    _sitl,
)
from gcs.cli._supervisor import watch_supervisor

_COMMANDS = (
    _plan,
    _admin,
    _operator,
    _mission,
    _log,
    _drill,
    _compare,
    _bench,
    _sitl,
    _sim,
    _mission_link,
    _gcs,
)


def _version() -> str:
    try:
        return version("fireline")
    except PackageNotFoundError:
        return "unknown (not installed)"


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="fireline",
        description="Ground control and SITL mission planning for wildfire-response UGVs.",
        epilog="Run 'fireline COMMAND --help' for a command's options and an example.",
    )
    parser.add_argument("--version", action="version", version=f"fireline {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in _COMMANDS:
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 1
    watch_supervisor()
    try:
        code: int = args.run(args)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    return code
