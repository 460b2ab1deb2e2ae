"""The README's drill command, run as a user runs it: every part its own process, joined by
Zenoh and MAVLink on loopback. It must end with every fire out and both vehicles home, write a
report with the issue's fields and a recording ``logs.info`` can read; a drill with two fires
and two vehicles must send each vehicle to the fire nearer to it by path."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from logs import free_tcp_endpoint, info
from planners import Grid, plan

ROOT = Path(__file__).resolve().parents[2]
TIMES = ("ignited_s", "first_alert_s", "dispatched_s", "mission_accepted_s", "arrived_s", "out_s")
# A bit faster than the bundled scenario's 30x, so the test stays well inside its budget.
SPEEDUP = "40"
BUDGET_S = 150.0


def _drill(out: Path, *extra: str) -> tuple[subprocess.CompletedProcess[str], dict[str, Any]]:
    report = out / "report.json"
    cmd = [
        sys.executable, "-m", "gcs.cli", "drill", "--out", str(out),
        "--listen", free_tcp_endpoint(), "--speedup", SPEEDUP, "--report", str(report),
        "--quiet", *extra,
    ]  # fmt: skip
    env = {**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    proc = subprocess.Popen(
        cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        start_new_session=True,
    )  # fmt: skip
    try:
        stdout, _ = proc.communicate(timeout=BUDGET_S)
    except subprocess.TimeoutExpired:
        # The drill stops its parts on SIGINT, as on Ctrl-C; nothing may stay behind.
        proc.send_signal(signal.SIGINT)
        try:
            stdout, _ = proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()  # its parts stop themselves once their supervisor is gone
            stdout, _ = proc.communicate()
        pytest.fail(f"the drill did not finish in {BUDGET_S} s:\n{stdout[-3000:]}")
    done = subprocess.CompletedProcess(cmd, proc.returncode, stdout, "")
    assert report.exists(), stdout[-3000:]
    return done, json.loads(report.read_text())


def _check_report(report: dict[str, Any], out: Path) -> None:
    assert report["outcome"], report
    assert report["incidents"], "no incident was reported"
    for incident in report["incidents"]:
        for name in TIMES:
            assert name in incident
        assert incident["state"] == "out", incident
        # Each time is drill seconds, in the order the mission lives them.
        got = [incident[n] for n in TIMES[1:]]
        assert all(isinstance(t, (int, float)) for t in got), incident
        assert got == sorted(got), incident
    summary = report["summary"]
    assert summary["all_out"] is True
    assert summary["burning_at_end"] == 0
    assert summary["incidents_out"] == summary["incidents"] == len(report["incidents"])
    assert summary["cells_extinguished"] > 0  # put out by the pumps, not burnt out
    assert summary["messages_recorded"] > 0
    recorded = info(summary["recording"])
    assert recorded.messages == summary["messages_recorded"]
    topics = {c.topic for c in recorded.channels}
    assert any(t.endswith("gcs/incidents") for t in topics), topics
    assert any("/gcs/mavlink/" in t for t in topics), topics


def test_the_readme_drill_puts_every_fire_out_and_brings_the_vehicles_home(
    tmp_path: Path,
) -> None:
    done, report = _drill(tmp_path / "run")
    assert done.returncode == 0, done.stdout[-3000:]
    _check_report(report, tmp_path / "run")


SCENARIO = """
name = "two-fires"
seed = 3
speedup = 30.0
duration_s = 3600.0
planner = "astar"

[map]
generate = { width = 40, height = 40, seed = 5, obstacle_density = 0.05 }
origin = [-35.363261, 149.165230]
cell_size_m = 10.0

[base]
cell = [2, 2]

[[vehicles]]
cell = [2, 2]

[[vehicles]]
cell = [37, 37]

[[ignitions]]
cell = [12, 10]
at_s = 5.0

[[ignitions]]
cell = [27, 29]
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


def test_two_fires_two_vehicles_each_takes_the_nearer_by_path(tmp_path: Path) -> None:
    scenario = tmp_path / "two.toml"
    scenario.write_text(SCENARIO)
    done, report = _drill(tmp_path / "run", "--scenario", str(scenario))
    assert done.returncode == 0, done.stdout[-3000:]
    _check_report(report, tmp_path / "run")
    grid = Grid.from_file(str(tmp_path / "run" / "forest.map"))
    starts = {1: (2, 2), 2: (37, 37)}
    fires = [(12, 10), (27, 29)]
    for fire in fires:
        # The vehicle the fire's first incident went to is the one nearer to it by path.
        first = min(
            (i for i in report["incidents"] if fire in [tuple(c) for c in i["cells"]]
             or (i["ignited_s"] is not None and _near(i, fire))),
            key=lambda i: i["dispatched_s"],
        )  # fmt: skip
        cost = {s: plan(grid, c, _free_near(grid, fire), planner="astar").cost
                for s, c in starts.items()}  # fmt: skip
        nearer = min(cost, key=lambda s: cost[s])
        assert first["vehicle"] == nearer, (fire, first, cost)


def _near(incident: dict[str, Any], cell: tuple[int, int]) -> bool:
    return any(max(abs(c[0] - cell[0]), abs(c[1] - cell[1])) <= 3 for c in incident["cells"])


def _free_near(grid: Grid, cell: tuple[int, int]) -> tuple[int, int]:
    ring = sorted(
        ((x, y) for x in range(cell[0] - 2, cell[0] + 3) for y in range(cell[1] - 2, cell[1] + 3)),
        key=lambda c: (max(abs(c[0] - cell[0]), abs(c[1] - cell[1])), c),
    )
    return next(c for c in ring if grid.in_bounds(c) and grid.is_free(c))
