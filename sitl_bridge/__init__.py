"""The simulated world: terrain and fire, the sensor network, simulated UGVs, the SITL bridge."""

from sitl_bridge._fire import BURNING, BURNT, NO_FUEL, UNBURNT, Fire, FireParams, Wind, wind_factor
from sitl_bridge._impairment import ImpairedQueue, Impairment
from sitl_bridge._mission_server import MissionResult, MissionServer
from sitl_bridge._rover import ACKERMANN, SKID_STEER, Mode, Obstacles, Rover, RoverProfile
from sitl_bridge._rover_errors import AttachError, ProtocolStateError, RoverConfigError, RoverError
from sitl_bridge._rover_mavlink import (
    BASE_PORT,
    RoverConfig,
    RoverSim,
    TraceEvent,
    running_rover,
)
from sitl_bridge._sensors import RELAYS, SensorNetwork, SensorParams
from sitl_bridge._sim_process import Ignition, SimConfig, SimProcess, SimSummary
from sitl_bridge._sitl_attach import AttachState, SitlAttach
from sitl_bridge._terrain import Density, Terrain, Vegetation, read_terrain
from sitl_bridge._world import CommandError, PumpParams, Sample, VehicleTruth, World, WorldError

__all__ = [
    "ACKERMANN",
    "BASE_PORT",
    "BURNING",
    "BURNT",
    "NO_FUEL",
    "RELAYS",
    "SKID_STEER",
    "UNBURNT",
    "AttachError",
    "AttachState",
    "CommandError",
    "Density",
    "Fire",
    "FireParams",
    "Ignition",
    "ImpairedQueue",
    "Impairment",
    "MissionResult",
    "MissionServer",
    "Mode",
    "Obstacles",
    "ProtocolStateError",
    "PumpParams",
    "Rover",
    "RoverConfig",
    "RoverConfigError",
    "RoverError",
    "RoverProfile",
    "RoverSim",
    "Sample",
    "SensorNetwork",
    "SensorParams",
    "SimConfig",
    "SimProcess",
    "SimSummary",
    "SitlAttach",
    "Terrain",
    "TraceEvent",
    "Vegetation",
    "VehicleTruth",
    "Wind",
    "World",
    "WorldError",
    "read_terrain",
    "running_rover",
    "wind_factor",
]
