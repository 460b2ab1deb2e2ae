"""``fireline record``, ``fireline log info|cat|export|recover`` and ``fireline replay``."""

from __future__ import annotations

import argparse
import contextlib
import json
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING

from gcs.cli._args import EXIT_NO_RESULT, EXIT_OK, fail

if TYPE_CHECKING:
    from logs import ZenohOptions

READY = "recording"  # the first word on stderr once the subscriber is declared


def _positive(kind: type[int] | type[float]) -> Callable[[str], float]:
    def parse(text: str) -> float:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        if not value > 0:
            raise argparse.ArgumentTypeError(f"must be positive, got {text!r}")
        return value

    return parse


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    from logs import add_zenoh_arguments

    r = sub.add_parser(
        "record",
        help="record every Zenoh message of a site to MCAP",
        description="Record fireline/<site>/** (and decoded MAVLink, Foxglove views) to MCAP "
        "until interrupted (Ctrl-C, SIGTERM) or --duration has passed.",
        epilog="example: fireline record --site drill --connect tcp/127.0.0.1:7447 "
        "--out drill.mcap --foxglove",
    )
    add_zenoh_arguments(r)
    r.add_argument("--out", required=True, metavar="FILE.mcap", help="the recording")
    r.add_argument("--compression", default="zstd", choices=("zstd", "lz4", "none"))
    r.add_argument("--split-size", type=_positive(float), metavar="MB", help="new file every MB")
    r.add_argument("--split-duration", type=_positive(float), metavar="S", help="new file every S")
    r.add_argument("--duration", type=_positive(float), metavar="S", help="stop after S seconds")
    r.add_argument(
        "--foxglove",
        nargs="?",
        const=8765,
        type=int,
        metavar="PORT",
        help="also serve the channels live to Foxglove on ws://127.0.0.1:PORT (default 8765)",
    )
    r.add_argument("--speedup", type=_positive(float), default=1.0, help="the drill's speed-up")
    r.add_argument("--map", default="", help="map file of the drill (metadata)")
    r.add_argument("--planner", default="", help="planner of the drill (metadata)")
    r.add_argument("--scenario", default="", help="scenario of the drill (metadata)")
    r.add_argument(
        "--cell-size",
        type=_positive(float),
        default=1.0,
        metavar="M",
        help="cell size in metres for the foxglove.Grid view",
    )
    r.set_defaults(run=run_record)

    log = sub.add_parser("log", help="inspect a recording", description="Inspect MCAP files.")
    lsub = log.add_subparsers(dest="log_command", metavar="SUBCOMMAND", required=True)
    i = lsub.add_parser(
        "info",
        help="duration, channels, metadata, incident timeline",
        epilog="example: fireline log info drill.mcap --json",
    )
    i.add_argument("file")
    i.add_argument("--json", action="store_true", help="print one JSON object")
    i.set_defaults(run=run_info)
    c = lsub.add_parser(
        "cat",
        help="messages as JSON lines",
        epilog="example: fireline log cat drill.mcap --topic '*/wsan/alerts/*'",
    )
    c.add_argument("file")
    c.add_argument(
        "--topic",
        action="append",
        default=[],
        metavar="GLOB",
        help="only topics matching GLOB, e.g. '*/gcs/incidents' (repeatable)",
    )
    c.add_argument("--start", type=float, metavar="S", help="seconds from the first message")
    c.add_argument("--end", type=float, metavar="S", help="seconds from the first message")
    c.set_defaults(run=run_cat)
    e = lsub.add_parser(
        "export",
        help="MAVLink frames as a .tlog",
        epilog="example: fireline log export drill.mcap --tlog drill.tlog",
    )
    e.add_argument("file")
    e.add_argument("--tlog", required=True, metavar="OUT")
    e.set_defaults(run=run_export)
    v = lsub.add_parser(
        "recover",
        help="rewrite a cut-short file with its index",
        epilog="example: fireline log recover killed.mcap fixed.mcap",
    )
    v.add_argument("file", metavar="IN")
    v.add_argument("out", nargs="?", metavar="OUT", help="default IN-NAME.recovered.mcap")
    v.set_defaults(run=run_recover)

    p = sub.add_parser(
        "replay",
        help="re-publish a recording's Zenoh messages",
        description="Re-publish the recorded Zenoh messages at their recorded pace x RATE.",
        epilog="example: fireline replay drill.mcap --topic '*/wsan/alerts/*' --site whatif "
        "--connect tcp/127.0.0.1:7447",
    )
    p.add_argument("file", help="an MCAP recording")
    add_zenoh_arguments(p)
    # Here --site is where the replay goes, not what was recorded.
    site = next(a for a in p._actions if a.dest == "site")
    site.default, site.metavar = None, "NEW"
    site.help = "publish under fireline/NEW/... instead of the recorded site"
    p.add_argument("--rate", type=float, default=1.0, help="speed factor; 0 = as fast as possible")
    p.add_argument(
        "--topic",
        action="append",
        default=[],
        metavar="GLOB",
        help="only keys matching GLOB, e.g. '*/wsan/alerts/*' (repeatable)",
    )
    p.add_argument("--start", type=float, default=0.0, metavar="S", help="skip the first S seconds")
    p.add_argument("--loop", action="store_true", help="start again at the end, until Ctrl-C")
    p.add_argument(
        "--wait",
        type=float,
        default=2.0,
        metavar="S",
        help="wait up to S seconds for a subscriber before starting (default 2)",
    )
    p.set_defaults(run=run_replay)


