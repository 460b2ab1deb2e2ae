"""``fireline drill --world-nice N``: the simulated world (the simulator, every rover) runs N
steps of CPU priority below ground control and the recorder, every thread of it and, where the
kernel shares the CPU by session (autogroup), its session too; bad values are refused before
anything starts. Real processes, read back from /proc."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from gcs.cli._args import EXIT_BAD_INPUT
from gcs.cli._drill import WORLD_NICE
from gcs.cli._supervisor import Supervisor, autogroup_nice, lower_priority
from logs import free_tcp_endpoint

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = """
name = "nice"
speedup = 20.0
duration_s = 100000.0
[map]
generate = { width = 30, height = 20, seed = 3, obstacle_density = 0.05 }
cell_size_m = 10.0
[base]
cell = [2, 2]
[[vehicles]]
cell = [2, 2]
[[vehicles]]
cell = [4, 2]
[[ignitions]]
cell = [25, 15]
at_s = 90000.0
"""
PARTS = 5  # the recorder, the simulator, two rovers, ground control (started last)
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


def _children(pid: int) -> dict[int, str]:
    """The child processes of ``pid``: PID -> the ``fireline`` command it runs."""
    found = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            argv = (entry / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if ppid == pid and b"gcs.cli" in argv:
            found[int(entry.name)] = argv[argv.index(b"gcs.cli") + 1].decode()
    return found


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


class Drills:
    """Drills started by a test; none, nor any of its parts, outlives the test."""

    def __init__(self, tmp_path: Path) -> None:
        self.tmp_path = tmp_path
        self.started: list[tuple[subprocess.Popen[str], dict[int, str]]] = []

    def start(self, *extra: str) -> tuple[subprocess.Popen[str], dict[int, str]]:
        """A drill, returned once all its parts run (ground control, started last, too)."""
        scenario = self.tmp_path / "s.toml"
        scenario.write_text(SCENARIO)
        out = self.tmp_path / f"run{len(self.started)}"
        proc = subprocess.Popen(
            [sys.executable, "-m", "gcs.cli", "drill", "--scenario", str(scenario),
             "--out", str(out), "--quiet", "--listen", free_tcp_endpoint(), *extra],
            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        )  # fmt: skip
        parts: dict[int, str] = {}
        self.started.append((proc, parts))
        deadline = time.monotonic() + 60
        while len(parts) < PARTS:
            assert proc.poll() is None, proc.communicate()[0]
            assert time.monotonic() < deadline, f"the drill started {sorted(parts.values())}"
            parts.update(_children(proc.pid))
            time.sleep(0.2)
        return proc, parts

    def clean_up(self) -> None:
        for proc, parts in self.started:
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
                try:
                    proc.communicate(timeout=60)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.communicate()
            for pid in parts:
                try:
                    os.kill(pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass


@pytest.fixture
def drills(tmp_path: Path) -> Iterator[Drills]:
    d = Drills(tmp_path)
    try:
        yield d
    finally:
        d.clean_up()


@pytest.mark.parametrize(
    ("extra", "lowered"), [(("--world-nice", "7"), 7), ((), WORLD_NICE)], ids=["7", "default"]
)
def test_the_world_runs_below_ground_control(
    drills: Drills, extra: tuple[str, ...], lowered: int
) -> None:
    proc, parts = drills.start(*extra)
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
