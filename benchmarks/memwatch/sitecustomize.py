"""Memory watch for the soak: imported at start-up by every Python process that has this folder
on its ``PYTHONPATH`` (``benchmarks/soak.py --trace-memory DIR`` puts it there).

With ``FIRELINE_MEMWATCH_DIR`` set, a daemon thread writes ``<dir>/<name>-<pid>.jsonl`` every
``FIRELINE_MEMWATCH_S`` wall seconds (only in the parts named in ``FIRELINE_MEMWATCH_ONLY``,
comma-separated, when that is set): VmRSS, glibc's malloc totals (``mallinfo2``: bytes in use
and bytes free but held), what ``tracemalloc`` traces (Python's own allocations only), the
largest growth by source line against the first snapshot, and the object counts by type that
grew. RSS minus what malloc holds is mapped memory outside malloc (thread stacks, code); malloc
in use minus what tracemalloc traces is native allocation (Zenoh's Rust side, C extensions).

tracemalloc hooks every allocation, also those Zenoh's threads make through Python; in ground
control (a busy asyncio loop fed by Zenoh callbacks) two traced runs stopped making progress
after the first sample. There, use ``FIRELINE_MEMWATCH_FRAMES=0``: object counts and malloc
totals only, no tracemalloc, no measurable slow-down.
"""

from __future__ import annotations

import ctypes
import gc
import json
import os
import sys
import threading
import time
import tracemalloc
from collections import Counter
from pathlib import Path


class _MallInfo2(ctypes.Structure):
    _fields_ = [
        (n, ctypes.c_size_t)
        for n in (
            "arena", "ordblks", "smblks", "hblks", "hblkhd", "usmblks", "fsmblks", "uordblks",
            "fordblks", "keepcost",
        )
    ]  # fmt: skip


def _mallinfo() -> dict[str, int]:
    try:
        libc = ctypes.CDLL("libc.so.6")
        libc.mallinfo2.restype = _MallInfo2
        m = libc.mallinfo2()
    except (OSError, AttributeError):
        return {}
    return {
        "malloc_in_use_kib": (m.uordblks + m.hblkhd) // 1024,
        "malloc_free_held_kib": m.fordblks // 1024,
        "malloc_mmapped_kib": m.hblkhd // 1024,
    }


def _status() -> dict[str, int]:
    """VmRSS and its anonymous and file-backed parts, and the threads the kernel counts."""
    out = {}
    for line in Path("/proc/self/status").read_text().splitlines():
        name, _, value = line.partition(":")
        if name in ("VmRSS", "RssAnon", "RssFile", "Threads"):
            out[name] = int(value.split()[0])
    return out


def _name() -> str:
    words = [
        w.decode(errors="replace")
        for w in Path("/proc/self/cmdline").read_bytes().split(b"\0")
        if w
    ]
    if "gcs.cli" in words:
        rest = words[words.index("gcs.cli") + 1 :]
        inst = rest[rest.index("-I") + 1] if "-I" in rest else ""
        return f"{rest[0]}{inst}" if rest else "fireline"
    return Path(words[-1]).stem if words else "python"


def _types() -> tuple[Counter[str], Counter[str]]:
    """Objects the collector tracks, by type: how many, and their shallow size in KiB."""
    counts: Counter[str] = Counter()
    sizes: Counter[str] = Counter()
    for o in gc.get_objects():
        name = type(o).__qualname__
        counts[name] += 1
        sizes[name] += sys.getsizeof(o)
    return counts, Counter({k: v // 1024 for k, v in sizes.items()})


def _watch(out: Path, every_s: float, frames: int) -> None:
    base_snap: tracemalloc.Snapshot | None = None
    base_types: Counter[str] = Counter()
    base_sizes: Counter[str] = Counter()
    began = time.monotonic()
    n = 0
    while True:
        time.sleep(every_s)
        n += 1
        tracing = tracemalloc.is_tracing()
        snap = (
            tracemalloc.take_snapshot().filter_traces(
                (
                    tracemalloc.Filter(False, tracemalloc.__file__),
                    tracemalloc.Filter(False, __file__),
                )
            )
            if tracing
            else None
        )
        types, sizes = _types()
        traced, peak = tracemalloc.get_traced_memory()
        row: dict[str, object] = {
            "t_s": round(time.monotonic() - began, 1),
            **_status(),
            "traced_kib": traced // 1024,
            "traced_peak_kib": peak // 1024,
            "threads": threading.active_count(),
            "gc_objects": sum(types.values()),
            **_mallinfo(),
        }
        # The baseline is the second sample: the first may still be importing.
        if n <= 2:
            base_snap, base_types, base_sizes = snap, types, sizes
        row["grew_by_type"] = (types - base_types).most_common(15)
        row["grew_kib_by_type"] = (sizes - base_sizes).most_common(15)
        row["most_kib_by_type"] = sizes.most_common(15)
        if snap is not None and base_snap is not None:
            key = "traceback" if frames > 1 else "lineno"
            row["grew_by_line"] = [
                {"where": " <- ".join(map(str, reversed(s.traceback))), "kib": s.size_diff // 1024,
                 "count": s.count_diff}
                for s in snap.compare_to(base_snap, key)[:20]
            ]  # fmt: skip
            row["largest_by_line"] = [
                {"where": str(s.traceback[0]), "kib": s.size // 1024, "count": s.count}
                for s in snap.statistics("lineno")[:20]
            ]
        with out.open("a") as f:
            f.write(json.dumps(row) + "\n")


def _start() -> None:
    where = os.environ.get("FIRELINE_MEMWATCH_DIR")
    if not where:
        return
    only = os.environ.get("FIRELINE_MEMWATCH_ONLY")
    if only and _name() not in only.split(","):
        return
    frames = int(os.environ.get("FIRELINE_MEMWATCH_FRAMES", "1"))
    if frames > 0:  # 0: no tracemalloc (it slows a busy part down), counts and malloc only
        tracemalloc.start(frames)
    out = Path(where) / f"{_name()}-{os.getpid()}.jsonl"
    every_s = float(os.environ.get("FIRELINE_MEMWATCH_S", "30"))
    threading.Thread(
        target=_watch, args=(out, every_s, frames), daemon=True, name="memwatch"
    ).start()


if "pytest" not in sys.modules:
    _start()
