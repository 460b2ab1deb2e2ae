"""Soak: a long drill at a high speed-up with steady ignitions; memory and file descriptors of
every process must stay flat.

Runs ``fireline drill`` (the simulator, the rovers, ground control, the recorder: each its own
process) on a generated scenario of ``--hours`` simulated hours with an ignition every
``--every-min`` simulated minutes, samples ``/proc/<pid>/status`` (VmRSS) and
``/proc/<pid>/fd`` of the drill and all its descendants every ``--sample-s`` wall seconds, and
compares, per process, the first sample after warm-up with the last. Exit 1 if any process grew
by more than ``--max-rss-growth-mib`` MiB or ``--max-fd-growth`` descriptors.

    PYTHONPATH=$PWD .venv/bin/python benchmarks/soak.py --hours 4 --speedup 120

Bounded: the wall time is about hours * 3600 / speedup seconds (two minutes for the above).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from logs import free_tcp_endpoint

SCENARIO = """\
name = "soak"
description = "Steady ignitions for a long drill"
seed = 3
speedup = {speedup}
duration_s = {duration_s}
planner = "auto"

[map]
generate = {{ width = 100, height = 100, seed = 7, obstacle_density = 0.10 }}
origin = [-35.363261, 149.165230]
cell_size_m = 10.0

[base]
cell = [5, 5]

[[vehicles]]
cell = [5, 5]

[[vehicles]]
cell = [7, 5]

{ignitions}
[wind]
speed_m_s = 2.0
from_deg = 225.0

[fire]
step_s = 60.0
burn_time_s = 60.0

