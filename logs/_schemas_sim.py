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
        "burning_count": {
            "type": "integer",
            "minimum": 0,
            "description": "all burning cells, also when the list was truncated",
        },
        "burning_truncated": {"type": "boolean"},
        "extinguished_count": {"type": "integer", "minimum": 0},
        "cell_size_m": {"type": "number", "exclusiveMinimum": 0},
        "nodes_alive": {"type": "integer", "minimum": 0},
        "nodes_failed": {
            **_CELLS,
            "description": "cells whose sensor node has failed (the coverage holes; the first "
            "10,000)",
        },
        "nodes_total": {"type": "integer", "minimum": 0},
        "alerts_sent": {"type": "integer", "minimum": 0},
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


def _request(verb: str, description: str, props: dict[str, Any], required: list[str]) -> Any:
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": f"fireline.sim.{verb.capitalize()}Request",
        "description": description + " (a query on sim/cmd/" + verb + "; the reply is a "
        "fireline.sim.CmdReply)",
        "type": "object",
        "required": ["version", *required],
        "additionalProperties": False,
        "properties": {"version": {"const": VERSION}, **props},
    }


_SOME_CELLS: dict[str, Any] = {**_CELLS, "minItems": 1, "maxItems": 1_000_000}

IGNITE = _request("ignite", "Set cells on fire now.", {"cells": _SOME_CELLS}, ["cells"])
BLOCK = _request(
    "block",
    "Add obstacles; with firebreak, also remove their fuel.",
    {"cells": _SOME_CELLS, "firebreak": {"type": "boolean"}},
    ["cells"],
)
WIND = _request(
    "wind",
    "Change the wind (from_deg: the compass direction it blows from, grid north 0).",
    {"speed_m_s": {"type": "number", "minimum": 0}, "from_deg": {"type": "number"}},
    ["speed_m_s", "from_deg"],
)
FAIL = _request(
    "fail", "Fail sensor nodes (they drop their tokens).", {"cells": _SOME_CELLS}, ["cells"]
)

CMD_ERROR_CODES = ("bad_request", "out_of_grid", "no_fuel")

CMD_REPLY: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "fireline.sim.CmdReply",
    "description": "The simulator's answer to a sim/cmd/<verb> query: ok with a result "
    "(a Zenoh reply) or a typed error (a Zenoh error reply). Replies travel on the query's key; "
    "validate them as sim/cmd/<verb>/reply.",
    "type": "object",
    "required": ["version", "verb", "ok"],
    "additionalProperties": False,
    "properties": {
        "version": {"const": VERSION},
        "verb": {"enum": ["ignite", "block", "wind", "fail"]},
        "ok": {"type": "boolean"},
        "sim_s": {"type": "number"},
        "result": {"type": "object"},
        "error": {
            "type": "object",
            "required": ["code", "message"],
            "additionalProperties": False,
            "properties": {
                "code": {"enum": list(CMD_ERROR_CODES)},
                "message": {"type": "string"},
            },
        },
    },
    "if": {"properties": {"ok": {"const": True}}},
    "then": {"required": ["result"]},
    "else": {"required": ["error"]},
}

SCHEMAS = (
    PayloadSchema(name="fireline.sim.Vehicle", pattern="sim/vehicles/*", schema=VEHICLE),
    PayloadSchema(name="fireline.sim.World", pattern="sim/world", schema=WORLD),
    PayloadSchema(name="fireline.sim.IgniteRequest", pattern="sim/cmd/ignite", schema=IGNITE),
    PayloadSchema(name="fireline.sim.BlockRequest", pattern="sim/cmd/block", schema=BLOCK),
    PayloadSchema(name="fireline.sim.WindRequest", pattern="sim/cmd/wind", schema=WIND),
    PayloadSchema(name="fireline.sim.FailRequest", pattern="sim/cmd/fail", schema=FAIL),
    PayloadSchema(name="fireline.sim.CmdReply", pattern="sim/cmd/*/reply", schema=CMD_REPLY),
)
