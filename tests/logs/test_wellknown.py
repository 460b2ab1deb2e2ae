"""Foxglove well-known messages built by the recorder validate against Foxglove's schemas."""

from __future__ import annotations

import base64
import json
from pathlib import Path
from typing import Any

import jsonschema
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mav

from logs._read import read_messages
from logs._record_process import Capture
from logs._recorder import Recorder
from logs._wellknown import GRID, LOCATION_FIX, LOG, SCHEMAS, WorldGrid, location_fix, stamp

VALIDATOR = jsonschema.Draft202012Validator


@pytest.mark.parametrize("name", sorted(SCHEMAS))
def test_schemas_are_valid_json_schema_with_foxglove_names(name: str) -> None:
    VALIDATOR.check_schema(SCHEMAS[name])
    assert SCHEMAS[name]["title"] == name


def test_field_names_match_the_foxglove_sdk_definitions() -> None:
    """The published definitions (shipped in foxglove-sdk as protobuf descriptors) list these
    fields; the JSON Schemas must use exactly the same names or Foxglove ignores them."""
    from foxglove.messages import Grid, LocationFix, Log

    for ours, theirs in ((LOCATION_FIX, LocationFix), (GRID, Grid), (LOG, Log)):
        descriptor = bytes(theirs.get_schema().data)
        for field in ours["properties"]:
            assert field.encode() in descriptor, (ours["title"], field)


def _drill(tmp_path: Path) -> dict[str, list[dict[str, Any]]]:
    out = tmp_path / "w.mcap"
    link = mav.MAVLink(None, srcSystem=2, srcComponent=1)
    with Recorder(out) as rec:
        cap = Capture(recorder=rec, site="drill", cell_size_m=5.0)
        vehicle = {
            "version": 1,
            "sysid": 2,
            "stamp_ns": 7,
            "link": "ok",
            "mode": "AUTO",
            "armed": True,
            "lat_deg": -33.9,
            "lon_deg": 151.2,
        }
        cap.handle("fireline/drill/gcs/vehicles/2", json.dumps(vehicle).encode(), 10)
        vehicle["lat_deg"] = None  # no fix yet: no LocationFix either
        cap.handle("fireline/drill/gcs/vehicles/2", json.dumps(vehicle).encode(), 11)
        world = {
            "version": 1,
            "stamp_ns": 20,
            "sim_s": 1.0,
            "width": 4,
            "height": 3,
            "burning": [[1, 2]],
            "blocked_added": [[0, 0], [3, 0]],
        }
        cap.handle("fireline/drill/sim/world", json.dumps(world).encode(), 20)
        world.update(stamp_ns=30, burning=[[2, 2]], blocked_added=[])
        cap.handle("fireline/drill/sim/world", json.dumps(world).encode(), 30)
        cap.handle(
            "fireline/drill/gcs/mavlink/2/rx",
            link.statustext_encode(3, b"Pump failure").pack(link),
            40,
        )
    by_topic: dict[str, list[dict[str, Any]]] = {}
    for msg in read_messages(out):
        if msg.channel.message_encoding == "json":
            by_topic.setdefault(msg.topic, []).append(json.loads(msg.data))
    return by_topic


def test_recorded_well_known_messages_validate(tmp_path: Path) -> None:
    by_topic = _drill(tmp_path)
    (fix,) = by_topic["/fix/gcs/2"]
    VALIDATOR(LOCATION_FIX).validate(fix)
    assert (fix["latitude"], fix["longitude"], fix["timestamp"]) == (-33.9, 151.2, stamp(7))
    grids = by_topic["/world/grid"]
    assert len(grids) == 2
    for grid in grids:
        VALIDATOR(GRID).validate(grid)
        assert grid["column_count"] == 4
        assert grid["cell_size"] == {"x": 5.0, "y": 5.0}
    cells = base64.b64decode(grids[1]["data"])
    assert len(cells) == 4 * 3 * 4

    def rgba(x: int, y: int) -> tuple[int, ...]:
        at = (y * 4 + x) * 4  # row-major from the south-west corner, as Foxglove's Grid
        return tuple(cells[at : at + 4])

    assert rgba(2, 2) == (230, 40, 20, 255)  # burning now
    assert rgba(1, 2)[0] == 34  # burning before, no longer in the front
    assert rgba(3, 0) == (90, 90, 90, 255)  # obstacles persist from the first message
    logs = by_topic["/log"]
    for entry in logs:
        VALIDATOR(LOG).validate(entry)
    pump = next(e for e in logs if e["message"] == "Pump failure")
    assert pump["level"] == 4
    assert pump["name"] == "vehicle 2"


def test_bad_values_fail_the_schemas() -> None:
    fix = location_fix(stamp_ns=1, frame_id="f", lat_deg=1.0, lon_deg=2.0)
    del fix["position_covariance"]
    with pytest.raises(jsonschema.ValidationError):
        VALIDATOR(LOCATION_FIX).validate(fix)
    grid = WorldGrid().grid(
        {"stamp_ns": 0, "width": 1, "height": 1, "burning": [], "blocked_added": []}
    )
    grid["fields"][0]["type"] = 42
    with pytest.raises(jsonschema.ValidationError):
        VALIDATOR(GRID).validate(grid)
