"""The drill's supervisor gives each child its own grace after SIGINT: a part that takes a
while to finish cleanly (the recorder draining its backlog and writing the summary) is not
killed half-way, and the others still stop promptly."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from gcs.cli._supervisor import Supervisor

# A child that, on SIGINT, takes a second to finish (as the recorder finishing its file).
SLOW_TO_FINISH = """
import signal, sys, threading, time
asked = threading.Event()
signal.signal(signal.SIGINT, lambda *_: asked.set())
print("ready", flush=True)
asked.wait()
time.sleep(1.0)
print("finished", flush=True)
"""


def _wait_ready(log: Path) -> None:
    deadline = time.monotonic() + 30
    while "ready" not in (log.read_text() if log.exists() else ""):
        assert time.monotonic() < deadline, "the child never started"
        time.sleep(0.05)


def test_a_child_with_a_longer_grace_finishes_cleanly(tmp_path: Path) -> None:
    with Supervisor(tmp_path, grace_s=0.2, command=(sys.executable, "-c", SLOW_TO_FINISH)) as sup:
        patient = sup.start("record", [], grace_s=10.0)
        hurried = sup.start("gcs", [])
        _wait_ready(patient.log_path)
        _wait_ready(hurried.log_path)
        began = time.monotonic()
        assert sup.stop(hurried) != 0  # SIGTERM after 0.2 s: cut short
        assert time.monotonic() - began < 5
        assert "finished" not in hurried.log_path.read_text()
        assert sup.stop(patient) == 0
        assert "finished" in patient.log_path.read_text()
    assert not patient.alive and not hurried.alive
