"""Real ``fireline drill`` processes for tests that watch its parts from /proc: an idle
scenario (its one fire far in the future, so the drill runs until it is stopped), a drill
returned once every part runs, and a clean-up that leaves none of them running."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator, Sequence
from pathlib import Path

from logs import free_tcp_endpoint

ROOT = Path(__file__).resolve().parents[2]


def idle_scenario(name: str, vehicles: int) -> str:
    """A 30 x 20 forest, ``vehicles`` rovers at the base, one ignition at 90,000 drill s."""
    rovers = "".join(f"[[vehicles]]\ncell = [{2 + 2 * i}, 2]\n" for i in range(vehicles))
    return f"""
name = "{name}"
speedup = 20.0
duration_s = 100000.0
[map]
generate = {{ width = 30, height = 20, seed = 3, obstacle_density = 0.05 }}
cell_size_m = 10.0
[base]
cell = [2, 2]
{rovers}[[ignitions]]
cell = [25, 15]
at_s = 90000.0
"""


def children(pid: int) -> dict[int, str]:
    """The child processes of ``pid`` that run ``fireline``: PID -> its command."""
    found = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            # The command name (field 2) may hold spaces; the parent's PID follows the state.
            ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            argv = (entry / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if ppid == pid and b"gcs.cli" in argv:
            found[int(entry.name)] = argv[argv.index(b"gcs.cli") + 1].decode()
    return found


def alive(pid: int) -> bool:
    """Is ``pid`` running (not gone, not a zombie)?"""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


class Drills:
    """Drills started by a test, each with the PIDs of its parts: the recorder, the
    simulator, a rover per vehicle and ground control."""

    def __init__(self, tmp_path: Path, *, name: str, vehicles: int) -> None:
        self.tmp_path = tmp_path
        self.scenario = idle_scenario(name, vehicles)
        self.wanted = 3 + vehicles
        self.started: list[tuple[subprocess.Popen[str], dict[int, str]]] = []

    def start(
        self, *extra: str, head: Sequence[str] = ("-m", "gcs.cli")
    ) -> tuple[subprocess.Popen[str], dict[int, str], Path]:
        """A drill (``python HEAD drill ... EXTRA``), returned once all its parts run (ground
        control, started last, too), with its parts and its run folder."""
        scenario = self.tmp_path / "s.toml"
        scenario.write_text(self.scenario)
        out = self.tmp_path / f"run{len(self.started)}"
        proc = subprocess.Popen(
            [sys.executable, *head, "drill", "--scenario", str(scenario), "--out", str(out),
             "--quiet", "--listen", free_tcp_endpoint(), *extra],
            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        )  # fmt: skip
        parts: dict[int, str] = {}
        self.started.append((proc, parts))
        deadline = time.monotonic() + 60
        while len(parts) < self.wanted:
            assert proc.poll() is None, proc.communicate()[0]
            assert time.monotonic() < deadline, f"the drill started {sorted(parts.values())}"
            parts.update(children(proc.pid))
            time.sleep(0.2)
        return proc, parts, out

    def clean_up(self) -> None:
        for proc, parts in self.started:
            if proc.poll() is None:
                proc.kill()
                proc.communicate()
            for pid in parts:
                if alive(pid):
                    with contextlib.suppress(ProcessLookupError):
                        os.kill(pid, signal.SIGKILL)


@contextlib.contextmanager
def drills_in(tmp_path: Path, *, name: str, vehicles: int) -> Iterator[Drills]:
    """:class:`Drills` for one test; none of them, nor any of their parts, outlives it."""
    d = Drills(tmp_path, name=name, vehicles=vehicles)
    try:
        yield d
    finally:
        d.clean_up()
