"""A vehicle process (``fireline sitl``) killed with SIGKILL mid-mission and started again on
its port: ground control (``fireline gcs``, its own process) marks it lost on
``gcs/vehicles/<sysid>``, then, when it answers again, reads its mission back, finds it gone
(the restarted vehicle holds none), uploads it again and the fire is still put out. Everything is
observed over Zenoh, as an operator would."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from logs import ZenohOptions, free_tcp_endpoint, key, open_session
from tests.gcs._gcscore_harness import alert_payload

SITE = "vkill"
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([os.getcwd(), os.environ.get("PYTHONPATH", "")])}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _start(args: list[str], log: Path) -> subprocess.Popen[bytes]:
    with open(log, "ab") as out:
        return subprocess.Popen([sys.executable, "-m", "gcs.cli", *args], env=ENV,
                                stdout=out, stderr=subprocess.STDOUT)  # fmt: skip


def _stop(proc: subprocess.Popen[bytes]) -> None:
    if proc.poll() is None:
        proc.kill()
    proc.wait(timeout=10)


def _until(what: Callable[[], Any], timeout_s: float, why: str) -> Any:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        got = what()
        if got:
            return got
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout_s} s: {why}")


def test_a_killed_vehicle_is_marked_lost_then_resynchronised(tmp_path: Path) -> None:
    grid = tmp_path / "forest.txt"
    grid.write_text("\n".join(["." * 60] * 6) + "\n")
    geo = ["--map", str(grid), "--origin=-35.36,149.16", "--cell-size", "5"]
    port = _free_port()
    sitl_args = ["sitl", *geo, "--port", str(port), "--no-zenoh", "--speedup", "8",
                 "--arming-delay", "0.5"]  # fmt: skip
    endpoint = free_tcp_endpoint()
    sitl = _start(sitl_args, tmp_path / "sitl.log")
    gcs = _start(["gcs", *geo, "--site", SITE, "--vehicle", f"tcp:127.0.0.1:{port}",
                  "--listen", endpoint, "--extinguish-s", "2", "--log-level", "INFO"],
                 tmp_path / "gcs.log")  # fmt: skip
    links: list[str] = []
    incidents: list[dict[str, Any]] = []
    try:
        with open_session(ZenohOptions(site=SITE, connect=(endpoint,))) as session:
            session.declare_subscriber(
                key(SITE, "gcs/vehicles/1"),
                lambda s: links.append(json.loads(s.payload.to_bytes())["link"]),
            )
            session.declare_subscriber(
                key(SITE, "gcs/incidents"),
                lambda s: incidents.append(json.loads(s.payload.to_bytes())),
            )

            def link_now() -> str | None:
                body = json.dumps({"version": 1}).encode()
                for r in session.get(key(SITE, "gcs/cmd/vehicles"), payload=body, timeout=5.0):
                    if r.ok is not None:
                        found = json.loads(r.ok.payload.to_bytes())["result"]["vehicles"]
                        return str(found[0]["link"]) if found else None
                return None

            _until(lambda: link_now() == "ok", 60, "the vehicle never came up")

            def state() -> str | None:
                if not incidents or not incidents[-1]["incidents"]:
                    return None
                return str(incidents[-1]["incidents"][0]["state"])

            # A fire 250 m down the strip: a long drive, time to kill the vehicle on the way.
            _until(lambda: (session.put(key(SITE, "wsan/alerts/55/3"), alert_payload(55, 3)),
                            state() == "en_route")[1], 40, "never dispatched")  # fmt: skip
            time.sleep(1.0)
            sitl.send_signal(signal.SIGKILL)
            sitl.wait(timeout=10)
            links.clear()
            _until(lambda: "lost" in links, 30, "the killed vehicle was never marked lost")
            sitl = _start(
                sitl_args, tmp_path / "sitl.log"
            )  # the same vehicle, rebooted: no mission, disarmed
            _until(lambda: "ok" in links[links.index("lost") :], 40, "never reconnected")
            # The fire is not forgotten: it is driven to and put out by the restarted vehicle.
            _until(lambda: state() == "out", 120, "the fire was not put out after the restart")
            assert len(incidents[-1]["incidents"]) == 1  # no second incident for the same fire
    except AssertionError:
        print(
            (tmp_path / "gcs.log").read_text()[-3000:], (tmp_path / "sitl.log").read_text()[-2000:]
        )
        raise
    finally:
        _stop(gcs)
        _stop(sitl)
