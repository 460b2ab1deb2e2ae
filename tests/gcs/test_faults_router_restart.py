"""A Zenoh router (``fireline router``) between the sensor side and ground control, killed with
SIGKILL and started again on its endpoint: both sides reconnect, alerts flow again, and the
sensor side's repeats of an alert sent before the restart are duplicates of the one incident,
not a second one."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from logs import ZenohOptions, free_tcp_endpoint, key, open_session
from tests.gcs._gcscore_harness import alert_payload

SITE = "rrestart"
CHILD = Path(__file__).with_name("_gcscore_cli_child.py")
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([os.getcwd(), os.environ.get("PYTHONPATH", "")])}


def _until(what: Callable[[], Any], timeout_s: float, why: str) -> Any:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        got = what()
        if got:
            return got
        time.sleep(0.1)
    raise AssertionError(f"timed out after {timeout_s} s: {why}")


def _stop(proc: subprocess.Popen[bytes]) -> None:
    if proc.poll() is None:
        proc.kill()
    proc.wait(timeout=10)


def test_a_restarted_router_loses_no_alert_and_makes_no_second_incident(tmp_path: Path) -> None:
    grid = tmp_path / "forest.txt"
    grid.write_text("\n".join(["." * 20] * 8) + "\n")
    router_at = free_tcp_endpoint()

    def router() -> subprocess.Popen[bytes]:
        return subprocess.Popen([sys.executable, "-m", "gcs.cli", "router", "--listen", router_at],
                                env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip

    rtr = router()
    gcs = subprocess.Popen(
        [sys.executable, str(CHILD), "gcs", "--site", SITE, "--map", str(grid),
         "--origin=-35.36,149.16", "--cell-size", "5", "--vehicle", "fake:1",
         "--connect", router_at, "--extinguish-s", "600", "--log-level", "WARNING"],
        env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    try:
        # The sensor side and the operator: one client session through the router.
        with open_session(ZenohOptions(site=SITE, mode="client", connect=(router_at,))) as s:

            def incidents() -> list[dict[str, Any]] | None:
                body = json.dumps({"version": 1}).encode()
                try:
                    replies = list(s.get(key(SITE, "gcs/cmd/incidents"), payload=body, timeout=2))
                except Exception:  # the router is down: no answer yet
                    return None
                for r in replies:
                    if r.ok is not None:
                        out: list[dict[str, Any]] = json.loads(r.ok.payload.to_bytes())["result"][
                            "incidents"
                        ]
                        return out
                return None

            def alert(x: int, y: int, seq: int) -> None:
                s.put(key(SITE, f"wsan/alerts/{x}/{y}"), alert_payload(x, y, seq=seq))

            _until(lambda: incidents() is not None, 60, "ground control never answered")
            _until(lambda: (alert(15, 4, 0), incidents())[1], 30, "the first alert was lost")
            rtr.send_signal(signal.SIGKILL)
            rtr.wait(timeout=10)
            alert(15, 4, 1)  # a repeat while the router is down goes nowhere
            time.sleep(1.0)
            rtr = router()
            # The sensor side repeats its unacknowledged alert; a new fire starts meanwhile.
            seq = [2]

            def after() -> list[dict[str, Any]] | None:
                alert(15, 4, seq[0])
                alert(3, 6, 0)
                seq[0] += 1
                got = incidents()
                return got if got is not None and len(got) >= 2 else None

            got = _until(after, 60, "alerts did not resume after the router restart")
            time.sleep(1.0)
            final = incidents()
            assert final is not None
            cells = sorted(tuple(c) for i in final for c in i["cells"])
            assert cells == [(3, 6), (15, 4)], final  # one incident per fire, none twice
            assert len(got) == 2
    finally:
        _stop(gcs)
        _stop(rtr)
