"""Stopping a drill from outside: SIGTERM as cleanly as Ctrl-C, Ctrl-C even when the drill was
started with SIGINT ignored, and no part left running when the drill itself is killed."""

from __future__ import annotations

import json
import signal
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from logs import read_messages
from tests.gcs._drill_harness import Drills, alive, drills_in

# A drill started as a background job of a shell without job control: SIGINT ignored.
SIGINT_IGNORED = (
    "import runpy, signal, sys; signal.signal(signal.SIGINT, signal.SIG_IGN); "
    "sys.argv[0] = 'fireline'; runpy.run_module('gcs.cli', run_name='__main__')"
)


@pytest.fixture
def drills(tmp_path: Path) -> Iterator[Drills]:
    with drills_in(tmp_path, name="signals", vehicles=1) as d:
        yield d


def _stopped(proc: subprocess.Popen[str], sig: signal.Signals) -> str:
    time.sleep(1.0)  # past ground control's start, so that its clean stop is what is tested
    proc.send_signal(sig)
    try:
        return proc.communicate(timeout=60)[0]
    except subprocess.TimeoutExpired:
        pytest.fail(f"the drill did not stop on {sig.name}")


def test_sigterm_stops_a_drill_as_ctrl_c_does(drills: Drills) -> None:
    proc, _, out = drills.start()
    output = _stopped(proc, signal.SIGTERM)
    assert proc.returncode == 128 + signal.SIGTERM, output
    assert json.loads((out / "report.json").read_text())["outcome"] == "interrupted"
    # The recorder finished its file: the reader reads it to the end.
    assert sum(1 for _ in read_messages(out / "drill.mcap")) > 0


def test_ctrl_c_stops_a_drill_started_with_sigint_ignored(drills: Drills) -> None:
    proc, _, out = drills.start(head=("-c", SIGINT_IGNORED))
    output = _stopped(proc, signal.SIGINT)
    assert proc.returncode == 130, output
    assert json.loads((out / "report.json").read_text())["outcome"] == "interrupted"


def test_parts_stop_when_the_drill_is_killed(drills: Drills) -> None:
    proc, parts, out = drills.start()
    time.sleep(1.0)
    proc.kill()
    proc.communicate()
    deadline = time.monotonic() + 30
    while any(alive(pid) for pid in parts) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not [pid for pid in parts if alive(pid)], "parts outlived their drill"
    # Each stopped cleanly, the recorder too: its file reads back to the end.
    assert sum(1 for _ in read_messages(out / "drill.mcap")) > 0
