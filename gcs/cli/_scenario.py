"""Drill scenarios: a TOML file, validated against a JSON Schema, into frozen values.

A scenario names everything a drill needs -- the map (a file, or generated from a seed), its
georeference, the base, the vehicles, the ignitions, wind, obstacles added during the drill,
sensor failures, link impairment, the planner and the speed-up -- so that the same file gives
the same drill. Errors name the field (``ignitions[1].cell``) and say what was expected.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from gcs._errors import GcsError

_CELL: dict[str, Any] = {
    "type": "array",
    "items": {"type": "integer", "minimum": 0},
    "minItems": 2,
    "maxItems": 2,
}
_TIMED_CELL: dict[str, Any] = {
    "type": "object",
    "required": ["cell", "at_s"],
    "additionalProperties": False,
    "properties": {"cell": _CELL, "at_s": {"type": "number", "minimum": 0}},
}

SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "fireline.Scenario",
    "type": "object",
    "required": ["map", "base", "vehicles", "ignitions"],
    "additionalProperties": False,
    "properties": {
        "name": {"type": "string"},
        "description": {"type": "string"},
        "seed": {"type": "integer", "minimum": 0},
        "speedup": {"type": "number", "exclusiveMinimum": 0, "maximum": 1000},
        "duration_s": {"type": "number", "exclusiveMinimum": 0},
        "planner": {"type": "string"},
        "map": {
            "type": "object",
            "additionalProperties": False,
            "properties": {
                "file": {"type": "string"},
                "generate": {
                    "type": "object",
                    "additionalProperties": False,
                    "required": ["width", "height"],
                    "properties": {
                        "width": {"type": "integer", "minimum": 4, "maximum": 4096},
                        "height": {"type": "integer", "minimum": 4, "maximum": 4096},
                        "seed": {"type": "integer", "minimum": 0},
                        "obstacle_density": {"type": "number", "minimum": 0, "maximum": 0.5},
                    },
                },
                "origin": {
                    "type": "array",
                    "items": {"type": "number"},
                    "minItems": 2,
                    "maxItems": 2,
                },
                "cell_size_m": {"type": "number", "exclusiveMinimum": 0},
                "rotation_deg": {"type": "number"},
            },
            "oneOf": [{"required": ["file"]}, {"required": ["generate"]}],
        },
        "base": {
            "type": "object",
            "required": ["cell"],
            "additionalProperties": False,
            "properties": {"cell": _CELL},
        },
        "vehicles": {
            "type": "array",
            "minItems": 1,
            "maxItems": 16,
            "items": {
                "type": "object",
                "additionalProperties": False,
                "properties": {
                    "cell": _CELL,
                    "steering": {"enum": ["skid", "ackermann"]},
                },
            },
        },
        "ignitions": {"type": "array", "items": _TIMED_CELL},
        "obstacles": {"type": "array", "items": _TIMED_CELL},
        "sensor_failures": {"type": "array", "items": _TIMED_CELL},
        "fire": {
            "type": "object",
            "additionalProperties": False,
            "properties": {
                "step_s": {"type": "number", "exclusiveMinimum": 0, "maximum": 3600},
                "burn_time_s": {"type": "number", "exclusiveMinimum": 0, "maximum": 86400},
            },
        },
        "pump": {
            "type": "object",
            "additionalProperties": False,
            "properties": {
                "reach_m": {"type": "number", "exclusiveMinimum": 0, "maximum": 200},
                "extinguish_time_s": {"type": "number", "exclusiveMinimum": 0, "maximum": 3600},
                "pumping_s": {"type": "number", "exclusiveMinimum": 0, "maximum": 3600},
            },
        },
        "wind": {
            "type": "object",
            "additionalProperties": False,
            "properties": {
                "speed_m_s": {"type": "number", "minimum": 0, "maximum": 40},
                "from_deg": {"type": "number"},
            },
        },
        "link": {
            "type": "object",
            "additionalProperties": False,
            "properties": {
                "drop": {"type": "number", "minimum": 0, "maximum": 0.9},
                "latency_ms": {"type": "number", "minimum": 0, "maximum": 5000},
                "duplicate": {"type": "number", "minimum": 0, "maximum": 0.9},
                "reorder": {"type": "number", "minimum": 0, "maximum": 0.9},
            },
        },
    },
}

Cell = tuple[int, int]


class ScenarioError(GcsError):
    def __init__(self, *, source: str, reason: str) -> None:
        self.source, self.reason = source, reason
        super().__init__(f"scenario {source}: {reason}")


@dataclass(frozen=True, slots=True, kw_only=True)
class TimedCell:
    cell: Cell
    at_s: float


@dataclass(frozen=True, slots=True, kw_only=True)
class VehicleSpec:
    cell: Cell
    steering: str = "skid"


@dataclass(frozen=True, slots=True, kw_only=True)
class LinkImpairment:
    drop: float = 0.0
    latency_ms: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0


@dataclass(frozen=True, slots=True, kw_only=True)
class Scenario:
    name: str
    source: str
    map_file: Path | None
    generate: dict[str, Any] | None
    origin_lat_deg: float
    origin_lon_deg: float
    cell_size_m: float
    rotation_deg: float
    base: Cell
    vehicles: tuple[VehicleSpec, ...]
    ignitions: tuple[TimedCell, ...]
    obstacles: tuple[TimedCell, ...] = ()
    sensor_failures: tuple[TimedCell, ...] = ()
    fire_step_s: float = 30.0
    burn_time_s: float = 30.0
    pump_reach_m: float = 15.0
    extinguish_time_s: float = 10.0
    pumping_s: float = 30.0
    wind_speed_m_s: float = 0.0
    wind_from_deg: float = 0.0
    link: LinkImpairment = field(default_factory=LinkImpairment)
    planner: str = "auto"
    speedup: float = 20.0
    duration_s: float = 1800.0
    seed: int = 0


def _cell(value: list[int]) -> Cell:
    return (int(value[0]), int(value[1]))


def _timed(items: list[dict[str, Any]]) -> tuple[TimedCell, ...]:
    return tuple(
        TimedCell(cell=(int(i["cell"][0]), int(i["cell"][1])), at_s=float(i["at_s"])) for i in items
    )


def parse_scenario(
    text: str, *, source: str = "<scenario>", base_dir: Path | None = None
) -> Scenario:
    """Parse and validate a scenario written in TOML.

    Raises
    ------
    ScenarioError
        Naming the field and what was wrong, for bad TOML or any value the schema refuses.
    """
    import jsonschema

    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(source=source, reason=f"not valid TOML: {exc}") from None
    validator = jsonschema.Draft202012Validator(SCHEMA)
    errors = sorted(validator.iter_errors(raw), key=lambda e: (len(e.path), list(map(str, e.path))))
    if errors:
        first = errors[0]
        where = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in first.path).lstrip(".")
        raise ScenarioError(source=source, reason=f"{where or '(top level)'}: {first.message}")
    m = raw["map"]
    map_file = None
    if "file" in m:
        map_file = Path(m["file"])
        if not map_file.is_absolute() and base_dir is not None:
            map_file = base_dir / map_file
    origin = m.get("origin", [-35.363261, 149.165230])
    if not (-90 <= origin[0] <= 90 and -180 <= origin[1] <= 180):
        raise ScenarioError(
            source=source, reason=f"map.origin {origin} is not a latitude, longitude"
        )
    wind = raw.get("wind", {})
    fire = raw.get("fire", {})
    pump = raw.get("pump", {})
    return Scenario(
        name=raw.get("name", Path(source).stem),
        source=source,
        map_file=map_file,
        generate=m.get("generate"),
        origin_lat_deg=float(origin[0]),
        origin_lon_deg=float(origin[1]),
        cell_size_m=float(m.get("cell_size_m", 10.0)),
        rotation_deg=float(m.get("rotation_deg", 0.0)),
        base=(int(raw["base"]["cell"][0]), int(raw["base"]["cell"][1])),
        vehicles=tuple(
            VehicleSpec(
                cell=_cell(v.get("cell", raw["base"]["cell"])),
                steering=v.get("steering", "skid"),
            )
            for v in raw["vehicles"]
        ),
        ignitions=_timed(raw["ignitions"]),
        obstacles=_timed(raw.get("obstacles", [])),
        sensor_failures=_timed(raw.get("sensor_failures", [])),
        fire_step_s=float(fire.get("step_s", 30.0)),
        burn_time_s=float(fire.get("burn_time_s", 30.0)),
        pump_reach_m=float(pump.get("reach_m", 15.0)),
        extinguish_time_s=float(pump.get("extinguish_time_s", 10.0)),
        pumping_s=float(pump.get("pumping_s", 30.0)),
        wind_speed_m_s=float(wind.get("speed_m_s", 0.0)),
        wind_from_deg=float(wind.get("from_deg", 0.0)),
        link=LinkImpairment(**raw.get("link", {})),
        planner=raw.get("planner", "auto"),
        speedup=float(raw.get("speedup", 20.0)),
        duration_s=float(raw.get("duration_s", 1800.0)),
        seed=int(raw.get("seed", 0)),
    )


def load_scenario(path: str | None) -> Scenario:
    """A scenario file, or the bundled default when ``path`` is None."""
    if path is None:
        ref = resources.files("gcs.cli").joinpath("scenarios/default.toml")
        return parse_scenario(ref.read_text(encoding="utf-8"), source="default")
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(source=str(p), reason=f"cannot read: {exc}") from None
    return parse_scenario(text, source=str(p), base_dir=p.parent)
