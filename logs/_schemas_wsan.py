"""Payloads of the wireless sensor and actor network (``wsan/...``)."""

from __future__ import annotations

from typing import Any

from logs._schemas import PayloadSchema

VERSION = 1

_CELL: dict[str, Any] = {
    "type": "array",
    "items": {"type": "integer", "minimum": 0},
    "minItems": 2,
    "maxItems": 2,
}

ALERT: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "fireline.wsan.Alert",
    "description": "A sensor node saw its temperature cross its threshold. Published on "
    "wsan/alerts/<x>/<y> by the node or relayed by its cluster head; repeated until ground "
    "control lists the cell in an incident.",
    "type": "object",
    "required": ["version", "x", "y", "seq", "stamp_ns", "sim_s", "temperature_c", "rule"],
    "additionalProperties": False,
    "properties": {
        "version": {"const": VERSION},
        "x": {"type": "integer", "minimum": 0},
        "y": {"type": "integer", "minimum": 0},
        "seq": {"type": "integer", "minimum": 0, "description": "per node, counts every send"},
        "stamp_ns": {"type": "integer", "minimum": 0, "description": "UTC ns when sensed"},
        "sim_s": {"type": "number", "description": "drill time when sensed"},
        "temperature_c": {"type": "number"},
        "threshold_c": {"type": "number"},
        "rise_c_per_min": {"type": "number"},
        "rule": {"enum": ["threshold", "rate_of_rise"]},
        "relay": {
            "type": "object",
            "description": "the thesis's packets: cluster head (ch. 4 Figs. 4.5.1-2) or "
            "corner node (ch. 5)",
            "additionalProperties": False,
            "required": ["via"],
            "properties": {
                "via": {"enum": ["direct", "cluster_head", "corner"]},
                "cluster_head": {"type": "integer", "minimum": 0},
                "quadrant": {"type": "integer", "minimum": 1, "maximum": 4},
                "actor": {"type": "integer", "minimum": 0},
                "corner": _CELL,
            },
        },
        "signature": {
            "type": "object",
            "description": "per-node authentication (HMAC over the payload without this field)",
            "additionalProperties": False,
            "required": ["key_id", "mac"],
            "properties": {
                "key_id": {"type": "string", "maxLength": 64},
                "mac": {"type": "string", "pattern": "^[0-9a-f]{64}$"},
            },
        },
    },
}

READING: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "fireline.wsan.Reading",
    "description": "A node's periodic temperature (optional, high volume).",
    "type": "object",
    "required": ["version", "x", "y", "stamp_ns", "sim_s", "temperature_c"],
    "additionalProperties": False,
    "properties": {
        "version": {"const": VERSION},
        "x": {"type": "integer", "minimum": 0},
        "y": {"type": "integer", "minimum": 0},
        "stamp_ns": {"type": "integer", "minimum": 0},
        "sim_s": {"type": "number"},
        "temperature_c": {"type": "number"},
        "battery_j": {"type": "number"},
    },
}

SCHEMAS = (
    PayloadSchema(name="fireline.wsan.Alert", pattern="wsan/alerts/*/*", schema=ALERT),
    PayloadSchema(name="fireline.wsan.Reading", pattern="wsan/readings/*/*", schema=READING),
)
