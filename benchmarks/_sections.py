"""What every benchmark's section of BENCHMARKS.md shares: the machine line, the rewrite."""

from __future__ import annotations

import contextlib
import os
import platform
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def machine() -> str:
    """``nproc``, the CPU model from /proc/cpuinfo, Python, and the load when measured."""
    model = platform.processor() or "unknown CPU"
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return (
        f"Machine: {os.cpu_count()} cores (`nproc`), {model} (/proc/cpuinfo), Python "
        f"{platform.python_version()}, load average {load:.1f} when it finished (shared with "
        "other jobs)."
    )


def write_section(path: Path, heading: str, body: str) -> None:
    """Replace the body of ``## heading`` in ``path`` (up to the next ``## ``), keeping the rest."""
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
