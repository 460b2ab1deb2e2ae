"""Ground control (``fireline gcs``, its own process) killed with SIGKILL mid-drill and started
again with its ``--state`` file: it recovers its incidents (same ids, same fires), and an alert
published while it was down is not lost, because the sensor side repeats every alert until
ground control acknowledges it (the simulator's repeat is tested in
tests/sitl_bridge/test_sim_process.py::test_alerts_repeat_until_ground_control_acknowledges;
here the test repeats as the simulator does)."""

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

SITE = "gkill"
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


def test_a_killed_ground_control_recovers_its_fires_and_misses_no_alert(tmp_path: Path) -> None:
    grid = tmp_path / "forest.txt"
    grid.write_text("\n".join(["." * 20] * 8) + "\n")
    state = tmp_path / "gcs.json"
    endpoint = free_tcp_endpoint()

    def gcs() -> subprocess.Popen[bytes]:
        return subprocess.Popen(
            [sys.executable, str(CHILD), "gcs", "--site", SITE, "--map", str(grid),
             "--origin=-35.36,149.16", "--cell-size", "5", "--vehicle", "fake:1",
             "--listen", endpoint, "--state", str(state), "--extinguish-s", "600",
             "--log-level", "WARNING"],
            env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip

    proc = gcs()
    try:
        with open_session(ZenohOptions(site=SITE, mode="client", connect=(endpoint,))) as s:

            def incidents() -> list[dict[str, Any]] | None:
                body = json.dumps({"version": 1}).encode()
                try:
                    replies = list(s.get(key(SITE, "gcs/cmd/incidents"), payload=body, timeout=2))
                except Exception:  # ground control is down: no answer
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
            before = _until(lambda: (alert(15, 4, 0), incidents())[1], 30, "first alert lost")
            _until(lambda: state.exists() and "F1" in state.read_text(), 20, "no state saved")
            proc.send_signal(signal.SIGKILL)
            proc.wait(timeout=10)
            # A new fire while ground control is down: its node alerts, and repeats.
            seq = [0]

            def repeat() -> list[dict[str, Any]] | None:
                alert(3, 6, seq[0])
                seq[0] += 1
                got = incidents()
                return got if got is not None and len(got) >= 2 else None

            alert(3, 6, 0)
            time.sleep(0.5)
            proc = gcs()
            after = _until(repeat, 90, "the alert sent while ground control was down was lost")
            by_id = {i["id"]: sorted(tuple(c) for c in i["cells"]) for i in after}
            assert by_id["F1"] == sorted(tuple(c) for c in before[0]["cells"])  # recovered
            assert sorted(by_id.values()) == [[(3, 6)], [(15, 4)]], after  # nothing twice
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait(timeout=10)
