"""``fireline drill --router`` against a separately started ``fireline router``, with signed
sensor alerts (``--alert-keys``): the drill and every part are Zenoh clients of that router (the
drill listens nowhere), the simulator signs each node's alerts and ground control verifies them.

The test joins the same router as an outsider who knows the alert format but not the keys and
publishes an alert for a trap cell far from the fire: ground control refuses it as forged
(counted in ``gcs/cmd/status``), no incident is opened for it, and the real fire is put out."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from logs import ZenohOptions, free_tcp_endpoint, key, open_session, sign_alert
from tests.gcs._gcscore_harness import alert_payload

ROOT = Path(__file__).resolve().parents[2]
SITE = "routed"
FIRE = (14, 12)
TRAP = (30, 33)  # far from the fire and the base: only a forgery would report it
BUDGET_S = 150.0
ENV = {**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}

SCENARIO = f"""
name = "routed"
seed = 4
speedup = 40.0
duration_s = 3600.0
planner = "astar"

[map]
generate = {{ width = 36, height = 36, seed = 5, obstacle_density = 0.05 }}
origin = [-35.363261, 149.165230]
cell_size_m = 10.0

[base]
cell = [4, 4]

[[vehicles]]
cell = [4, 4]

[[ignitions]]
cell = [{FIRE[0]}, {FIRE[1]}]
at_s = 5.0

[wind]
speed_m_s = 1.0
from_deg = 225.0

[fire]
step_s = 180.0
burn_time_s = 180.0

[pump]
reach_m = 60.0
extinguish_time_s = 5.0
pumping_s = 190.0
"""


def _stop(proc: subprocess.Popen[str]) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@pytest.fixture
def router() -> Iterator[str]:
    endpoint = free_tcp_endpoint()
    proc = subprocess.Popen(
        [sys.executable, "-m", "gcs.cli", "router", "--listen", endpoint],
        cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    try:
        assert proc.stdout is not None
        assert "router listening on" in proc.stdout.readline()
        yield endpoint
    finally:
        _stop(proc)
        if proc.stdout is not None:
            proc.stdout.close()


def _status(session: Any) -> dict[str, Any] | None:
    replies = session.get(
        key(SITE, "gcs/cmd/status"), payload=json.dumps({"version": 1}).encode(), timeout=2.0
    )
    for reply in replies:
        if reply.ok is not None:
            out: dict[str, Any] = json.loads(reply.ok.payload.to_bytes())
            return out
    return None


def test_a_drill_through_a_router_with_signed_alerts_refuses_a_forgery(
    tmp_path: Path, router: str
) -> None:
    keys = tmp_path / "nodes.json"
    keys.write_text(json.dumps({"site": bytes(range(7, 39)).hex()}))
    keys.chmod(0o600)
    scenario = tmp_path / "routed.toml"
    scenario.write_text(SCENARIO)
    out = tmp_path / "run"
    drill = subprocess.Popen(
        [sys.executable, "-m", "gcs.cli", "drill", "--scenario", str(scenario), "--out", str(out),
         "--site", SITE, "--router", router, "--alert-keys", str(keys), "--quiet"],
        cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        start_new_session=True,
    )  # fmt: skip
    began = time.monotonic()
    try:
        client = ZenohOptions(site=SITE, mode="client", connect=(router,), connect_timeout_s=5.0)
        with open_session(client) as session:
            status = None
            while time.monotonic() - began < BUDGET_S and drill.poll() is None:
                status = _status(session)
                if status and status.get("ok"):
                    break
                time.sleep(0.5)
            assert status and status.get("ok"), "ground control never answered via the router"
            trap = json.loads(alert_payload(*TRAP))
            forged = sign_alert(trap, key_id="site", secret=bytes(32))
            forged_count = 0
            while time.monotonic() - began < BUDGET_S and drill.poll() is None:
                session.put(
                    key(SITE, f"wsan/alerts/{TRAP[0]}/{TRAP[1]}"), json.dumps(forged).encode()
                )
                status = _status(session)
                if status and status.get("ok"):
                    forged_count = status["result"]["alerts"].get("forged", 0)
                    if forged_count:
                        break
                time.sleep(0.5)
            assert forged_count >= 1, status
        stdout, _ = drill.communicate(timeout=max(1.0, BUDGET_S - (time.monotonic() - began)))
    except subprocess.TimeoutExpired:
        _stop(drill)
        pytest.fail(f"the drill did not finish in {BUDGET_S} s")
    finally:
        _stop(drill)
    assert drill.returncode == 0, stdout[-3000:]
    assert f"through the router at {router}, the parts join as clients" in stdout
    report = json.loads((out / "report.json").read_text())
    assert report["summary"]["all_out"] is True, report
    cells = {tuple(c) for i in report["incidents"] for c in i["cells"]}
    assert TRAP not in cells and cells, report["incidents"]
    # The simulator's alerts were signed and accepted: the fire got an incident that went out.
    assert all(i["state"] == "out" for i in report["incidents"]), report["incidents"]
    for part in ("sim", "gcs", "record", "sitl0"):
        log = (out / "logs" / f"{part}.log").read_text()
        assert "Traceback" not in log, log[-2000:]


def _run(*argv: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "gcs.cli", "drill", *argv],
        cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=60,
    )  # fmt: skip


def test_drill_network_and_key_options_are_checked_before_anything_starts(
    tmp_path: Path,
) -> None:
    out = tmp_path / "run"
    both = _run("--router", free_tcp_endpoint(), "--listen", free_tcp_endpoint(), "--out", str(out))
    assert both.returncode == 1 and "give one of them" in both.stderr
    loose = tmp_path / "nodes.json"
    loose.write_text(json.dumps({"site": "00" * 32}))
    loose.chmod(0o644)
    bad = _run("--alert-keys", str(loose), "--out", str(out), "--listen", free_tcp_endpoint())
    assert bad.returncode == 1 and "chmod 600" in bad.stderr
    assert not (out / "logs").exists()  # no part was started
    nobody = free_tcp_endpoint()
    gone = _run("--router", nobody, "--out", str(out), "--quiet")
    assert gone.returncode == 1 and f"cannot reach the router at {nobody}" in gone.stderr
    assert not (out / "logs").exists()
