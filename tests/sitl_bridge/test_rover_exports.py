"""The rover's public names are exported from ``sitl_bridge``."""

from __future__ import annotations

import sitl_bridge

ROVER_NAMES = {
    "ACKERMANN", "BASE_PORT", "SKID_STEER", "AttachError", "AttachState", "ImpairedQueue",
    "Impairment", "MissionResult", "MissionServer", "Mode", "Obstacles", "ProtocolStateError",
    "Rover", "RoverConfig", "RoverConfigError", "RoverError", "RoverProfile", "RoverSim",
    "SitlAttach", "running_rover",
}  # fmt: skip


def test_rover_names_are_exported_once() -> None:
    assert set(sitl_bridge.__all__) >= ROVER_NAMES
    assert len(sitl_bridge.__all__) == len(set(sitl_bridge.__all__))
    for name in ROVER_NAMES:
        value = getattr(sitl_bridge, name)
        if isinstance(value, type) or callable(value):
            assert value.__module__.startswith("sitl_bridge._")
