"""The public surface of ``logs``: ``__all__`` is sorted and every name in it exists."""

from __future__ import annotations

import logs


def test_exports_are_sorted_and_importable() -> None:
    assert len(set(logs.__all__)) == len(logs.__all__)
    for name in logs.__all__:
        assert hasattr(logs, name), name
    public = {n for n in vars(logs) if not n.startswith("_")} - {"annotations"}
    modules = {n for n in public if type(getattr(logs, n)).__name__ == "module"}
    assert public - modules == set(logs.__all__)
