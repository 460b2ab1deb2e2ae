"""Cells to waypoints, the mission model (MAVLink mission items) and mission files."""

from missions._errors import GeoreferenceError, MissionError, MissionFileError, MissionItemError
from missions._geo import (
    cell_to_latlon,
    enu_to_grid,
    grid_m_to_latlon,
    grid_to_enu,
    latlon_to_cell,
    latlon_to_grid_m,
)
from missions._items import (
    POSITIONAL,
    Cmd,
    Frame,
    ItemInt,
    MissionItem,
    MissionType,
    from_item_int,
    to_item_int,
)

__all__ = [
    "POSITIONAL",
    "Cmd",
    "Frame",
    "GeoreferenceError",
    "ItemInt",
    "MissionError",
    "MissionFileError",
    "MissionItem",
    "MissionItemError",
    "MissionType",
    "cell_to_latlon",
    "enu_to_grid",
    "from_item_int",
    "grid_m_to_latlon",
    "grid_to_enu",
    "latlon_to_cell",
    "latlon_to_grid_m",
    "to_item_int",
]
