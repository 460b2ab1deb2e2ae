"""Soak: a long drill at a high speed-up with steady ignitions; memory and file descriptors of
every process must stay flat.

Runs ``fireline drill`` (the simulator, the rovers, ground control, the recorder: each its own
process) on a generated scenario of ``--hours`` simulated hours with an ignition every
``--every-min`` simulated minutes, samples ``/proc/<pid>/status`` (VmRSS) and
``/proc/<pid>/fd`` of the drill and all its descendants every ``--sample-s`` wall seconds, and
compares, per process, the first sample after warm-up, the middle one and the last while every
part still runs (the drill's report afterwards is shown apart). Flat means a plateau: exit 1 if
any process grew by more than ``--max-rss-growth-mib`` MiB over the second half of the run, or
by more than ``--max-fd-growth`` descriptors from the first sample to the last.

With ``--trace-memory DIR`` every part also writes what holds its memory (tracemalloc, object
counts by type, glibc's malloc totals; see ``benchmarks/memwatch/sitecustomize.py``), and
``--env FIRELINE_MEMWATCH_FRAMES=0`` keeps tracemalloc off (object counts and malloc only):

    PYTHONPATH=$PWD .venv/bin/python benchmarks/soak.py --hours 4 --speedup 120
    PYTHONPATH=$PWD .venv/bin/python benchmarks/soak.py --hours 8 --speedup 120 \\
        --trace-memory out/memwatch --env FIRELINE_MEMWATCH_FRAMES=0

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
from typing import Any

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
    ap.add_argument(
        "--max-rss-growth-mib",
        type=float,
        default=8.0,
        help="the most a process may grow over the second half of the run (a plateau: the first "
        "half is warm-up and bounded state filling with the fire)",
    )
    ap.add_argument("--max-fd-growth", type=int, default=8)
    ap.add_argument("--json", type=Path, help="write the samples here")
    ap.add_argument("--keep", type=Path, metavar="DIR", help="keep the run folder (logs) here")
    ap.add_argument(
        "--trace-memory",
        type=Path,
        metavar="DIR",
        help="every process writes tracemalloc, gc and malloc totals to DIR/<part>-<pid>.jsonl "
        "(benchmarks/memwatch/sitecustomize.py; slows every part down)",
    )
    ap.add_argument("--trace-every-s", type=float, default=30.0, help="with --trace-memory")
    ap.add_argument(
        "--env", action="append", default=[], metavar="NAME=VALUE", help="for every process"
    )
    ap.add_argument(
        "--quick", action="store_true", help="one simulated hour (about 40 s), for fireline bench"
    )
    ap.add_argument(
        "--from-json",
        type=Path,
        metavar="FILE",
        help="print the table of the samples in FILE "
        "(written by --json) again, with the speed-up given, instead of running a drill",
    )
    args = ap.parse_args(argv)
    if args.from_json:
        table, grew = _compare(json.loads(args.from_json.read_text()), warmup_s=args.warmup_s,
                               speedup=args.speedup, max_rss_growth_mib=args.max_rss_growth_mib,
                               max_fd_growth=args.max_fd_growth)  # fmt: skip
        print(table)
        return 1 if grew else 0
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
        run = args.keep or Path(tmp) / "run"
        env = dict(os.environ, **dict(e.split("=", 1) for e in args.env))
        if args.trace_memory:
            args.trace_memory.mkdir(parents=True, exist_ok=True)
            env["FIRELINE_MEMWATCH_DIR"] = str(args.trace_memory.resolve())
            env["FIRELINE_MEMWATCH_S"] = str(args.trace_every_s)
            watch = str(Path(__file__).resolve().parent / "memwatch")
            env["PYTHONPATH"] = os.pathsep.join(filter(None, [watch, env.get("PYTHONPATH")]))
        err_path = Path(tmp) / "drill.err"
        with err_path.open("wb") as err_file:
            drill = subprocess.Popen(
                [sys.executable, "-m", "gcs.cli", "drill", "--scenario", str(scenario), "--quiet",
                 "--out", str(run), "--listen", free_tcp_endpoint()],
                stdout=subprocess.DEVNULL, stderr=err_file, env=env,
            )  # fmt: skip
            began = time.monotonic()
            samples = _watch(drill, began, args.sample_s)
        err = err_path.read_text(errors="replace")
        recording = _recording(run / "drill.mcap")
    wall_s = time.monotonic() - began
    if args.json:
        args.json.write_text(json.dumps(samples))
    print(f"drill of {args.hours} h at {args.speedup}x, {len(cells)} ignitions: "
          f"{wall_s:.0f} s wall, exit {drill.returncode}")  # fmt: skip
    # Exit 2 is the drill's "not every fire is out" (a drill result, not a fault of this soak).
    bad = drill.returncode not in (0, 2)
    table, grew = _compare(samples, warmup_s=args.warmup_s, speedup=args.speedup,
                           max_rss_growth_mib=args.max_rss_growth_mib,
                           max_fd_growth=args.max_fd_growth)  # fmt: skip
    print(table)
    bad |= grew
    if recording:
        print(recording)
    if drill.returncode not in (0, 2):
        print(err[-2000:], file=sys.stderr)
    return 1 if bad else 0


def _watch(drill: subprocess.Popen[bytes], began: float, every_s: float) -> list[dict[str, Any]]:
    """Sample the drill's process tree every ``every_s`` until it exits (stopping it on error)."""
    samples: list[dict[str, Any]] = []
    try:
        while drill.poll() is None:
            time.sleep(every_s)
            t = round(time.monotonic() - began, 1)
            tree = _tree(drill.pid)
            for pid in tree:
                got = _sample(pid)
                if got is None:
                    continue
                try:
                    name = _name(pid)
                except OSError:
                    continue
                samples.append({"t_s": t, "process": name, "rss_kib": got[0], "fds": got[1],
                                "tree": len(tree)})  # fmt: skip
    finally:
        if drill.poll() is None:
            drill.terminate()  # the drill stops its own children on SIGTERM
            try:
                drill.wait(timeout=30)
            except subprocess.TimeoutExpired:
                drill.kill()
        drill.wait()
    return samples