[pump]
reach_m = 40.0
extinguish_time_s = 5.0
pumping_s = 30.0
"""


def _children() -> dict[int, int]:
    parents: dict[int, int] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path(f"/proc/{entry}/stat").read_text()
        except OSError:
            continue
        # The command name may hold spaces and parentheses: the fields follow the last ')'.
        parents[int(entry)] = int(stat.rsplit(")", 1)[1].split()[1])
    return parents


def _tree(root: int) -> list[int]:
    parents = _children()
    out, frontier = [root], [root]
    while frontier:
        p = frontier.pop()
        kids = [c for c, pp in parents.items() if pp == p]
        out += kids
        frontier += kids
    return out


def _name(pid: int) -> str:
    argv = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
    words = [a.decode(errors="replace") for a in argv if a]
    if "gcs.cli" in words:
        rest = words[words.index("gcs.cli") + 1 :]
        instance = rest[rest.index("-I") + 1] if "-I" in rest else ""
        return f"{rest[0]}{instance}" if rest else "fireline"
    return Path(words[0]).name if words else str(pid)


def _sample(pid: int) -> tuple[int, int] | None:
    try:
        status = Path(f"/proc/{pid}/status").read_text()
        fds = len(os.listdir(f"/proc/{pid}/fd"))
    except OSError:
        return None
    rss = [int(line.split()[1]) for line in status.splitlines() if line.startswith("VmRSS")]
    return (rss[0], fds) if rss else None  # a zombie (or kernel thread) has no VmRSS


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--hours", type=float, default=4.0)
    ap.add_argument("--speedup", type=float, default=120.0)
    ap.add_argument("--every-min", type=float, default=15.0, help="an ignition every N sim minutes")
    ap.add_argument("--sample-s", type=float, default=5.0)
    ap.add_argument("--warmup-s", type=float, default=20.0, help="wall seconds before the baseline")
    ap.add_argument("--max-rss-growth-mib", type=float, default=30.0)
    ap.add_argument("--max-fd-growth", type=int, default=8)
    ap.add_argument("--json", type=Path, help="write the samples here")
    ap.add_argument(
        "--quick", action="store_true", help="one simulated hour (about 40 s), for fireline bench"
    )
    args = ap.parse_args(argv)
    if args.quick:
        args.hours, args.warmup_s = 1.0, 10.0
    duration_s = args.hours * 3600.0
    cells = [
        (20 + (7 * i) % 70, 20 + (11 * i) % 70)
        for i in range(int(duration_s / 60 / args.every_min))
    ]
    ignitions = "".join(
        f"[[ignitions]]\ncell = [{x}, {y}]\nat_s = {60.0 * args.every_min * (i + 1) - 55.0}\n\n"
        for i, (x, y) in enumerate(cells)
    )
    with tempfile.TemporaryDirectory() as tmp:
        scenario = Path(tmp) / "soak.toml"
        scenario.write_text(SCENARIO.format(speedup=args.speedup, duration_s=duration_s,
                                            ignitions=ignitions))  # fmt: skip
        drill = subprocess.Popen(
            [sys.executable, "-m", "gcs.cli", "drill", "--scenario", str(scenario), "--quiet",
             "--out", str(Path(tmp) / "run"), "--listen", free_tcp_endpoint()],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
        )  # fmt: skip
        began = time.monotonic()
        first: dict[str, tuple[float, int, int]] = {}
        last: dict[str, tuple[float, int, int]] = {}
        samples: list[dict[str, object]] = []
        try:
            while drill.poll() is None:
                time.sleep(args.sample_s)
                t = time.monotonic() - began
                for pid in _tree(drill.pid):
                    got = _sample(pid)
                    if got is None:
                        continue
                    try:
                        name = _name(pid)
                    except OSError:
                        continue
                    samples.append({"t_s": round(t, 1), "process": name, "rss_kib": got[0],
                                    "fds": got[1]})  # fmt: skip
                    last[name] = (t, *got)
                    if t >= args.warmup_s:
                        first.setdefault(name, (t, *got))
        finally:
            if drill.poll() is None:
                drill.terminate()  # the drill stops its own children on SIGTERM
                try:
                    drill.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    drill.kill()
            drill.wait()
        err = drill.stderr.read().decode(errors="replace") if drill.stderr else ""
        recording = _recording(Path(tmp) / "run" / "drill.mcap")
    wall_s = time.monotonic() - began
    if args.json:
        args.json.write_text(json.dumps(samples))
    print(f"drill of {args.hours} h at {args.speedup}x, {len(cells)} ignitions: "
          f"{wall_s:.0f} s wall, exit {drill.returncode}")  # fmt: skip
    head = ("process", "RSS first MiB", "RSS mid MiB", "RSS last MiB", "fds first", "fds last")
    print(f"{head[0]:<12} {head[1]:>14} {head[2]:>12} {head[3]:>13} {head[4]:>10} {head[5]:>9}")
    # Exit 2 is the drill's "not every fire is out" (a drill result, not a fault of this soak).
    bad = drill.returncode not in (0, 2)
    mid: dict[str, float] = {}
    for row in samples:
        name, t = str(row["process"]), float(row["t_s"])  # type: ignore[arg-type]
        if name in first and t <= (first[name][0] + last[name][0]) / 2:
            mid[name] = float(row["rss_kib"])  # type: ignore[arg-type]
    for name in sorted(first):
        t0, rss0, fd0 = first[name]
        t1, rss1, fd1 = last[name]
        grew = (rss1 - rss0) / 1024 > args.max_rss_growth_mib or fd1 - fd0 > args.max_fd_growth
        bad |= grew and t1 - t0 > args.sample_s
        print(f"{name:<12} {rss0 / 1024:>14.1f} {mid.get(name, rss0) / 1024:>12.1f} "
              f"{rss1 / 1024:>13.1f} {fd0:>10} {fd1:>9}"
              f"{'  GREW' if grew else ''}")  # fmt: skip
    if recording:
        print(recording)
    if drill.returncode not in (0, 2):
        print(err[-2000:], file=sys.stderr)
    return 1 if bad else 0


def _recording(path: Path) -> str:
    """What the recorder wrote and dropped, and the summary the file format keeps in memory.

    The MCAP writer holds one chunk index per chunk until the file is finished, each with an
    entry per channel present in that chunk: the one part of the recorder's memory that grows
    with the recording by design (see the soak section of BENCHMARKS.md).
    """
    from mcap.reader import make_reader

    try:
        with path.open("rb") as f:
            reader = make_reader(f)
            summary = reader.get_summary()
            counts = next(
                (m.metadata for m in reader.iter_metadata() if m.name == "fireline.counts"), {}
            )
    except Exception as exc:  # the drill may have failed before finishing its file
        return f"recording: unreadable ({exc})"
    if summary is None or summary.statistics is None:
        return "recording: no summary"
    chunks = summary.chunk_indexes
    entries = sum(len(c.message_index_offsets) for c in chunks)
    return (
        f"recording: {summary.statistics.message_count} messages on "
        f"{summary.statistics.channel_count} channels in {len(chunks)} chunks, "
        f"{entries} chunk-index entries ({entries / max(1, len(chunks)):.0f} channels a chunk); "
        f"received {counts.get('received')}, written {counts.get('written')}, "
        f"dropped {counts.get('dropped')}, writer at most "
        f"{int(counts.get('peak_backlog_bytes', 0)) / 2**20:.1f} MiB behind"
    )


if __name__ == "__main__":
    raise SystemExit(main())
