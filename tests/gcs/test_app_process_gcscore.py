"""``fireline gcs`` as its own process: it says where it listens, serves over Zenoh, takes an
alert to a mission, and stops cleanly on SIGTERM."""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

from logs import ZenohOptions, free_tcp_endpoint, key, open_session
from tests.gcs._gcscore_harness import alert_payload

CHILD = Path(__file__).with_name("_gcscore_cli_child.py")


def read_line(proc: subprocess.Popen[str], timeout_s: float) -> str:
    assert proc.stdout is not None
    ready, _, _ = select.select([proc.stdout], [], [], timeout_s)
    assert ready, "fireline gcs printed nothing"
    line = proc.stdout.readline()
    if not line and proc.stderr is not None:
        raise AssertionError(f"fireline gcs ended: {proc.stderr.read()}")
    return line


def ask(session: object, verb: str, body: dict[str, object] | None = None) -> dict[str, object]:
    payload = json.dumps({"version": 1, **(body or {})}).encode()
    for reply in session.get(key("proc", f"gcs/cmd/{verb}"), payload=payload, timeout=5.0):  # type: ignore[attr-defined]
        if reply.ok is not None:
            out: dict[str, object] = json.loads(reply.ok.payload.to_bytes())
            return out
    raise AssertionError(f"no reply to {verb}")


def test_the_process_serves_and_stops_on_sigterm(tmp_path: Path) -> None:
    grid = tmp_path / "forest.txt"
    grid.write_text("\n".join(["." * 20] * 8) + "\n")
    endpoint = free_tcp_endpoint()
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([os.getcwd(), os.environ.get("PYTHONPATH", "")]),
    }
    proc = subprocess.Popen(
        [sys.executable, str(CHILD), "gcs", "--site", "proc", "--map", str(grid),
         "--origin=-35.36,149.16", "--cell-size", "5", "--vehicle", "fake:1",
         "--listen", endpoint, "--extinguish-s", "1", "--check-s", "0.5",
         "--log-level", "WARNING"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
    )  # fmt: skip
    try:
        line = read_line(proc, 20.0)
        assert line.startswith(f"ground control: site proc, listening on {endpoint}, 1 vehicle")
        with open_session(ZenohOptions(site="proc", connect=(endpoint,))) as session:
            status = ask(session, "status")
            assert status["ok"] is True
            session.put(key("proc", "wsan/alerts/15/4"), alert_payload(15, 4))
            deadline = time.monotonic() + 15
            state = None
            while time.monotonic() < deadline and state != "out":
                incidents = ask(session, "incidents")["result"]["incidents"]  # type: ignore[index]
                state = incidents[0]["state"] if incidents else None
                time.sleep(0.1)
            assert state == "out"
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=15) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        assert proc.stdout is not None
        assert proc.stderr is not None
        proc.stdout.close()
        proc.stderr.close()
