"""What every benchmark's section of BENCHMARKS.md shares: the machine line, the rewrite.

They are ``fireline bench``'s own (``gcs/cli/_bench.py``), so a benchmark run alone writes its
section exactly as ``fireline bench`` does.
"""

from __future__ import annotations

from pathlib import Path

from gcs.cli._bench import machine_line as machine
from gcs.cli._bench import write_section

REPO = Path(__file__).resolve().parents[1]

__all__ = ["REPO", "machine", "write_section"]