def _default_endpoint(options: ZenohOptions) -> ZenohOptions:
    """With no --connect and no --listen, join the drill's documented endpoint (as the
    operator commands do) rather than sit alone on a random port."""
    import dataclasses

    from logs import DEFAULT_ENDPOINT

    if options.connect or options.listen or options.config_file:
        return options
    return dataclasses.replace(options, connect=(DEFAULT_ENDPOINT,))


@contextlib.contextmanager
def _stop_on_signals() -> Iterator[threading.Event]:
    """An event set by SIGINT or SIGTERM (a clean stop), the old handlers restored after."""
    stop = threading.Event()

    def handler(signum: int, frame: object) -> None:
        stop.set()

    old = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield stop
    finally:
        for sig, previous in old.items():
            signal.signal(sig, previous)


def run_record(args: argparse.Namespace) -> int:
    from logs import options_from_args

    try:
        options = _default_endpoint(options_from_args(args))
    except ValueError as exc:
        return fail(str(exc))
    with _stop_on_signals() as stop:
        timer = threading.Timer(args.duration or 0.0, stop.set)
        if args.duration is not None:
            timer.start()
        try:
            return _record(args, options, stop)
        finally:
            timer.cancel()


def _record(args: argparse.Namespace, options: ZenohOptions, stop: threading.Event) -> int:
    import zenoh

    from logs import LogError
    from logs._live import FoxgloveLive
    from logs._record_process import record, recording_metadata

    meta = recording_metadata(
        site=options.site,
        speedup=args.speedup,
        map_name=args.map,
        planner=args.planner,
        scenario=args.scenario,
        cell_size_m=args.cell_size,
    )
    live = None
    try:
        if args.foxglove is not None:
            live = FoxgloveLive(port=args.foxglove)

        def ready() -> None:
            where = f", live on ws://127.0.0.1:{live.port}" if live is not None else ""
            print(
                f"{READY} fireline/{options.site}/** to {args.out}{where}",
                file=sys.stderr,
                flush=True,
            )

        report = record(
            options,
            args.out,
            stop=stop,
            compression=args.compression,
            split_size_bytes=None if args.split_size is None else int(args.split_size * 1e6),
            split_duration_s=args.split_duration,
            metadata=meta,
            cell_size_m=args.cell_size,
            live=live,
            on_ready=ready,
        )
    except (LogError, OSError, ValueError, zenoh.ZError) as exc:
        return fail(str(exc))
    finally:
        if live is not None:
            live.close()
    files = ", ".join(str(p) for p in report.paths)
    print(
        f"received {report.received}, written {report.written} ({report.invalid} invalid, "
        f"{report.lost} not written) -> {files}",
        file=sys.stderr,
    )
    return EXIT_OK if report.lost == 0 else EXIT_NO_RESULT


