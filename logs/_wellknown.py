"""Foxglove's well-known messages, so a recording opens in Foxglove with no plugin.

The JSON Schemas follow Foxglove's published definitions (https://docs.foxglove.dev/docs/
visualization/message-schemas/, generated in the ``foxglove-sdk`` repository as
``schemas/jsonschema/*.json``): ``foxglove.LocationFix`` for vehicle positions on the Map
panel, ``foxglove.Grid`` for the forest (fire and obstacles) in the 3D panel, and
``foxglove.Log`` for STATUSTEXT and the recorder's own notes. The installed ``foxglove-sdk``
wheel ships these schemas only as compiled protobuf descriptors, not as JSON Schema, so they
are written out here, and a test validates every message built below against them. Where they
differ from the published files they are stricter (Grid lists its fields as required, colour
components are bounded to 0..1), so a message valid here is valid there.

Messages are plain JSON-able dicts, built by pure functions from the Fireline payloads.
"""

from __future__ import annotations

import base64
from dataclasses import dataclass, field
from typing import Any

_TIME: dict[str, Any] = {
    "type": "object",
    "title": "time",
    "properties": {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999},
    },
}
_VECTOR3: dict[str, Any] = {
    "title": "foxglove.Vector3",
    "type": "object",
    "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}},
    "required": ["x", "y", "z"],
}
_COLOR: dict[str, Any] = {
    "title": "foxglove.Color",
    "type": "object",
    "properties": {c: {"type": "number", "minimum": 0, "maximum": 1} for c in "rgba"},
    "required": ["r", "g", "b", "a"],
}


def _enum(title: str, names: tuple[str, ...]) -> dict[str, Any]:
    return {"title": title, "oneOf": [{"title": n, "const": i} for i, n in enumerate(names)]}


LOCATION_FIX: dict[str, Any] = {
    "title": "foxglove.LocationFix",
    "description": "A navigation satellite fix for any Global Navigation Satellite System",
    "type": "object",
    "properties": {
        "timestamp": _TIME,
        "frame_id": {"type": "string"},
        "latitude": {"type": "number", "description": "Latitude in degrees"},
        "longitude": {"type": "number", "description": "Longitude in degrees"},
        "altitude": {"type": "number", "description": "Altitude in meters"},
        "position_covariance": {
            "type": "array",
            "items": {"type": "number"},
            "minItems": 9,
            "maxItems": 9,
        },
        "position_covariance_type": _enum(
            "foxglove.PositionCovarianceType",
            ("UNKNOWN", "APPROXIMATED", "DIAGONAL_KNOWN", "KNOWN"),
        ),
        "heading": {"type": "number", "description": "radians, clockwise from north"},
        "velocity": _VECTOR3,
        "color": _COLOR,
        "metadata": {
            "type": "array",
            "items": {
                "title": "foxglove.KeyValuePair",
                "type": "object",
                "properties": {"key": {"type": "string"}, "value": {"type": "string"}},
                "required": ["key", "value"],
            },
        },
    },
    "required": [
        "timestamp",
        "frame_id",
        "latitude",
        "longitude",
        "altitude",
        "position_covariance",
        "position_covariance_type",
    ],
}

_NUMERIC_TYPES = (
    *("UNKNOWN", "UINT8", "INT8", "UINT16", "INT16"),
    *("UINT32", "INT32", "FLOAT32", "FLOAT64"),
)
UINT8 = 1

GRID: dict[str, Any] = {
    "title": "foxglove.Grid",
    "description": "A 2D grid of data",
    "type": "object",
    "properties": {
        "timestamp": _TIME,
        "frame_id": {"type": "string"},
        "pose": {
            "title": "foxglove.Pose",
            "type": "object",
            "properties": {
                "position": _VECTOR3,
                "orientation": {
                    "title": "foxglove.Quaternion",
                    "type": "object",
                    "properties": {c: {"type": "number"} for c in "xyzw"},
                    "required": ["x", "y", "z", "w"],
                },
            },
        },
        "column_count": {"type": "integer", "minimum": 0},
        "cell_size": {
            "title": "foxglove.Vector2",
            "type": "object",
            "properties": {"x": {"type": "number"}, "y": {"type": "number"}},
            "required": ["x", "y"],
        },
        "row_stride": {"type": "integer", "minimum": 0},
        "cell_stride": {"type": "integer", "minimum": 0},
        "fields": {
            "type": "array",
            "items": {
                "title": "foxglove.PackedElementField",
                "type": "object",
                "properties": {
                    "name": {"type": "string"},
                    "offset": {"type": "integer", "minimum": 0},
                    "type": _enum("foxglove.NumericType", _NUMERIC_TYPES),
                },
            },
        },
        "data": {"type": "string", "contentEncoding": "base64"},
    },
    "required": [
        "timestamp",
        "frame_id",
        "pose",
        "column_count",
        "cell_size",
        "row_stride",
        "cell_stride",
        "fields",
        "data",
    ],
}

LOG_LEVELS = ("UNKNOWN", "DEBUG", "INFO", "WARNING", "ERROR", "FATAL")

