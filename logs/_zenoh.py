"""Every Zenoh session Fireline opens is configured here.

Multicast scouting is off and every endpoint is explicit, ``tcp/127.0.0.1:<port>`` by default:
a Zenoh peer's own default listens on every interface (``tcp/[::]:0``) and gossips over
multicast, neither of which a drill on one machine should do. A Zenoh JSON5 file given by the
user (TLS, credentials, access control) is loaded first; the explicit options then override it.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

PREFIX = "fireline"
DEFAULT_SITE = "drill"
# The drill's documented default: the operator CLI connects here unless told otherwise.
DEFAULT_PORT = 7447
DEFAULT_ENDPOINT = f"tcp/127.0.0.1:{DEFAULT_PORT}"

Mode = Literal["peer", "client", "router"]


@dataclass(frozen=True, slots=True, kw_only=True)
class ZenohOptions:
    """What every command that joins Zenoh takes: ``--site``, ``--connect``, ``--listen``,
    ``--zenoh-config``."""

    site: str = DEFAULT_SITE
    mode: Mode = "peer"
    connect: tuple[str, ...] = ()
    listen: tuple[str, ...] = ()
    config_file: str | None = None
    # None: keep trying to reach the --connect endpoints for ever (a long-lived process);
    # a number: fail the open after that long (a one-shot command that must answer).
    connect_timeout_s: float | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        check_site(self.site)


def check_site(site: str) -> str:
    if not site or any(c in site for c in "/*$?#") or site.strip() != site:
        raise ValueError(f"site name {site!r} must be non-empty, without '/', '*', '$', '?', '#'")
    return site


def key(site: str, suffix: str) -> str:
    """The full key expression: ``fireline/<site>/<suffix>``.

    >>> key("drill", "wsan/alerts/3/4")
    'fireline/drill/wsan/alerts/3/4'
    """
    return f"{PREFIX}/{check_site(site)}/{suffix}"


def suffix_of(site: str, full_key: str) -> str:
    """The part of a key after ``fireline/<site>/`` (the key itself when it is not under it)."""
    head = f"{PREFIX}/{site}/"
    return full_key[len(head) :] if full_key.startswith(head) else full_key


def config_json(options: ZenohOptions) -> dict[str, Any]:
    """The JSON inserted over the user's file: mode, endpoints and scouting."""
    listen = list(options.listen)
    if options.mode in ("peer", "router") and not listen:
        listen = ["tcp/127.0.0.1:0"]
    out: dict[str, Any] = {
        "mode": options.mode,
        "scouting/multicast/enabled": False,
        "scouting/gossip/enabled": options.mode != "client",
        "connect/endpoints": list(options.connect),
        "listen/endpoints": listen if options.mode != "client" else [],
    }
    if options.connect_timeout_s is None:
        out["connect/timeout_ms"] = -1
    else:
        out["connect/timeout_ms"] = max(1, round(options.connect_timeout_s * 1000))
        out["connect/exit_on_failure"] = True
    out.update(options.extra)
    return out


def make_config(options: ZenohOptions) -> Any:
    """A ``zenoh.Config`` for these options."""
    import zenoh

    if options.config_file:
        path = Path(options.config_file)
        if not path.is_file():
            raise FileNotFoundError(f"Zenoh configuration {path} does not exist")
        conf = zenoh.Config.from_file(str(path))
    else:
        conf = zenoh.Config()
    for k, v in config_json(options).items():
        conf.insert_json5(k, json.dumps(v))
    return conf


def open_session(options: ZenohOptions) -> Any:
    """Open a Zenoh session (a context manager: ``with open_session(opts) as s: ...``)."""
    import zenoh

    return zenoh.open(make_config(options))


def add_zenoh_arguments(parser: Any, *, mode: Mode = "peer") -> None:
    """Add ``--site``, ``--connect``, ``--listen`` and ``--zenoh-config`` to an argparse parser."""
    parser.add_argument("--site", default=DEFAULT_SITE, help=f"site name (default {DEFAULT_SITE})")
    parser.add_argument(
        "--connect",
        action="append",
        default=[],
        metavar="ENDPOINT",
        help="Zenoh endpoint to connect to, e.g. tcp/127.0.0.1:7447 (repeatable)",
    )
    parser.add_argument(
        "--listen",
        action="append",
        default=[],
        metavar="ENDPOINT",
        help="Zenoh endpoint to listen on (repeatable; default tcp/127.0.0.1:<free port>)",
    )
    parser.add_argument("--zenoh-config", metavar="FILE", help="Zenoh JSON5 configuration file")
    # A part on another machine joins a router as a client: no listening, no peer links.
    parser.add_argument(
        "--zenoh-mode",
        choices=("peer", "client"),
        default=mode,
        help=f"Zenoh mode (default {mode}; client: only through the --connect router)",
    )


def options_from_args(args: Any, *, mode: Mode | None = None) -> ZenohOptions:
    return ZenohOptions(
        site=args.site,
        mode=mode or args.zenoh_mode,
        connect=tuple(args.connect),
        listen=tuple(args.listen),
        config_file=args.zenoh_config,
    )


def free_tcp_endpoint(host: str = "127.0.0.1") -> str:
    """A ``tcp/127.0.0.1:<port>`` endpoint on a port that was free a moment ago.

    Zenoh cannot report the port it picked for ``:0``, so a process that others must reach
    (the drill's peer, a router) takes a free port first and listens on it explicitly.
    """
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind((host, 0))
        port = sock.getsockname()[1]
    return f"tcp/{host}:{port}"
