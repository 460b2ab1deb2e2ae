"""The operator's commands against a drill in progress, as an operator types them in another
terminal: ignite, dispatch, recall, status; the effect is read back from the report and the
recording."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

from logs import free_tcp_endpoint, read_messages

SCENARIO = """
name = "operator"
speedup = 20.0
duration_s = 100000.0
[map]
generate = { width = 40, height = 30, seed = 5, obstacle_density = 0.05 }
cell_size_m = 10.0
[base]
cell = [3, 3]
[[vehicles]]
cell = [3, 3]
[[vehicles]]
cell = [5, 3]
# Far in the future: the drill waits for the operator instead of ending at once.
[[ignitions]]
cell = [35, 25]
at_s = 90000.0
[fire]
step_s = 600.0
burn_time_s = 600.0
"""


def fireline(*args: str, timeout: float = 30.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "gcs.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def test_ignite_dispatch_recall_during_a_drill(tmp_path: Path) -> None:
    (tmp_path / "s.toml").write_text(SCENARIO)
    endpoint = free_tcp_endpoint()
    out = tmp_path / "run"
    drill = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "gcs.cli",
            "drill",
            "--scenario",
            str(tmp_path / "s.toml"),
            "--out",
            str(out),
            "--listen",
            endpoint,
            "--quiet",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    connect = ("--connect", endpoint)
    try:
        # Wait until ground control answers with both vehicles linked.
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            status = fireline("status", *connect, "--json", "--timeout", "2")
            if status.returncode == 0:
                vehicles = json.loads(status.stdout)["result"]["vehicles"]
                if len(vehicles) == 2 and all(v["link"] == "ok" for v in vehicles.values()):
                    break
            assert drill.poll() is None, drill.communicate()[0]
            time.sleep(0.5)
        else:
            raise AssertionError("the drill never became ready")

        assert fireline("ignite", "20,15", *connect).returncode == 0
        deadline = time.monotonic() + 60
        incident = None
        while time.monotonic() < deadline and incident is None:
            listed = json.loads(fireline("incidents", *connect, "--json").stdout)["result"]
            incident = next(iter(listed["incidents"]), None)
            time.sleep(0.3)
        assert incident is not None, "the ignition never became an incident"

        sent = fireline("dispatch", "2", incident["id"], *connect, "--json")
        assert sent.returncode == 0, sent.stdout + sent.stderr
        assert json.loads(sent.stdout)["result"]["vehicle"] == 2
        recalled = fireline("recall", "2", *connect, "--json")
        assert recalled.returncode == 0, recalled.stdout + recalled.stderr
        vehicles = json.loads(fireline("vehicles", *connect, "--json").stdout)["result"]
        assert {v["sysid"]: v["recalled"] for v in vehicles["vehicles"]}[2] is True

        # Bad input says what is wrong.
        unknown = fireline("recall", "9", *connect)
        assert unknown.returncode == 1 and "9" in unknown.stderr
        outside = fireline("ignite", "400,15", *connect)
        assert outside.returncode == 1 and "400" in outside.stderr
        time.sleep(1.0)
    finally:
        drill.send_signal(signal.SIGINT)
        try:
            output = drill.communicate(timeout=60)[0]
        except subprocess.TimeoutExpired:
            drill.kill()  # its parts stop themselves once their supervisor is gone
            output = drill.communicate()[0]
    assert drill.returncode == 130, output

    report = json.loads((out / "report.json").read_text())
    assert report["outcome"] == "interrupted"
    assert [i["id"] for i in report["incidents"]] == [incident["id"]]
    assert report["incidents"][0]["dispatched_s"] is not None
    # The recording holds the whole story: the incident given to vehicle 2, then vehicle 2
    # recalled.
    assigned = recalled_seen = False
    for msg in read_messages(out / "drill.mcap"):
        if msg.channel.topic.endswith("/gcs/incidents"):
            assigned |= any(i.get("vehicle") == 2 for i in json.loads(msg.data)["incidents"])
        if msg.channel.topic.endswith("/gcs/vehicles/2"):
            recalled_seen |= json.loads(msg.data).get("recalled") is True
    assert assigned and recalled_seen
