"""``fireline bench [--quick] [--only NAME]``: every benchmark, and the BENCHMARKS.md it writes.

Table-driven. Two kinds of entry:

- a *module* under ``benchmarks/`` that exposes ``add_arguments(parser)`` and ``main(args) ->
  int`` and rewrites its own section (``--write FILE``): ``planners``, ``forest_scale``,
  ``outcome``; each is also a sub-command (``fireline bench planners --per-map 20 --write``);
- a *script* (``benchmarks/NAME.py`` with its own argument parser, or a ``fireline`` command)
  run as a child process; its Markdown output becomes the body of its section, followed by the
  exact command that produced it and the machine it ran on.

The benchmarks are not part of the installed package (they need the ``bench`` extra and the
repository's map data), so the files are loaded from the checkout: ``--bench-dir`` or
``$FIRELINE_BENCHMARKS``, else ``benchmarks/`` beside this package's repository, else
``./benchmarks``.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import os
import platform
import shlex
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

from gcs.cli._args import EXIT_BAD_INPUT, EXIT_OK, fail

# (sub-command, file in benchmarks/, one line of help): the module benchmarks.
BENCHES: tuple[tuple[str, str, str], ...] = (
    (
        "planners",
        "planning.py",
        "Fireline's planners on the Moving AI maps against pyastar2d, tcod, scipy, networkx "
        "and python-pathfinding; D* Lite replanning; scale; cold start",
    ),
    (
        "forest_scale",
        "forest_scale.py",
        "a 1000 x 1000 forest, 8 vehicles, 20 ignitions at 10x: decision latency, alert to "
        "mission accepted, real-time factor, memory",
    ),
    (
        "outcome",
        "outcome.py",
        "area burnt over seeded drills: Fireline's dispatch, each thesis planner, straight-line "
        "dispatch",
    ),
)


@dataclass(frozen=True, slots=True, kw_only=True)
class Entry:
    """One benchmark of ``fireline bench``: what runs, with which arguments, into which section.

    ``command`` is ``("script", FILE)`` (``benchmarks/FILE`` as a child process),
    ``("fireline", SUBCOMMAND)`` (a ``fireline`` command as a child process) or
    ``("module", FILE)`` (a module benchmark, run in this process, writing its own section).
    """

    name: str
    kind: str
    target: str
    heading: str
    full: tuple[str, ...]
    quick: tuple[str, ...]
    how: str
    # (peer column, Fireline column): a ratio column added to every table that has both.
    ratio: tuple[str, str] | None = None


ENTRIES: tuple[Entry, ...] = (
    Entry(name="planners", kind="module", target="planning.py",
          heading="Planners on the Moving AI maps", full=(),
          quick=("--per-map", "5", "--slow-per-map", "2", "--trials", "3"),
          how="peers side by side in one process on the same queries"),
    Entry(name="thesis", kind="fireline", target="compare",
          heading="The thesis's planners against A*", full=("--repeats", "5", "--seed", "0"),
          quick=("--repeats", "1", "--seed", "0"),
          how="every planner on the thesis's protocol, same maps, one process"),
    Entry(name="upload", kind="script", target="upload.py", heading="Mission upload",
          full=("--trials", "5", "--clean-trials", "9", "--markdown"),
          quick=("--trials", "1", "--markdown", "--sizes", "10", "--losses", "0", "0.1"),
          how="Fireline's client and MAVSDK against the same simulated rover, same seeds",
          ratio=("mavsdk median s", "fireline median s")),
    Entry(name="gcs_latency", kind="script", target="gcs_latency.py", heading="Ground control",
          full=("--sizes", "100", "1000", "--trials", "50", "20"),
          quick=("--sizes", "100", "--trials", "10"),
          how="the real ground control on loopback Zenoh, alerts one at a time"),
    Entry(name="recorder", kind="script", target="recorder.py", heading="Recorder", full=(),
          quick=("--messages", "5000", "--seconds", "5", "--kill-trials", "1"),
          how="the recorder process against published messages on loopback"),
    Entry(name="world", kind="script", target="world.py",
          heading="Fire spread and the sensor network", full=(), quick=("--quick",),
          how="the world's step in process; alerts over loopback Zenoh"),
    Entry(name="rovers", kind="script", target="rovers.py", heading="Simulated rovers",
          full=(), quick=("--speedups", "10", "--counts", "1,4", "--window", "3"),
          how="N fireline sitl processes, one MAVLink client each"),
    Entry(name="missions_waypoints", kind="script", target="missions_waypoints.py",
          heading="Missions", full=(), quick=("--per-map", "3"),
          how="the missions package's waypoint reduction on the Moving AI maps"),
    Entry(name="soak", kind="script", target="soak.py", heading="Soak", full=(),
          quick=("--quick",), how="a long drill, watched"),
    Entry(name="forest_scale", kind="module", target="forest_scale.py",
          heading="Forest scale", full=(), quick=("--quick",),
          how="the drill's processes through one router, ground control in process"),
    Entry(name="outcome", kind="module", target="outcome.py", heading="Outcome", full=(),
          quick=("--quick",), how="seeded drills, one run per variant, same events"),
)  # fmt: skip


def _bench_dirs(explicit: str | None) -> list[Path]:
    dirs = []
    if explicit:
        dirs.append(Path(explicit))
    if os.environ.get("FIRELINE_BENCHMARKS"):
        dirs.append(Path(os.environ["FIRELINE_BENCHMARKS"]))
    dirs.append(Path(__file__).resolve().parents[2] / "benchmarks")
    dirs.append(Path.cwd() / "benchmarks")
    return dirs


def _find(filename: str, explicit: str | None) -> Path | None:
    for d in _bench_dirs(explicit):
        if (d / filename).is_file():
            return d / filename
    return None


def _load(filename: str, explicit: str | None) -> ModuleType | None:
    path = _find(filename, explicit)
    if path is None:
        return None
    spec = importlib.util.spec_from_file_location(f"fireline_bench_{path.stem}", path)
    if spec is None or spec.loader is None:
        return None
    module = importlib.util.module_from_spec(spec)
    # Registered first: dataclasses look their module up while the file executes.
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "bench",
        help="run the benchmarks and rewrite BENCHMARKS.md (needs a checkout, 'bench' extra)",
        description="With no benchmark named, run every benchmark in benchmarks/ (or those "
        "given with --only) and rewrite their sections of BENCHMARKS.md. With one named, run "
        "that one with its own options.",
        epilog="examples: fireline bench --quick --only world --only upload; "
        "fireline bench planners --per-map 20 --write",
    )
    p.add_argument("--quick", action="store_true", help="small runs (a smoke test, minutes)")
    p.add_argument(
        "--only",
        action="append",
        default=[],
        metavar="NAME",
        help=f"run only this one (repeatable): {', '.join(e.name for e in ENTRIES)}",
    )
    p.add_argument(
        "--write",
        metavar="FILE",
        help="the BENCHMARKS.md to rewrite (default: the checkout's)",
    )
    p.add_argument("--dry-run", action="store_true", help="print the sections, write nothing")
    p.add_argument("--list", action="store_true", help="list the benchmarks and stop")
    p.add_argument("--bench-dir", help="the directory holding the benchmark files")
    p.set_defaults(run=run_all)
    benches = p.add_subparsers(dest="bench", metavar="BENCHMARK")
    for name, filename, summary in BENCHES:
        # The benchmark's own options are parsed when it runs: loading its file here would
        # import numba and the peers into every fireline command's start-up (seconds each).
        q = benches.add_parser(name, help=summary, add_help=False, prefix_chars="+")
        q.add_argument("rest", nargs="*")
        q.set_defaults(run=_runner(name, filename, summary))


def _runner(name: str, filename: str, summary: str) -> Callable[[argparse.Namespace], int]:
    def run(args: argparse.Namespace) -> int:
        where = argparse.ArgumentParser(add_help=False)
        where.add_argument("--bench-dir")
        bench_dir = where.parse_known_args(args.rest)[0].bench_dir
        module = _load(filename, bench_dir)
        if module is None or not hasattr(module, "main"):
            looked = ", ".join(str(d) for d in _bench_dirs(bench_dir))
            return fail(f"benchmark file {filename} not found (looked in {looked})")
        parser = argparse.ArgumentParser(prog=f"fireline bench {name}", description=summary)
        parser.add_argument("--bench-dir", help="the directory holding the benchmark files")
        module.add_arguments(parser)
        code: int = module.main(parser.parse_args(args.rest))
        return code

    return run


def machine_line() -> str:
    model = platform.processor() or "unknown CPU"
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return (
        f"Machine: {os.cpu_count()} cores (`nproc`), {model} (/proc/cpuinfo), Python "
        f"{platform.python_version()}, load average {load:.1f} at the end (shared machine)."
    )


def write_section(path: Path, heading: str, body: str) -> None:
    """Replace the body of ``## heading`` in ``path`` (up to the next ``## ``), keeping the rest.

    >>> import tempfile
    >>> p = Path(tempfile.mkdtemp()) / "B.md"
    >>> _ = p.write_text("# B\\n\\n## A\\n\\nold\\n\\n## C\\n\\nkeep\\n")
    >>> write_section(p, "A", "new")
    >>> p.read_text()
    '# B\\n\\n## A\\n\\nnew\\n\\n## C\\n\\nkeep\\n'
    """
    text = path.read_text(encoding="utf-8") if path.exists() else ""
    lines = text.splitlines()
    marker = f"## {heading}"
    try:
        start = lines.index(marker)
    except ValueError:
        lines += ["", marker]
        start = len(lines) - 1
    end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith("## ")), len(lines))
    new = [*lines[: start + 1], "", *body.strip("\n").splitlines(), ""]
    path.write_text("\n".join(new + lines[end:]).rstrip("\n") + "\n", encoding="utf-8")


def add_ratio(lines: list[str], peer: str, ours: str) -> list[str]:
    """Add a ``peer / ours`` column to each Markdown table with both columns.

    >>> add_ratio(["| n | ours | peer |", "|---|---|---|", "| 1 | 2.0 | 3.0 |", "| 2 | 1 | - |"],
    ...           "peer", "ours")
    ['| n | ours | peer | peer / ours |', '|---|---|---|---|', '| 1 | 2.0 | 3.0 | 1.50 |', \
'| 2 | 1 | - | - |']
    """
    out: list[str] = []
    cols: tuple[int, int] | None = None
    for line in lines:
        if not line.startswith("|"):
            cols = None
            out.append(line)
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if cols is None and peer in cells and ours in cells:
            cols = (cells.index(peer), cells.index(ours))
            out.append(line.rstrip() + f" {peer.split()[0]} / {ours.split()[0]} |")
        elif cols is None:
            out.append(line)
        elif set(line.replace("|", "").strip()) <= set("-: "):
            out.append(line.rstrip() + ("---:|" if ":" in line else "---|"))
        else:
            try:
                value = f"{float(cells[cols[0]]) / float(cells[cols[1]]):.2f}"
            except (ValueError, ZeroDivisionError, IndexError):
                value = "-"
            out.append(line.rstrip() + f" {value} |")
    return out


def section_body(entry: Entry, output: str, command: Sequence[str], seconds: float) -> str:
    """A script's Markdown output as its section: its own heading dropped, then how it ran."""
    lines = output.strip("\n").splitlines()
    if lines and lines[0].strip() == f"## {entry.heading}":
        lines = lines[1:]
    if entry.ratio is not None:
        lines = add_ratio(lines, *entry.ratio)
    if not any(line.startswith("|") for line in lines):
        # Plain columns, not a Markdown table: kept as printed.
        lines = ["```", *lines, "```"]
    return "\n".join(
        [
            *lines,
            "",
            f"How measured: {entry.how}. Command (run by `fireline bench`, {seconds:.0f} s): "
            f"`{shlex.join(command)}`.",
            "",
            machine_line(),
        ]
    )


