"""gcs's public surface: a sorted __all__, every name importable, nothing loaded before use."""

from __future__ import annotations

import subprocess
import sys

import gcs


def test_all_is_sorted_and_every_name_resolves() -> None:
    assert gcs.__all__ == sorted(gcs.__all__)
    assert set(gcs.__all__) == set(gcs._WHERE)
    for name in gcs.__all__:
        assert getattr(gcs, name) is not None


def test_importing_the_cli_does_not_load_numpy() -> None:
    code = "import sys, gcs.cli; print('numpy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
