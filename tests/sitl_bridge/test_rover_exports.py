"""The rover's public names are exported from ``sitl_bridge`` (sorted ``__all__``)."""

from __future__ import annotations

import sitl_bridge

ROVER_NAMES = {
    "ACKERMANN", "BASE_PORT", "SKID_STEER", "AttachError", "ImpairedQueue", "Impairment",
    "MissionResult", "MissionServer", "Mode", "Obstacles", "ProtocolStateError", "Rover",
    "RoverConfig", "RoverConfigError", "RoverError", "RoverProfile", "RoverSim",
    "SitlAttach", "running_rover",
}  # fmt: skip


def test_rover_names_are_exported() -> None:
    assert set(sitl_bridge.__all__) >= ROVER_NAMES
    for name in ROVER_NAMES:
        assert getattr(sitl_bridge, name).__module__.startswith("sitl_bridge._")


def test_all_is_sorted() -> None:
    assert list(sitl_bridge.__all__) == sorted(sitl_bridge.__all__)
