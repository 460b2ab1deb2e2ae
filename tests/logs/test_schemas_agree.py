"""jsonschema-rs, ``logs.decode``'s fast path, never accepts what python-jsonschema refuses.

``logs.decode`` trusts jsonschema-rs's "valid" without asking python-jsonschema, so a corner where
it accepts what the schema refuses would let a malformed payload through. It is held to
python-jsonschema over payloads that start valid and are then broken field by field (wrong types, booleans for numbers,
``3.0`` for an integer, NaN, negative numbers, missing and unknown keys, nested objects bent the
same way), parsed from JSON as a receiver parses them.
"""

from __future__ import annotations

import copy
import json
import math
from typing import Any

import jsonschema
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import logs
from logs._schemas import _fast_ok, catalogue

ALERT = {"version": 1, "x": 3, "y": 4, "seq": 7, "stamp_ns": 10**18, "sim_s": 12.5,
         "temperature_c": 91.0, "rule": "threshold", "threshold_c": 57.0, "rise_c_per_min": 1.0,
         "relay": {"via": "cluster_head", "cluster_head": 3, "quadrant": 3, "actor": 1,
                   "corner": [0, 0]},
         "signature": {"key_id": "3,4", "mac": "ab" * 32}}  # fmt: skip
INCIDENTS = {"version": 1, "stamp_ns": 5, "incidents": [
    {"id": "F1", "cells": [[1, 2], [2, 2]], "state": "en_route", "first_seen_ns": 3,
     "first_seen_sim_s": 1.5, "reported_by": [[1, 2]], "vehicle": 2, "reason": None,
     "dispatched_ns": 4, "mission_accepted_ns": None, "arrived_ns": None, "out_ns": None,
     "checking_since_ns": None, "suspect": []}]}  # fmt: skip
WORLD = {"version": 1, "stamp_ns": 5, "sim_s": 20.0, "width": 10, "height": 10,
         "burning": [[1, 1], [2, 1]], "blocked_added": [], "burnt_count": 3, "burning_count": 2,
         "burning_truncated": False, "extinguished_count": 0, "cell_size_m": 10.0,
         "nodes_alive": 100, "nodes_failed": [[0, 0]], "nodes_total": 100, "alerts_sent": 4,
         "wind": {"speed_m_s": 2.0, "from_deg": 225.0}}  # fmt: skip
SIM_VEHICLE = {"version": 1, "sysid": 1, "stamp_ns": 5, "sim_s": 1.0, "lat_deg": -35.3,
               "lon_deg": 149.1, "x_m": 10.0, "y_m": 20.0, "heading_deg": 90.0,
               "speed_m_s": 1.5, "pump_on": False, "armed": True, "mode": "AUTO",
               "blocked": False}  # fmt: skip
GCS_VEHICLE = {"version": 1, "sysid": 1, "stamp_ns": 5, "link": "ok", "mode": "AUTO",
               "armed": True, "lat_deg": -35.3, "lon_deg": 149.1, "heading_deg": None,
               "speed_m_s": 1.0, "battery_pct": 90.0, "mission_seq": 3, "mission_total": 9,
               "incident": "F1", "cell": [2, -1], "connection": "tcp:127.0.0.1:5760",
               "held": False, "recalled": False, "path": [[1, 1], [4, 4]],
               "status_texts": ["hello"]}  # fmt: skip
GOOD = {
    "fireline.wsan.Alert": ALERT,
    "fireline.gcs.Incidents": INCIDENTS,
    "fireline.sim.World": WORLD,
    "fireline.sim.Vehicle": SIM_VEHICLE,
    "fireline.gcs.Vehicle": GCS_VEHICLE,
}

ODD_VALUES = st.one_of(
    st.sampled_from([0, 1, -1, 2, 4, 5, 255, 256, 3.0, -0.0, 2.5, 1e300, math.nan, math.inf,
                     True, False, None, "", "1", "threshold", "rate_of_rise", "direct", "corner",
                     "ok", "lost", "new", "out", "a" * 65, "ab" * 32, "ab" * 32 + "\n", "AB" * 32,
                     [], [1], [1, 2], [1, -2], [1.0, 2], [True, 1], [1, 2, 3], [[1, 2]],
                     [[1, 2, 3]], [["1", 2]], {}, {"via": "direct"}, {"key_id": "k"}]),
    st.integers(),
    st.floats(allow_nan=True),
    st.text(max_size=3),
)  # fmt: skip


def _paths(obj: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix] if prefix else []
    if isinstance(obj, dict):
        for k, v in obj.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            out += _paths(v, (*prefix, i))
    return out


@st.composite
def broken(draw: st.DrawFn, good: dict[str, Any]) -> Any:
    obj = json.loads(json.dumps(good))
    for _ in range(draw(st.integers(0, 3))):
        paths = _paths(obj)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = obj
        for step in path[:-1]:
            parent = parent[step]
        action = draw(st.sampled_from(["set", "set", "set", "drop", "junk"]))
        # A copy of the odd value: the samples are shared, and a mutation inside one must
        # neither change the next example nor make a payload contain itself.
        if action == "set":
            parent[path[-1]] = copy.deepcopy(draw(ODD_VALUES))
        elif action == "drop":
            del parent[path[-1]]
        elif isinstance(parent, dict):
            name = draw(st.sampled_from(["junk", "x", "via", "cells", "wind"]))
            parent[name] = copy.deepcopy(draw(ODD_VALUES))
    # As a receiver sees it: parsed from the bytes (NaN and Infinity included).
    return json.loads(json.dumps(obj))


def _schema_says(name: str, obj: Any) -> bool:
    entry = next(e for e in catalogue() if e.name == name)
    cls = jsonschema.validators.validator_for(entry.schema)
    return bool(cls(entry.schema).is_valid(obj))


@pytest.mark.parametrize("name", sorted(GOOD))
def test_the_good_example_passes_both(name: str) -> None:
    assert _schema_says(name, GOOD[name])
    assert _fast_ok(name, json.loads(json.dumps(GOOD[name])))


@pytest.mark.parametrize("name", sorted(GOOD))
@settings(max_examples=400, deadline=None)
@given(data=st.data())
def test_jsonschema_rs_agrees_with_jsonschema(name: str, data: st.DataObject) -> None:
    obj = data.draw(broken(GOOD[name]))
    want = _schema_says(name, obj)
    # Never "valid" where the schema says no. jsonschema-rs cannot read NaN or integers beyond
    # 64 bits and says no; decode then asks python-jsonschema, so its verdict is the schema's.
    assert not _fast_ok(name, obj) or want, obj
    suffix = next(e for e in catalogue() if e.name == name).pattern.replace("*", "3")
    try:
        logs.decode(suffix, json.dumps(obj).encode())
        decoded = True
    except logs.PayloadError:
        decoded = False
    assert decoded == want, obj


def test_decode_still_names_the_field() -> None:
    # A payload jsonschema-rs refuses goes on to python-jsonschema, whose message names it.
    bad = {**ALERT, "x": True}
    with pytest.raises(logs.PayloadError, match="x: True is not of type 'integer'"):
        logs.decode("wsan/alerts/3/4", json.dumps(bad).encode())
    assert logs.decode("wsan/alerts/3/4", json.dumps(ALERT).encode()) == ALERT
