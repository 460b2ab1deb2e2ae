"""The simulated world: terrain and fire, the sensor network, simulated UGVs, the SITL bridge."""

from sitl_bridge._impairment import ImpairedQueue, Impairment
from sitl_bridge._mission_server import MissionResult, MissionServer
from sitl_bridge._rover import ACKERMANN, SKID_STEER, Mode, Obstacles, Rover, RoverProfile
from sitl_bridge._rover_errors import AttachError, ProtocolStateError, RoverConfigError, RoverError
from sitl_bridge._rover_mavlink import BASE_PORT, RoverConfig, RoverSim, running_rover
from sitl_bridge._sitl_attach import AttachState, SitlAttach

__all__ = [
    "ACKERMANN",
    "BASE_PORT",
    "SKID_STEER",
    "AttachError",
    "AttachState",
    "ImpairedQueue",
    "Impairment",
    "MissionResult",
    "MissionServer",
    "Mode",
    "Obstacles",
    "ProtocolStateError",
    "Rover",
    "RoverConfig",
    "RoverConfigError",
    "RoverError",
    "RoverProfile",
    "RoverSim",
    "SitlAttach",
    "running_rover",
]