def run_all(args: argparse.Namespace) -> int:
    if args.list:
        for e in ENTRIES:
            print(f"{e.name:20} ## {e.heading}  ({e.how})")
        return EXIT_OK
    known = {e.name for e in ENTRIES}
    unknown = [n for n in args.only if n not in known]
    if unknown:
        return fail(
            f"unknown benchmark {', '.join(unknown)}; known: {', '.join(sorted(known))}",
            EXIT_BAD_INPUT,
        )
    chosen = [e for e in ENTRIES if not args.only or e.name in args.only]
    md = Path(args.write) if args.write else Path(__file__).resolve().parents[2] / "BENCHMARKS.md"
    failed: list[str] = []
    for entry in chosen:
        extra = entry.quick if args.quick else entry.full
        print(f"== fireline bench: {entry.name} ({'quick' if args.quick else 'full'})",
              file=sys.stderr, flush=True)  # fmt: skip
        code = _run_entry(entry, extra, args, md)
        if code is None:
            print(f"   {entry.name}: no benchmark file, skipped", file=sys.stderr)
        elif code != 0:
            failed.append(entry.name)
    if failed:
        return fail(f"benchmarks failed: {', '.join(failed)} (their sections are unchanged)", 1)
    return EXIT_OK


def _run_entry(
    entry: Entry, extra: Sequence[str], args: argparse.Namespace, md: Path
) -> int | None:
    if entry.kind == "module":
        module = _load(entry.target, args.bench_dir)
        if module is None:
            return None
        parser = argparse.ArgumentParser(prog=f"fireline bench {entry.name}")
        module.add_arguments(parser)
        argv = [*extra] + ([] if args.dry_run else ["--write", str(md)])
        code: int = module.main(parser.parse_args(argv))
        return code
    if entry.kind == "script":
        path = _find(entry.target, args.bench_dir)
        if path is None:
            return None
        command = [sys.executable, str(path), *extra]
        shown = ["python", f"benchmarks/{entry.target}", *extra]
    else:
        command = [sys.executable, "-m", "gcs.cli", entry.target, *extra]
        shown = ["fireline", entry.target, *extra]
    began = time.monotonic()
    root = str(Path(__file__).resolve().parents[2])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([root, os.environ.get("PYTHONPATH", "")])}
    done = subprocess.run(command, capture_output=True, text=True, env=env, cwd=root, check=False)
    sys.stderr.write(done.stderr[-2000:])
    if done.returncode != 0:
        print(f"   {entry.name} exited with {done.returncode}", file=sys.stderr)
        return done.returncode
    body = section_body(entry, done.stdout, shown, time.monotonic() - began)
    print(f"## {entry.heading}\n\n{body}\n")
    if not args.dry_run:
        write_section(md, entry.heading, body)
    return 0
