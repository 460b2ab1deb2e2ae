"""The simulated world: terrain and fire, the sensor network, simulated UGVs, the SITL bridge."""

from sitl_bridge._fire import BURNING, BURNT, NO_FUEL, UNBURNT, Fire, FireParams, Wind, wind_factor
from sitl_bridge._sensors import RELAYS, SensorNetwork, SensorParams
from sitl_bridge._sim_process import Ignition, SimConfig, SimProcess, SimSummary
from sitl_bridge._terrain import Density, Terrain, Vegetation, read_terrain
from sitl_bridge._world import CommandError, PumpParams, Sample, VehicleTruth, World, WorldError

__all__ = [
    "BURNING",
    "BURNT",
    "NO_FUEL",
    "RELAYS",
    "UNBURNT",
    "CommandError",
    "Density",
    "Fire",
    "FireParams",
    "Ignition",
    "PumpParams",
    "Sample",
    "SensorNetwork",
    "SensorParams",
    "SimConfig",
    "SimProcess",
    "SimSummary",
    "Terrain",
    "Vegetation",
    "VehicleTruth",
    "Wind",
    "World",
    "WorldError",
    "read_terrain",
    "wind_factor",
]
