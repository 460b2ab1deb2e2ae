"""An operator's probe, run as its own process: ignite a cell, follow it to an accepted mission.

Joins Zenoh as a client of one router only (``--connect``), waits for the simulator's
``sim/cmd/ignite`` to answer, strikes the match, and prints one JSON line with what it saw:
the first alert, the first incident with that cell, and the moment ground control reported the
incident ``en_route`` (the rover accepted the mission). Exit 0 when all three came in time.
"""

from __future__ import annotations

import argparse
import json
import sys
import threading
import time

from logs import ZenohOptions, decode, key, open_session, suffix_of

AFTER_ACCEPTED = ("en_route", "extinguishing", "out")


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--connect", required=True)
    p.add_argument("--site", required=True)
    p.add_argument("--cell", required=True)
    p.add_argument("--timeout", type=float, default=60.0)
    args = p.parse_args()
    cell = [int(v) for v in args.cell.split(",")]
    seen: dict[str, float] = {}
    lock = threading.Lock()
    start = time.monotonic()
    done = threading.Event()

    def on_alert(sample: object) -> None:
        with lock:
            seen.setdefault("alert_s", time.monotonic() - start)

    def on_incidents(sample: object) -> None:
        suffix = suffix_of(args.site, str(sample.key_expr))  # type: ignore[attr-defined]
        obj = decode(suffix, bytes(sample.payload.to_bytes()))  # type: ignore[attr-defined]
        for inc in obj["incidents"]:
            with lock:
                seen.setdefault("incident_s", time.monotonic() - start)
                if inc["state"] in AFTER_ACCEPTED and inc.get("vehicle") is not None:
                    seen.setdefault("accepted_s", time.monotonic() - start)
                    seen.setdefault("vehicle", inc["vehicle"])
                    done.set()

    options = ZenohOptions(site=args.site, mode="client", connect=(args.connect,))
    with open_session(options) as session:
        subs = [
            session.declare_subscriber(key(args.site, "wsan/alerts/**"), on_alert),
            session.declare_subscriber(key(args.site, "gcs/incidents"), on_incidents),
        ]
        request = json.dumps({"version": 1, "cells": [cell]}).encode()
        deadline = start + args.timeout
        ignited = False
        asked = start
        while not ignited and time.monotonic() < deadline:
            # The alert can overtake the reply: the ignition counts from the request.
            asked = time.monotonic()
            for reply in session.get(key(args.site, "sim/cmd/ignite"), payload=request, timeout=2):
                if reply.ok is not None:
                    ignited = bool(json.loads(bytes(reply.ok.payload.to_bytes())).get("ok"))
            if not ignited:
                time.sleep(0.3)
        if ignited:
            seen["ignited_s"] = asked - start
            done.wait(max(0.0, deadline - time.monotonic()))
        for s in subs:
            s.undeclare()
    with lock:
        print(json.dumps(seen), flush=True)
        ok = all(k in seen for k in ("ignited_s", "alert_s", "incident_s", "accepted_s"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