def run_info(args: argparse.Namespace) -> int:
    from logs import LogError
    from logs._inspect import info

    try:
        result = info(args.file)
    except LogError as exc:
        return fail(str(exc))
    print(json.dumps(result.as_json()) if args.json else result.table())
    return EXIT_OK


def run_cat(args: argparse.Namespace) -> int:
    from logs import LogError
    from logs._inspect import cat

    try:
        for line in cat(args.file, topics=args.topic, start_s=args.start, end_s=args.end):
            print(json.dumps(line, separators=(",", ":")))
    except LogError as exc:
        return fail(str(exc))
    except BrokenPipeError:  # `| head` closed the pipe: not an error
        sys.stderr.close()
    return EXIT_OK


def run_export(args: argparse.Namespace) -> int:
    from logs import LogError
    from logs._inspect import export_tlog

    try:
        count = export_tlog(args.file, args.tlog)
    except LogError as exc:
        return fail(str(exc))
    print(f"{count} MAVLink frames written to {args.tlog}", file=sys.stderr)
    return EXIT_OK if count else EXIT_NO_RESULT


def run_recover(args: argparse.Namespace) -> int:
    from logs import LogError
    from logs._recover import recover

    try:
        result = recover(args.file, args.out)
    except LogError as exc:
        return fail(str(exc))
    state = f"was truncated ({result.reason})" if result.was_truncated else "was complete"
    print(
        f"{args.file} {state}: {result.messages} messages on {result.channels} channels, "
        f"{result.metadata} metadata, {result.attachments} attachments -> {result.out_path}",
        file=sys.stderr,
    )
    return EXIT_OK


def _progress_bar() -> object:
    import time

    last = [0.0]

    def show(done: int, total: int, t_s: float) -> None:
        now = time.monotonic()
        if done != total and now - last[0] < 0.1:
            return
        last[0] = now
        width = 30
        filled = width * done // total
        bar = "#" * filled + "." * (width - filled)
        print(
            f"\r[{bar}] {done}/{total} messages, t={t_s:.1f} s", end="", file=sys.stderr, flush=True
        )
        if done == total:
            print(file=sys.stderr)

    return show


def _wait(session: object, key: str, timeout_s: float) -> None:
    from logs._replay import wait_for_subscribers

    if not wait_for_subscribers(session, key, timeout_s=timeout_s):
        print(f"no subscriber for {key} after {timeout_s} s; replaying anyway", file=sys.stderr)


def run_replay(args: argparse.Namespace) -> int:
    from logs import DEFAULT_SITE, options_from_args

    new_site = args.site
    args.site = args.site or DEFAULT_SITE
    try:
        options = _default_endpoint(options_from_args(args))
    except ValueError as exc:
        return fail(str(exc))
    with _stop_on_signals() as stop:
        return _replay(args, options, new_site, stop)


def _replay(
    args: argparse.Namespace, options: ZenohOptions, new_site: str | None, stop: threading.Event
) -> int:
    import zenoh

    from logs import LogError, open_session
    from logs._replay import replay, zenoh_publisher

    progress: Callable[[int, int, float], None] | None = None
    if sys.stderr.isatty():
        bar = _progress_bar()
        assert callable(bar)
        progress = bar
    from logs._inspect import start_time_ns

    try:
        start_time_ns(args.file)  # a missing or foreign file fails here, before joining Zenoh
        with open_session(options) as session:
            report = replay(
                args.file,
                zenoh_publisher(session),
                rate=args.rate,
                topics=args.topic,
                start_s=args.start,
                loop=args.loop,
                site=new_site,
                stop=stop,
                progress=progress,
                before_start=lambda key: _wait(session, key, args.wait),
            )
    except (LogError, ValueError, zenoh.ZError) as exc:
        return fail(str(exc))
    print(
        f"published {report.published} messages in {report.passes} pass(es), {report.wall_s:.2f} s",
        file=sys.stderr,
    )
    return EXIT_OK if report.published else EXIT_NO_RESULT
