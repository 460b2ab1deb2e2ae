"""Payloads of ground control (``gcs/...``)."""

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

INCIDENT_STATES = ("new", "assigned", "en_route", "extinguishing", "out", "unreachable")

INCIDENTS: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "fireline.gcs.Incidents",
    "description": "The whole incident list, published whenever it changes. A cell listed in "
    "an incident acknowledges the alerts of its node.",
    "type": "object",
    "required": ["version", "stamp_ns", "incidents"],
    "additionalProperties": False,
    "properties": {
        "version": {"const": VERSION},
        "stamp_ns": {"type": "integer", "minimum": 0},
        "incidents": {
            "type": "array",
            "items": {
                "type": "object",
                "required": ["id", "cells", "state", "first_seen_ns", "reported_by"],
                "additionalProperties": True,
                "properties": {
                    "id": {"type": "string"},
                    "cells": {"type": "array", "items": _CELL},
                    "state": {"enum": list(INCIDENT_STATES)},
                    "first_seen_ns": {"type": "integer", "minimum": 0},
                    "first_seen_sim_s": {"type": "number"},
                    "reported_by": {"type": "array", "items": _CELL},
                    "vehicle": {"type": ["integer", "null"]},
                    "reason": {"type": ["string", "null"]},
                },
            },
        },
    },
}

VEHICLE: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "fireline.gcs.Vehicle",
    "description": "A vehicle as ground control sees it over MAVLink.",
    "type": "object",
    "required": ["version", "sysid", "stamp_ns", "link", "mode", "armed"],
    "additionalProperties": True,
    "properties": {
        "version": {"const": VERSION},
        "sysid": {"type": "integer", "minimum": 1, "maximum": 255},
        "stamp_ns": {"type": "integer", "minimum": 0},
        "link": {"enum": ["connecting", "ok", "lost"]},
        "mode": {"type": "string"},
        "armed": {"type": "boolean"},
        "lat_deg": {"type": ["number", "null"]},
        "lon_deg": {"type": ["number", "null"]},
        "battery_pct": {"type": ["number", "null"]},
        "mission_seq": {"type": ["integer", "null"]},
        "mission_total": {"type": ["integer", "null"]},
        "incident": {"type": ["string", "null"]},
    },
}

SCHEMAS = (
    PayloadSchema(name="fireline.gcs.Incidents", pattern="gcs/incidents", schema=INCIDENTS),
    PayloadSchema(name="fireline.gcs.Vehicle", pattern="gcs/vehicles/*", schema=VEHICLE),
)
