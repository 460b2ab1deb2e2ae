"""Stopping a drill from outside: SIGTERM as cleanly as Ctrl-C, Ctrl-C even when the drill was
started with SIGINT ignored, and no part left running when the drill itself is killed."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from logs import free_tcp_endpoint, read_messages

ROOT = Path(__file__).resolve().parents[2]
PARTS = 4  # the recorder, the simulator, one rover, ground control
SCENARIO = """
name = "signals"
speedup = 20.0
duration_s = 100000.0
[map]
generate = { width = 30, height = 20, seed = 3, obstacle_density = 0.05 }
cell_size_m = 10.0
[base]
cell = [2, 2]
[[vehicles]]
cell = [2, 2]
# Far in the future: the drill runs until it is stopped.
[[ignitions]]
cell = [25, 15]
at_s = 90000.0
"""
# A drill started as a background job of a shell without job control: SIGINT ignored.
SIGINT_IGNORED = (
    "import runpy, signal, sys; signal.signal(signal.SIGINT, signal.SIG_IGN); "
    "sys.argv[0] = 'fireline'; runpy.run_module('gcs.cli', run_name='__main__')"
)


def _children(pid: int) -> set[int]:
    found = set()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        # The command name (field 2) may hold spaces; the parent's PID follows the state.
        if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
            found.add(int(entry.name))
    return found


def _alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


class Drills:
    """Drills started by a test, each with the PIDs of its parts; none outlives the test."""

    def __init__(self, tmp_path: Path) -> None:
        self.tmp_path = tmp_path
        self.started: list[tuple[subprocess.Popen[str], set[int]]] = []

    def start(self, *, sigint_ignored: bool = False) -> tuple[subprocess.Popen[str], Path]:
        """A drill, returned once all its parts run, and its run folder."""
        scenario = self.tmp_path / "s.toml"
        scenario.write_text(SCENARIO)
        out = self.tmp_path / "run"
        head = ["-c", SIGINT_IGNORED] if sigint_ignored else ["-m", "gcs.cli"]
        argv = ["drill", "--scenario", str(scenario), "--out", str(out), "--quiet"]
        proc = subprocess.Popen(
            [sys.executable, *head, *argv, "--listen", free_tcp_endpoint()],
            cwd=ROOT,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        parts: set[int] = set()
        self.started.append((proc, parts))
        deadline = time.monotonic() + 60
        while len(parts) < PARTS:
            assert proc.poll() is None, proc.communicate()[0]
            assert time.monotonic() < deadline, f"the drill started {len(parts)} parts"
            parts |= _children(proc.pid)
            time.sleep(0.2)
        return proc, out

    def parts(self, proc: subprocess.Popen[str]) -> set[int]:
        return next(parts for p, parts in self.started if p is proc)

    def clean_up(self) -> None:
        for proc, parts in self.started:
            if proc.poll() is None:
                proc.kill()
                proc.communicate()
            for pid in parts:
                if _alive(pid):
                    os.kill(pid, signal.SIGKILL)


@pytest.fixture
def drills(tmp_path: Path) -> Iterator[Drills]:
    d = Drills(tmp_path)
    try:
        yield d
    finally:
        d.clean_up()


def _stopped(proc: subprocess.Popen[str], sig: signal.Signals) -> str:
    time.sleep(1.0)  # past ground control's start, so that its clean stop is what is tested
    proc.send_signal(sig)
    try:
        return proc.communicate(timeout=60)[0]
    except subprocess.TimeoutExpired:
        pytest.fail(f"the drill did not stop on {sig.name}")


def test_sigterm_stops_a_drill_as_ctrl_c_does(drills: Drills) -> None:
    proc, out = drills.start()
    output = _stopped(proc, signal.SIGTERM)
    assert proc.returncode == 128 + signal.SIGTERM, output
    assert json.loads((out / "report.json").read_text())["outcome"] == "interrupted"
    # The recorder finished its file: the reader reads it to the end.
    assert sum(1 for _ in read_messages(out / "drill.mcap")) > 0


def test_ctrl_c_stops_a_drill_started_with_sigint_ignored(drills: Drills) -> None:
    proc, out = drills.start(sigint_ignored=True)
    output = _stopped(proc, signal.SIGINT)
    assert proc.returncode == 130, output
    assert json.loads((out / "report.json").read_text())["outcome"] == "interrupted"


def test_parts_stop_when_the_drill_is_killed(drills: Drills) -> None:
    proc, out = drills.start()
    parts = drills.parts(proc)
    time.sleep(1.0)
    proc.kill()
    proc.communicate()
    deadline = time.monotonic() + 30
    while any(_alive(pid) for pid in parts) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not [pid for pid in parts if _alive(pid)], "parts outlived their drill"
    # Each stopped cleanly, the recorder too: its file reads back to the end.
    assert sum(1 for _ in read_messages(out / "drill.mcap")) > 0