def _compare(
    samples: list[dict[str, Any]],
    *,
    warmup_s: float,
    speedup: float,
    max_rss_growth_mib: float,
    max_fd_growth: int,
) -> tuple[str, bool]:
    """The table of first, middle and last samples per process, and whether any grew.

    Only samples while every part runs count, up to the one before the drill starts stopping
    them: then it plans the report's shortest paths (the first ``plan()`` in the drill process
    loads the compiled planners) and writes the report, a peak of its own (the column
    ``after``), not growth. The slope is the growth over the second half, per simulated hour:
    near zero on a plateau.
    """
    full = max((int(r["tree"]) for r in samples), default=0)
    # The drill stops its parts one by one (ground control first) and each takes a few seconds
    # to finish: the last sample of the whole tree may catch ground control already stopping.
    times = sorted({float(r["t_s"]) for r in samples if r["tree"] == full})
    run_end_s = times[-2] if len(times) > 1 else (times[-1] if times else 0.0)
    head = ("process", "RSS first", "RSS mid", "RSS last", "2nd half", "after", "fds first",
            "fds last")  # fmt: skip
    lines = [
        f"{head[0]:<8} {head[1]:>10} {head[2]:>8} {head[3]:>9} {head[4]:>11} {head[5]:>7} "
        f"{head[6]:>10} {head[7]:>9}",
        f"{'':<8} {'MiB':>10} {'MiB':>8} {'MiB':>9} {'MiB/sim h':>11} {'MiB':>7}",
    ]
    grew_any = False
    for name in sorted({str(r["process"]) for r in samples}):
        mine = [r for r in samples if r["process"] == name]
        run = [r for r in mine if warmup_s <= float(r["t_s"]) <= run_end_s]
        after = [int(r["rss_kib"]) for r in mine if float(r["t_s"]) > run_end_s]
        if not run:
            continue
        a, b = run[0], run[-1]
        m = run[len(run) // 2]
        rss0, rss_m, rss1 = (int(r["rss_kib"]) / 1024 for r in (a, m, b))
        sim_h = (float(b["t_s"]) - float(m["t_s"])) * speedup / 3600
        slope = f"{(rss1 - rss_m) / sim_h:+.1f}" if sim_h > 0 else "-"
        grew = rss1 - rss_m > max_rss_growth_mib or int(b["fds"]) - int(a["fds"]) > max_fd_growth
        grew_any |= grew and len(run) > 1
        peak = f"{max(after) / 1024:.1f}" if after else "-"
        lines.append(
            f"{name:<8} {rss0:>10.1f} {rss_m:>8.1f} {rss1:>9.1f} {slope:>11} {peak:>7} "
            f"{a['fds']:>10} {b['fds']:>9}{'  GREW' if grew else ''}"
        )
    lines.append(
        f"(samples from {warmup_s:g} s to {run_end_s:g} s of wall time, while every part ran)"
    )
    return "\n".join(lines), grew_any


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
