"""Cells to waypoints, the mission model (MAVLink mission items) and mission files."""

from missions._errors import GeoreferenceError, MissionError, MissionFileError, MissionItemError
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
    "from_item_int",
    "to_item_int",
]
