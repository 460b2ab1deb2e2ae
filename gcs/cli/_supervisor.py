"""Child processes of a drill: started in order, stopped in reverse, none left behind.

Each part of a drill is its own ``fireline`` process, as it would be on separate machines.
The supervisor owns their PIDs: on exit (normal, error or Ctrl-C) it asks each to stop with
SIGINT (a clean shutdown: the recorder finishes its file), then SIGTERM, then SIGKILL. Each
child has its own grace before SIGTERM: the recorder, which must drain its backlog (up to
32 MiB) and write the file's summary, gets longer than a part that only closes its links.

A supervisor killed outright (SIGKILL, the OOM killer) cannot stop anyone, and its children
run in their own sessions (so a terminal's Ctrl-C reaches the drill alone): each child is
told its supervisor's PID (``FIRELINE_SUPERVISOR_PID``) and, through :func:`watch_supervisor`
(started by ``fireline``'s entry point), stops itself with SIGTERM -- the clean stop every part
handles -- once that process is gone. :func:`interrupted_by` makes SIGTERM stop the drill as
SIGINT does, and SIGINT work even when the drill was started with it ignored (a background
job of a shell without job control), since a drill that cannot be asked to stop leaves its
parts running.

A child can be started at a lower CPU priority than the supervisor (``start(..., nice=N)``,
:func:`lower_priority`): on one machine the drill's simulated world competes with ground
control for the CPU, where in the field the sensors and the rovers are other machines.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator, MutableMapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import IO

SUPERVISOR_PID_ENV = "FIRELINE_SUPERVISOR_PID"
# How often an orphan checks for its supervisor: it stops within this of the supervisor's death.
WATCH_PERIOD_S = 0.5
# The least CPU priority Linux has (nice 19): a child is lowered at most to it.
NICE_MAX = 19
AUTOGROUP_ENABLED = Path("/proc/sys/kernel/sched_autogroup_enabled")
# The kernel takes an unprivileged write of an autogroup's nice value at most once every 100 ms
# machine-wide (EAGAIN otherwise): a drill lowering nine parts waits up to a second for it.
AUTOGROUP_RETRY_S = 3.0


@dataclass(slots=True)
class Child:
    name: str
    process: subprocess.Popen[bytes]
    log_path: Path
    grace_s: float

    @property
    def alive(self) -> bool:
        return self.process.poll() is None


class Supervisor:
    """``with Supervisor(log_dir) as sup: sup.start("sim", [...])``; every child is stopped on
    exit."""

    def __init__(
        self,
        log_dir: Path,
        *,
        grace_s: float = 5.0,
        command: Sequence[str] = (sys.executable, "-m", "gcs.cli"),
    ) -> None:
        self.log_dir = log_dir
        self.grace_s = grace_s
        # What runs a part: ``fireline`` in this interpreter (another prefix, e.g. a wrapper).
        self.command = tuple(command)
        self.children: list[Child] = []
        self._logs: list[IO[bytes]] = []

    def __enter__(self) -> Supervisor:
        self.log_dir.mkdir(parents=True, exist_ok=True)
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.stop_all()

    def start(
        self, name: str, args: Sequence[str], *, grace_s: float | None = None, nice: int = 0
    ) -> Child:
        """Start ``fireline ARGS`` as a child process, its output in ``<log_dir>/<name>.log``.

        ``grace_s`` is how long it may take to stop after SIGINT (default: the supervisor's).
        ``nice`` > 0 runs it that many steps of CPU priority below this process
        (:func:`lower_priority`; an OSError from it is raised with the child already
        supervised, so that it is stopped on exit).
        """
        if not 0 <= nice <= NICE_MAX:
            raise ValueError(f"nice {nice} must be 0..{NICE_MAX}: a child is only ever lowered")
        log_path = self.log_dir / f"{name}.log"
        log = log_path.open("wb")
        self._logs.append(log)
        process = subprocess.Popen(
            [*self.command, *args],
            stdin=subprocess.DEVNULL,
            stdout=log,
            stderr=subprocess.STDOUT,
            # Its own process group, so the terminal's Ctrl-C reaches the drill alone and the
            # drill stops its children in order.
            start_new_session=True,
            env={**os.environ, "PYTHONUNBUFFERED": "1", SUPERVISOR_PID_ENV: str(os.getpid())},
        )
        child = Child(
            name=name,
            process=process,
            log_path=log_path,
            grace_s=self.grace_s if grace_s is None else grace_s,
        )
        self.children.append(child)
        if nice:
            lower_priority(process.pid, nice)
        return child

    def dead(self) -> list[Child]:
        return [c for c in self.children if not c.alive]

    def stop(self, child: Child) -> int | None:
        """Stop one child: SIGINT, then SIGTERM, then SIGKILL; returns its exit status."""
        for sig, wait_s in (
            (signal.SIGINT, child.grace_s),
            (signal.SIGTERM, 2.0),
            (signal.SIGKILL, 2.0),
        ):
            if not child.alive:
                break
            try:
                child.process.send_signal(sig)
            except ProcessLookupError:
                break
            deadline = time.monotonic() + wait_s
            while child.alive and time.monotonic() < deadline:
                time.sleep(0.02)
        return child.process.poll()

    def stop_all(self) -> None:
        for child in reversed(self.children):
            self.stop(child)
        for log in self._logs:
            log.close()
        self._logs.clear()


def lower_priority(pid: int, by: int) -> None:
    """Lower the CPU priority of ``pid`` -- a child that leads its own session, as
    :meth:`Supervisor.start` starts each -- ``by`` nice steps below this process's own (at most
    to nice 19). Never raises a priority, so it needs no privileges.

    Linux has two knobs and both are set. Each thread's nice value (``setpriority`` on the
    child's process group: every thread of every process in it, where a per-process call
    would reach the main thread alone; threads and processes started later inherit it). And,
    where the kernel shares the CPU between sessions first (autogroup,
    ``/proc/sys/kernel/sched_autogroup_enabled``), the nice value of the child's session,
    ``/proc/<pid>/autogroup``: there a thread's nice weighs only against its own session, and a
    child in its own session competes with the others as one session whatever its threads'
    nice. Measured on this 2-core machine, four 3 s busy loops each in its own session, two of
    them lowered by 10: by thread nice alone each got 1.49-1.50 s of CPU; by session, the
    lowered two 0.42-0.45 s and the others 2.31-2.51 s.

    Raises OSError when the kernel refuses (the process is gone; the autogroup write still
    refused after AUTOGROUP_RETRY_S).
    """
    if by <= 0:
        return
    target = min(NICE_MAX, os.getpriority(os.PRIO_PROCESS, 0) + by)
    os.setpriority(os.PRIO_PGRP, os.getpgid(pid), target)
    try:
        enabled = AUTOGROUP_ENABLED.read_text().strip() == "1"
    except OSError:
        return  # no autogroup in this kernel: the threads' nice is what counts
    group = Path(f"/proc/{pid}/autogroup")
    if not enabled or not group.exists():
        return
    own = autogroup_nice(os.getpid())
    wanted = str(min(NICE_MAX, (0 if own is None else own) + by))
    deadline = time.monotonic() + AUTOGROUP_RETRY_S
    while True:
        try:
            group.write_text(wanted)
            return
        except BlockingIOError:  # EAGAIN: another write took the last 100 ms
            if time.monotonic() > deadline:
                raise
            time.sleep(0.02)


def autogroup_nice(pid: int) -> int | None:
    """The nice value of ``pid``'s session's autogroup (None: no autogroup here).

    >>> autogroup_nice(os.getpid()) is None or -20 <= autogroup_nice(os.getpid()) <= 19
    True
    """
    try:
        # "/autogroup-3711 nice 0"
        return int(Path(f"/proc/{pid}/autogroup").read_text().split()[-1])
    except (OSError, ValueError, IndexError):
        return None


@contextlib.contextmanager
def interrupted_by(signals: Sequence[signal.Signals]) -> Iterator[list[signal.Signals]]:
    """Each of ``signals`` raises KeyboardInterrupt in the main thread while inside; the list
    yielded holds the signal that did (empty if none), the old handlers restored after.

    Python leaves SIGINT alone when the process started with it ignored; this does not, so the
    drill can always be asked to stop.
    """
    caught: list[signal.Signals] = []

    def handler(signum: int, _frame: object) -> None:
        caught.append(signal.Signals(signum))
        raise KeyboardInterrupt

    old = {sig: signal.signal(sig, handler) for sig in signals}
    try:
        yield caught
    finally:
        for sig, previous in old.items():
            signal.signal(sig, previous)


def watch_supervisor(environ: MutableMapping[str, str] = os.environ) -> bool:
    """In a supervised child, start a daemon thread that sends this process SIGTERM once its
    supervisor (named in ``FIRELINE_SUPERVISOR_PID``) is gone; True if one was started."""
    # Popped, so that a process this one starts does not watch a supervisor not its parent.
    raw = environ.pop(SUPERVISOR_PID_ENV, "")
    if not raw.isdigit():
        return False
    supervisor = int(raw)
    # Started under a supervisor that already died, os.getppid() is not it: stop at once.

    def watch() -> None:
        while os.getppid() == supervisor:
            time.sleep(WATCH_PERIOD_S)
        os.kill(os.getpid(), signal.SIGTERM)

    threading.Thread(target=watch, name="watch-supervisor", daemon=True).start()
    return True
