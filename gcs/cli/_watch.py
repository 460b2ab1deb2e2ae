"""``fireline watch``: a live terminal map of the fire, the vehicles and their paths.

It listens, never commands: ``sim/world`` (burning cells, in a drill), ``gcs/incidents`` and
``gcs/vehicles/*``. A map wider than the terminal is drawn at a coarser scale, each character
showing the most urgent thing in its block (a vehicle, then fire, then a path).
"""

from __future__ import annotations

import argparse
import json
import shutil
import threading
import time
from dataclasses import dataclass, field
from typing import Any, TextIO

# Most urgent first: what a block shows when several things fall in it.
_PRIORITY = "123456789V^F+."


@dataclass
class _Picture:
    lock: threading.Lock = field(default_factory=threading.Lock)
    width: int = 0
    height: int = 0
    sim_s: float | None = None
    burning: list[tuple[int, int]] = field(default_factory=list)
    burnt: int = 0
    incidents: list[dict[str, Any]] = field(default_factory=list)
    vehicles: dict[int, dict[str, Any]] = field(default_factory=dict)
    heard: bool = False


def render(p: _Picture, columns: int) -> str:
    """Draw one frame (north at the top) no wider than ``columns``."""
    width = p.width or max(
        [c[0] for v in p.vehicles.values() for c in [v.get("cell") or (0, 0)]] + [20]
    )
    height = p.height or width
    scale = max(1, -(-width // max(10, columns)))
    cols, rows = -(-width // scale), -(-height // scale)
    canvas = [["." for _ in range(cols)] for _ in range(rows)]

    def put(x: int, y: int, mark: str) -> None:
        if 0 <= x < width and 0 <= y < height:
            r, c = rows - 1 - y // scale, x // scale
            if _PRIORITY.index(mark) < _PRIORITY.index(canvas[r][c]):
                canvas[r][c] = mark

    for v in p.vehicles.values():
        for x, y in v.get("path") or []:
            put(x, y, "+")
    for inc in p.incidents:
        if inc["state"] not in ("out",):
            for x, y in inc["cells"]:
                put(x, y, "F")
    for x, y in p.burning:
        put(x, y, "^")
    for sysid, v in sorted(p.vehicles.items()):
        if v.get("cell"):
            put(v["cell"][0], v["cell"][1], str(sysid) if sysid < 10 else "V")
    lines = ["".join(r) for r in canvas]
    clock = "-" if p.sim_s is None else f"{p.sim_s:7.1f} s"
    live = [i for i in p.incidents if i["state"] not in ("out",)]
    lines.append(
        f"drill time {clock}   burning {len(p.burning)}   burnt {p.burnt}   "
        f"incidents {len(live)} open / {len(p.incidents)}   scale 1:{scale}"
    )
    for sysid, v in sorted(p.vehicles.items()):
        lines.append(
            f"  vehicle {sysid}: {v.get('link')} {v.get('mode')} "
            f"{'armed' if v.get('armed') else 'disarmed'} incident {v.get('incident') or '-'}"
        )
    lines.append("  legend: 1-9 vehicle  ^ burning  F incident  + path  . ground")
    return "\n".join(lines)


def watch(args: argparse.Namespace, options: Any, *, out: TextIO) -> int:
    from logs import PayloadError, decode, key, open_session, suffix_of

    picture = _Picture()

    def on_sample(sample: Any) -> None:
        suffix = suffix_of(args.site, str(sample.key_expr))
        try:
            obj = decode(suffix, bytes(sample.payload.to_bytes()))
        except PayloadError:
            return
        with picture.lock:
            picture.heard = True
            if suffix == "sim/world":
                picture.width, picture.height = obj["width"], obj["height"]
                picture.sim_s = obj["sim_s"]
                picture.burning = [(c[0], c[1]) for c in obj["burning"]]
                picture.burnt = obj.get("burnt_count", 0)
            elif suffix == "gcs/incidents":
                picture.incidents = obj["incidents"]
            elif suffix.startswith("gcs/vehicles/"):
                picture.vehicles[obj["sysid"]] = obj

    with open_session(options) as session:
        subs = [
            session.declare_subscriber(key(args.site, k), on_sample)
            for k in ("sim/world", "gcs/incidents", "gcs/vehicles/*")
        ]
        try:
            deadline = time.monotonic() + args.timeout
            while args.once and not picture.heard and time.monotonic() < deadline:
                time.sleep(0.05)
            if args.once and not picture.heard:
                from gcs.cli._args import fail

                return fail(f"nothing heard at site {args.site!r} within {args.timeout:g} s", 3)
            tty = out.isatty()
            while True:
                columns = shutil.get_terminal_size((100, 40)).columns - 1
                with picture.lock:
                    frame = render(picture, columns)
                if args.json:
                    with picture.lock:
                        frame = json.dumps(
                            {
                                "sim_s": picture.sim_s,
                                "burning": picture.burning,
                                "incidents": picture.incidents,
                                "vehicles": list(picture.vehicles.values()),
                            }
                        )
                out.write(("\x1b[H\x1b[2J" if tty else "") + frame + "\n")
                out.flush()
                if args.once:
                    return 0
                time.sleep(args.period)
        finally:
            for sub in subs:
                sub.undeclare()
