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

# UTC nanoseconds of a step of an incident, or null until it happens.
_STAMP_OR_NULL: dict[str, Any] = {"type": ["integer", "null"], "minimum": 0}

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
                    "vehicle": {
                        "type": ["integer", "null"],
                        "description": "the first of the vehicles on it; once none is, the "
                        "last that was (an out fire keeps the one that put it out)",
                    },
                    "vehicles": {
                        "type": "array",
                        "items": {"type": "integer", "minimum": 1, "maximum": 255},
                        "uniqueItems": True,
                        "description": "every vehicle on it now, in the order they were sent "
                        "(a large fire takes several)",
                    },
                    "fought_by": {
                        "type": "array",
                        "items": {"type": "integer", "minimum": 1, "maximum": 255},
                        "uniqueItems": True,
                        "description": "every vehicle that reached it and pumped, first first",
                    },
                    "reason": {"type": ["string", "null"]},
                    "dispatched_ns": _STAMP_OR_NULL,
                    "mission_accepted_ns": _STAMP_OR_NULL,
                    "arrived_ns": _STAMP_OR_NULL,
                    "out_ns": _STAMP_OR_NULL,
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
        "heading_deg": {"type": ["number", "null"]},
        "speed_m_s": {"type": ["number", "null"]},
        "cell": {
            "type": ["array", "null"],
            "items": {"type": "integer"},
            "minItems": 2,
            "maxItems": 2,
            "description": "the grid cell it is in (may lie off the grid)",
        },
        "path": {
            "type": ["array", "null"],
            "items": _CELL,
            "description": "its current mission's path as the cells where its legs end (the "
            "legs between them are straight lines of planned cells)",
        },
        "connection": {"type": "string"},
        "held": {"type": "boolean"},
        "recalled": {"type": "boolean"},
        "status_texts": {"type": "array", "items": {"type": "string"}},
    },
}

COMMAND_ERRORS = (
    "bad_request",
    "unknown_vehicle",
    "unknown_incident",
    "outside_grid",
    "unknown_planner",
    "vehicle_unavailable",
    "no_path",
    "vehicle_refused",
    "timeout",
    "internal",
)

COMMAND: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "fireline.gcs.Command",
    "description": "An operator command, the payload of a query on gcs/cmd/<verb> (status, "
    "incidents, vehicles, dispatch, recall, hold, resume, replan, planner). An empty payload "
    'means {"version": 1}. Which fields a verb needs is checked by ground control.',
    "type": "object",
    "required": ["version"],
    "additionalProperties": False,
    "properties": {
        "version": {"const": VERSION},
        "vehicle": {"type": "integer", "minimum": 1, "maximum": 255},
        "incident": {"type": "string", "maxLength": 64},
        "cell": _CELL,
        "planner": {"type": "string", "maxLength": 64},
        "blocked": {"type": "array", "items": _CELL, "maxItems": 100000},
    },
}

COMMAND_REPLY: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "fireline.gcs.CommandReply",
    "description": "Ground control's reply to a query on gcs/cmd/<verb>: a result, or a typed "
    "error. It travels on the query's own key; validate it as gcs/cmd/<verb>/reply.",
    "type": "object",
    "required": ["version", "verb", "ok"],
    "additionalProperties": False,
    "properties": {
        "version": {"const": VERSION},
        "verb": {"type": "string"},
        "ok": {"type": "boolean"},
        "result": {"type": "object"},
        "error": {
            "type": "object",
            "required": ["code", "message"],
            "additionalProperties": False,
            "properties": {
                "code": {"enum": list(COMMAND_ERRORS)},
                "message": {"type": "string"},
            },
        },
    },
    "oneOf": [
        {"properties": {"ok": {"const": True}}, "required": ["result"]},
        {"properties": {"ok": {"const": False}}, "required": ["error"]},
    ],
}

SCHEMAS = (
    PayloadSchema(name="fireline.gcs.Incidents", pattern="gcs/incidents", schema=INCIDENTS),
    PayloadSchema(name="fireline.gcs.Vehicle", pattern="gcs/vehicles/*", schema=VEHICLE),
    PayloadSchema(name="fireline.gcs.Command", pattern="gcs/cmd/*", schema=COMMAND),
    PayloadSchema(
        name="fireline.gcs.CommandReply", pattern="gcs/cmd/*/reply", schema=COMMAND_REPLY
    ),
)
