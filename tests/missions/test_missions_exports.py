"""The package's public surface is exactly its ``__all__``."""

from __future__ import annotations

import types

import missions


def test_exports_match_all() -> None:
    public = {
        name
        for name, value in vars(missions).items()
        if not name.startswith("_") and not isinstance(value, types.ModuleType)
    }
    assert public == set(missions.__all__)
    assert len(missions.__all__) == len(set(missions.__all__))


def test_every_error_is_a_mission_error() -> None:
    errors = [getattr(missions, n) for n in missions.__all__ if n.endswith("Error")]
    assert len(errors) == 6
    assert all(issubclass(e, missions.MissionError) for e in errors)
