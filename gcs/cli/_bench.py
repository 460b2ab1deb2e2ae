"""``fireline bench NAME``: run a benchmark from ``benchmarks/`` and optionally record it.

Table-driven: each entry names a file under ``benchmarks/`` that exposes
``add_arguments(parser)`` and ``main(args) -> int``. The benchmarks are not part of the
installed package (they need the ``bench`` extra and the repository's map data), so the file
is loaded from the checkout: ``--bench-dir`` or ``$FIRELINE_BENCHMARKS``, else
``benchmarks/`` beside this package's repository, else ``./benchmarks``.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import sys
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

from gcs.cli._args import fail

# (sub-command, file in benchmarks/, one line of help)
BENCHES: tuple[tuple[str, str, str], ...] = (
    (
        "planners",
        "planners.py",
        "Fireline's planners on the Moving AI maps against pyastar2d, tcod, scipy, networkx "
        "and python-pathfinding; D* Lite replanning; scale; cold start",
    ),
)


def _bench_dirs(explicit: str | None) -> list[Path]:
    dirs = []
    if explicit:
        dirs.append(Path(explicit))
    if os.environ.get("FIRELINE_BENCHMARKS"):
        dirs.append(Path(os.environ["FIRELINE_BENCHMARKS"]))
    dirs.append(Path(__file__).resolve().parents[2] / "benchmarks")
    dirs.append(Path.cwd() / "benchmarks")
    return dirs


def _load(filename: str, explicit: str | None) -> ModuleType | None:
    for d in _bench_dirs(explicit):
        path = d / filename
        if path.is_file():
            spec = importlib.util.spec_from_file_location(f"fireline_bench_{path.stem}", path)
            if spec is None or spec.loader is None:
                continue
            module = importlib.util.module_from_spec(spec)
            # Registered first: dataclasses look their module up while the file executes.
            sys.modules[spec.name] = module
            spec.loader.exec_module(module)
            return module
    return None


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "bench",
        help="run a benchmark (needs a checkout and the 'bench' extra)",
        description="Run one of the benchmarks in benchmarks/ and print (or record) it.",
        epilog="example: fireline bench planners --per-map 20 --write",
    )
    benches = p.add_subparsers(dest="bench", metavar="BENCHMARK", required=True)
    for name, filename, summary in BENCHES:
        q = benches.add_parser(name, help=summary, description=summary)
        q.add_argument("--bench-dir", help="the directory holding the benchmark files")
        q.set_defaults(run=_runner(filename))
        module = _load(filename, None)
        if module is not None:
            module.add_arguments(q)
        else:
            # Without the file, still parse: run() reports where it looked.
            q.add_argument("rest", nargs=argparse.REMAINDER)


def _runner(filename: str) -> Callable[[argparse.Namespace], int]:
    def run(args: argparse.Namespace) -> int:
        module = _load(filename, args.bench_dir)
        if module is None or not hasattr(module, "main"):
            looked = ", ".join(str(d) for d in _bench_dirs(args.bench_dir))
            return fail(f"benchmark file {filename} not found (looked in {looked})")
        code: int = module.main(args)
        return code

    return run
