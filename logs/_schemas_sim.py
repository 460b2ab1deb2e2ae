"""Payloads of the simulator (``sim/...``): ground truth that only a drill has."""

from __future__ import annotations

from typing import Any

from logs._schemas import PayloadSchema

VERSION = 1

_CELLS: dict[str, Any] = {
    "type": "array",
    "items": {
        "type": "array",
        "items": {"type": "integer", "minimum": 0},
        "minItems": 2,
        "maxItems": 2,
    },
}

VEHICLE: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "fireline.sim.Vehicle",
    "description": "A simulated vehicle's true state, for the world to act on (its pump).",
    "type": "object",
    "required": [
        "version",
        "sysid",
        "stamp_ns",
        "sim_s",
        "lat_deg",
        "lon_deg",
        "x_m",
        "y_m",
        "heading_deg",
        "speed_m_s",
        "pump_on",
    ],
    "additionalProperties": False,
    "properties": {
        "version": {"const": VERSION},
        "sysid": {"type": "integer", "minimum": 1, "maximum": 255},
        "stamp_ns": {"type": "integer", "minimum": 0},
        "sim_s": {"type": "number"},
        "lat_deg": {"type": "number", "minimum": -90, "maximum": 90},
        "lon_deg": {"type": "number", "minimum": -180, "maximum": 180},
        "x_m": {"type": "number", "description": "east of the grid's south-west corner"},
        "y_m": {"type": "number", "description": "north of the grid's south-west corner"},
        "heading_deg": {"type": "number"},
        "speed_m_s": {"type": "number"},
        "pump_on": {"type": "boolean"},
        "armed": {"type": "boolean"},
        "mode": {"type": "string"},
        "blocked": {"type": "boolean", "description": "stopped at an obstacle"},
    },
}

WORLD: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "fireline.sim.World",
    "description": "The simulated forest's ground truth: what burns, what is blocked.",
    "type": "object",
    "required": ["version", "stamp_ns", "sim_s", "width", "height", "burning", "blocked_added"],
    "additionalProperties": True,
    "properties": {
        "version": {"const": VERSION},
        "stamp_ns": {"type": "integer", "minimum": 0},
        "sim_s": {"type": "number"},
        "width": {"type": "integer", "minimum": 1},
        "height": {"type": "integer", "minimum": 1},
        "burning": _CELLS,
        "burnt_count": {"type": "integer", "minimum": 0},
        "blocked_added": _CELLS,
        "wind": {
            "type": "object",
            "properties": {
                "speed_m_s": {"type": "number", "minimum": 0},
                "from_deg": {"type": "number"},
            },
        },
    },
}

SCHEMAS = (
    PayloadSchema(name="fireline.sim.Vehicle", pattern="sim/vehicles/*", schema=VEHICLE),
    PayloadSchema(name="fireline.sim.World", pattern="sim/world", schema=WORLD),
)
