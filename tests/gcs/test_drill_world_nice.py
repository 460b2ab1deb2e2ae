"""``fireline drill --world-nice N``: the simulated world (the simulator, every rover) runs N
steps of CPU priority below ground control and the recorder, every thread of it and, where the
kernel shares the CPU by session (autogroup), its session too; bad values are refused before
anything starts. Real processes, read back from /proc."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from gcs.cli._args import EXIT_BAD_INPUT
from gcs.cli._drill import WORLD_NICE
from gcs.cli._supervisor import Supervisor, autogroup_nice, lower_priority
from tests.gcs._drill_harness import ROOT, Drills, drills_in

# A child with three threads besides its main one, all started before it is lowered.
THREADED = """
import sys, threading
for _ in range(3):
    threading.Thread(target=sys.stdin.read, daemon=True).start()
print("ready", flush=True)
sys.stdin.read()
"""
AUTOGROUP = Path("/proc/sys/kernel/sched_autogroup_enabled")


def _autogroup_on() -> bool:
    try:
        return AUTOGROUP.read_text().strip() == "1"
    except OSError:
        return False


def _thread_nices(pid: int) -> list[int]:
    """The nice value of every thread of ``pid`` (field 19 of each task's stat)."""
    out = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        fields = (task / "stat").read_text().rsplit(")", 1)[1].split()
        out.append(int(fields[16]))
    return out


OWN_NICE = os.getpriority(os.PRIO_PROCESS, 0)
OWN_GROUP = autogroup_nice(os.getpid()) or 0


def test_lower_priority_reaches_every_thread_and_the_session() -> None:
    child = subprocess.Popen(
        [sys.executable, "-c", THREADED],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        start_new_session=True,
    )
    try:
        assert child.stdout is not None
        assert child.stdout.readline() == b"ready\n"
        assert len(_thread_nices(child.pid)) == 4
        lower_priority(child.pid, 5)
        assert _thread_nices(child.pid) == [min(19, OWN_NICE + 5)] * 4
        if _autogroup_on():
            assert autogroup_nice(child.pid) == min(19, OWN_GROUP + 5)
        # Lowered by more than the least priority there is: nice 19, not an error.
        lower_priority(child.pid, 30)
        assert _thread_nices(child.pid) == [19] * 4
    finally:
        child.kill()
        child.communicate()


def test_the_supervisor_refuses_to_raise_a_priority(tmp_path: Path) -> None:
    with Supervisor(tmp_path, command=(sys.executable, "-c", THREADED)) as sup:
        for bad in (-1, 20):
            with pytest.raises(ValueError, match="only ever lowered"):
                sup.start("sim", [], nice=bad)
        assert sup.children == []


@pytest.fixture
def drills(tmp_path: Path) -> Iterator[Drills]:
    with drills_in(tmp_path, name="nice", vehicles=2) as d:
        yield d


@pytest.mark.parametrize(
    ("extra", "lowered"), [(("--world-nice", "7"), 7), ((), WORLD_NICE)], ids=["7", "default"]
)
def test_the_world_runs_below_ground_control(
    drills: Drills, extra: tuple[str, ...], lowered: int
) -> None:
    proc, parts, _ = drills.start(*extra)
    assert sorted(parts.values()) == ["gcs", "record", "sim", "sitl", "sitl"]
    seen = {}
    for pid, name in parts.items():
        world = name in ("sim", "sitl")
        want = min(19, OWN_NICE + lowered) if world else OWN_NICE
        nices = set(_thread_nices(pid))
        assert nices == {want}, f"{name}: threads at nice {nices}, not {want}"
        if _autogroup_on():
            group = min(19, OWN_GROUP + lowered) if world else OWN_GROUP
            assert autogroup_nice(pid) == group, name
        seen[name] = want
    # The drill itself (its router, the observer) keeps the priority it was started with.
    assert set(_thread_nices(proc.pid)) == {OWN_NICE}
    assert seen["sim"] > seen["gcs"] or lowered == 0


@pytest.mark.parametrize(
    ("value", "code", "says"),
    [
        ("-1", EXIT_BAD_INPUT, "--world-nice -1 must be 0..19"),
        ("20", EXIT_BAD_INPUT, "--world-nice 20 must be 0..19"),
        ("lots", 2, "invalid int value: 'lots'"),
    ],
)
def test_bad_world_nice_is_refused_before_anything_starts(
    tmp_path: Path, value: str, code: int, says: str
) -> None:
    out = tmp_path / "run"
    done = subprocess.run(
        [sys.executable, "-m", "gcs.cli", "drill", "--world-nice", value, "--out", str(out)],
        cwd=ROOT, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert done.returncode == code, done.stderr
    assert says in done.stderr
    assert not out.exists()  # no run folder: nothing was started
