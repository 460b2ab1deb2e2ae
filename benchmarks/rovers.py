"""How many simulated rovers one machine runs, at real time and sped up, and the CPU each takes.

Starts N ``fireline sitl`` processes (each its own port, no Zenoh unless ``--zenoh``), connects
one reader to every rover (as a ground station would be), and over a window of wall time
measures

- the CPU each rover process used (``/proc/<pid>/stat`` utime + stime), as % of one core;
- whether each rover kept up: the GLOBAL_POSITION_INT frames it sent (4 Hz of vehicle time,
  so ``4 * speedup`` per wall second) against the number due. A rover whose loop cannot keep
  pace with its clock sends fewer.

A count "keeps up" when every rover delivered at least 95 % of its frames (give or take the
one frame at the window's edge). The reader counts
MAVLink 2 frames from their headers (no decoding), so it costs little next to the rovers.

    python benchmarks/rovers.py --speedups 1,10 --counts 1,4,8,16,32 --window 10
"""

from __future__ import annotations

import argparse
import os
import selectors
import signal
import socket
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CLI = "import sys; from gcs.cli import main; sys.exit(main())"
GLOBAL_POSITION_INT = 33
RATE_HZ = 4.0
TICKS = os.sysconf("SC_CLK_TCK")


@dataclass
class Rover:
    proc: subprocess.Popen[str]
    port: int
    sock: socket.socket | None = None
    buf: bytes = b""
    positions: int = 0


def cpu_ticks(pid: int) -> int:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return int(fields[11]) + int(fields[12])  # utime, stime


def count_frames(rover: Rover, data: bytes) -> None:
    buf = rover.buf + data
    i = 0
    while True:
        j = buf.find(b"\xfd", i)
        if j < 0 or len(buf) - j < 12:
            rover.buf = buf[j:] if j >= 0 else b""
            return
        length, flags = buf[j + 1], buf[j + 2]
        total = 12 + length + (13 if flags & 1 else 0)
        if len(buf) - j < total:
            rover.buf = buf[j:]
            return
        msgid = buf[j + 7] | buf[j + 8] << 8 | buf[j + 9] << 16
        if msgid == GLOBAL_POSITION_INT:
            rover.positions += 1
        i = j + total


def start(n: int, speedup: float, zenoh: bool, rovers: list[Rover]) -> None:
    """Start ``n`` rovers into ``rovers`` (the caller stops them, even after a failure here)."""
    env = {**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    for i in range(n):
        args = ["sitl", "-I", str(i % 250), "--port", "0", "--speedup", str(speedup)]
        if not zenoh:
            args.append("--no-zenoh")
        proc = subprocess.Popen(
            [sys.executable, "-c", CLI, *args],
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
            env=env,
            cwd=ROOT,
        )
        rovers.append(Rover(proc=proc, port=0))
    for r in rovers:
        assert r.proc.stdout is not None
        line = r.proc.stdout.readline()
        if "tcp:127.0.0.1:" not in line:
            raise RuntimeError(f"rover did not start: {line!r}")
        r.port = int(line.rsplit(":", 1)[1])


def stop(rovers: list[Rover]) -> None:
    for r in rovers:
        if r.sock is not None:
            r.sock.close()
        if r.proc.poll() is None:
            r.proc.terminate()
    for r in rovers:
        try:
            r.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            r.proc.kill()
            r.proc.wait()
        if r.proc.stdout is not None:
            r.proc.stdout.close()


def measure(n: int, speedup: float, window_s: float, zenoh: bool) -> dict[str, float]:
    rovers: list[Rover] = []
    try:
        start(n, speedup, zenoh, rovers)
        sel = selectors.DefaultSelector()
        for r in rovers:
            r.sock = socket.create_connection(("127.0.0.1", r.port))
            r.sock.setblocking(False)
            sel.register(r.sock, selectors.EVENT_READ, r)
        # Settle: imports done, streams flowing.
        settle_end = time.monotonic() + 2.0
        while time.monotonic() < settle_end:
            for key, _ in sel.select(0.05):
                key.data.sock.recv(1 << 16)
        for r in rovers:
            r.positions, r.buf = 0, b""
        cpu0 = [cpu_ticks(r.proc.pid) for r in rovers]
        began = time.monotonic()
        while (elapsed := time.monotonic() - began) < window_s:
            for key, _ in sel.select(0.05):
                rover: Rover = key.data
                assert rover.sock is not None
                try:
                    data = rover.sock.recv(1 << 16)
                except BlockingIOError:
                    continue
                count_frames(rover, data)
        elapsed = time.monotonic() - began
        cpu1 = [cpu_ticks(r.proc.pid) for r in rovers]
        sel.close()
    finally:
        stop(rovers)
    due = RATE_HZ * speedup * elapsed
    cpu_pct = [100.0 * (b - a) / TICKS / elapsed for a, b in zip(cpu0, cpu1, strict=True)]
    # One frame either way is the window's edge, not the rover.
    delivered = [(r.positions + 1) / due for r in rovers]
    return {
        "n": n,
        "speedup": speedup,
        "cpu_mean_pct": sum(cpu_pct) / n,
        "cpu_max_pct": max(cpu_pct),
        "cpu_total_pct": sum(cpu_pct),
        "delivered_min": min(delivered),
        "keeps_up": float(min(delivered) >= 0.95),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--speedups", default="1,10")
    parser.add_argument("--counts", default="1,2,4,8,16,32")
    parser.add_argument("--window", type=float, default=10.0, help="wall seconds per run")
    parser.add_argument("--zenoh", action="store_true", help="each rover joins Zenoh as a peer")
    args = parser.parse_args()
    # SIGTERM unwinds like Ctrl-C, so every rover started is stopped.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(1))
    print(f"machine: {os.cpu_count()} CPUs, {cpu_model()}; load before: {os.getloadavg()[0]:.2f}")
    print("| speed-up | rovers | CPU per rover (mean / max, % of a core) | all rovers (% of a core)"
          " | frames delivered (worst rover) | keeps up |")  # fmt: skip
    print("|---:|---:|---:|---:|---:|:---:|")
    for speedup in (float(s) for s in args.speedups.split(",")):
        best = 0
        for n in (int(c) for c in args.counts.split(",")):
            r = measure(n, speedup, args.window, args.zenoh)
            ok = bool(r["keeps_up"])
            best = n if ok else best
            print(
                f"| {speedup:g}x | {n} | {r['cpu_mean_pct']:.1f} / {r['cpu_max_pct']:.1f} "
                f"| {r['cpu_total_pct']:.0f} | {100 * r['delivered_min']:.0f} % "
                f"| {'yes' if ok else 'no'} |",
                flush=True,
            )
            if not ok:
                break
        print(f"<!-- {speedup:g}x: the most rovers that kept up: {best} -->", flush=True)
    return 0


def cpu_model() -> str:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return "unknown"


if __name__ == "__main__":
    sys.exit(main())