LOG: dict[str, Any] = {
    "title": "foxglove.Log",
    "description": "A log message",
    "type": "object",
    "properties": {
        "timestamp": _TIME,
        "level": _enum("foxglove.LogLevel", LOG_LEVELS),
        "message": {"type": "string"},
        "name": {"type": "string", "description": "Process or node name"},
        "file": {"type": "string"},
        "line": {"type": "integer", "minimum": 0},
    },
    "required": ["timestamp", "level", "message", "name", "file", "line"],
}

SCHEMAS: dict[str, dict[str, Any]] = {
    "foxglove.LocationFix": LOCATION_FIX,
    "foxglove.Grid": GRID,
    "foxglove.Log": LOG,
}

# MAV_SEVERITY (EMERGENCY 0 .. DEBUG 7) -> foxglove.LogLevel.
_SEVERITY_TO_LEVEL = (5, 5, 5, 4, 3, 2, 2, 1)


def stamp(stamp_ns: int) -> dict[str, int]:
    """Foxglove's ``time``: ``{"sec", "nsec"}``.

    >>> stamp(1_500_000_001)
    {'sec': 1, 'nsec': 500000001}
    """
    sec, nsec = divmod(stamp_ns, 1_000_000_000)
    return {"sec": sec, "nsec": nsec}


def location_fix(
    *,
    stamp_ns: int,
    frame_id: str,
    lat_deg: float,
    lon_deg: float,
    alt_m: float = 0.0,
    heading_deg: float | None = None,
    color: tuple[float, float, float, float] | None = None,
) -> dict[str, Any]:
    """A ``foxglove.LocationFix`` with unknown covariance.

    >>> fix = location_fix(stamp_ns=0, frame_id="sim/1", lat_deg=45.0, lon_deg=7.0)
    >>> fix["latitude"], fix["position_covariance_type"]
    (45.0, 0)
    """
    out: dict[str, Any] = {
        "timestamp": stamp(stamp_ns),
        "frame_id": frame_id,
        "latitude": float(lat_deg),
        "longitude": float(lon_deg),
        "altitude": float(alt_m),
        "position_covariance": [0.0] * 9,
        "position_covariance_type": 0,
    }
    if heading_deg is not None:
        import math

        out["heading"] = math.radians(heading_deg % 360.0)
    if color is not None:
        out["color"] = dict(zip("rgba", color, strict=True))
    return out


def log_message(*, stamp_ns: int, level: int, message: str, name: str) -> dict[str, Any]:
    """A ``foxglove.Log`` (``level`` as foxglove.LogLevel: 1 DEBUG .. 5 FATAL)."""
    return {
        "timestamp": stamp(stamp_ns),
        "level": level,
        "message": message,
        "name": name,
        "file": "",
        "line": 0,
    }


def statustext_log(*, stamp_ns: int, severity: int, text: str, sysid: int) -> dict[str, Any]:
    """MAVLink STATUSTEXT as a ``foxglove.Log``, MAV_SEVERITY mapped to the log level.

    >>> statustext_log(stamp_ns=0, severity=6, text="Armed", sysid=1)["level"]
    2
    """
    level = _SEVERITY_TO_LEVEL[severity] if 0 <= severity < len(_SEVERITY_TO_LEVEL) else 0
    return log_message(stamp_ns=stamp_ns, level=level, message=text, name=f"vehicle {sysid}")


# RGBA per cell state: unburnt forest faintly green, obstacles grey, fire red.
_FOREST = (34, 139, 34, 60)
_BLOCKED = (90, 90, 90, 255)
_BURNING = (230, 40, 20, 255)


@dataclass(slots=True, kw_only=True)
class WorldGrid:
    """Turns ``sim/world`` payloads into ``foxglove.Grid`` messages.

    ``blocked_added`` carries only the obstacles added since the last message, so the grid
    keeps the union of them; ``burning`` is the whole burning front each time.
    """

    cell_size_m: float = 1.0
    blocked: set[tuple[int, int]] = field(default_factory=set)

    def grid(self, world: dict[str, Any]) -> dict[str, Any]:
        """The ``foxglove.Grid`` for one validated ``sim/world`` payload."""
        width, height = int(world["width"]), int(world["height"])
        self.blocked.update((int(x), int(y)) for x, y in world["blocked_added"])
        cells = bytearray(bytes(_FOREST) * (width * height))
        for cells_of, rgba in ((self.blocked, _BLOCKED), (world["burning"], _BURNING)):
            for x, y in cells_of:
                if 0 <= x < width and 0 <= y < height:
                    at = (y * width + x) * 4
                    cells[at : at + 4] = bytes(rgba)
        return {
            "timestamp": stamp(int(world["stamp_ns"])),
            "frame_id": "world",
            "pose": {
                "position": {"x": 0.0, "y": 0.0, "z": 0.0},
                "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
            },
            "column_count": width,
            "cell_size": {"x": self.cell_size_m, "y": self.cell_size_m},
            "row_stride": width * 4,
            "cell_stride": 4,
            "fields": [
                {"name": name, "offset": i, "type": UINT8}
                for i, name in enumerate(("red", "green", "blue", "alpha"))
            ],
            "data": base64.b64encode(bytes(cells)).decode("ascii"),
        }
