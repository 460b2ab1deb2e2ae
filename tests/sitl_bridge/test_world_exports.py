"""The world's public surface: what ``sitl_bridge`` exports for the fire and the sensors."""

from __future__ import annotations

import sitl_bridge

WORLD_NAMES = {
    "BURNING", "BURNT", "NO_FUEL", "RELAYS", "UNBURNT", "CommandError", "Density", "Fire",
    "FireParams", "Ignition", "PumpParams", "Sample", "SensorNetwork", "SensorParams",
    "SimConfig", "SimProcess", "SimSummary", "Terrain", "Vegetation", "VehicleTruth", "Wind",
    "World", "WorldError", "read_terrain", "wind_factor",
}  # fmt: skip


def test_the_world_names_are_exported() -> None:
    assert set(sitl_bridge.__all__) >= WORLD_NAMES
    assert len(set(sitl_bridge.__all__)) == len(sitl_bridge.__all__)
    for name in WORLD_NAMES - {n for n in WORLD_NAMES if n.isupper()}:
        assert getattr(sitl_bridge, name).__module__.startswith("sitl_bridge._")
