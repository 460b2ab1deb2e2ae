"""Hand-written checks for the payloads that come by the thousand, equal to their JSON Schemas.

``jsonschema`` takes about 0.1 ms per alert, and about a second per incident list at forest
scale (12,000 burning cells: the list names each twice); a fire front offers ground control
thousands of alerts a second, and the simulator, the drill and the recorder receive every
incident list and world; every vehicle's state goes out several times a second. These
functions decide the same question in plain Python, with JSON Schema's own rules
(jsonschema 4, draft 2020-12):

- ``integer`` is an ``int`` that is not a ``bool``, or a ``float`` with no fractional part
  (``3.0``); ``number`` is any ``int`` or ``float`` that is not a ``bool`` (NaN included, as
  ``json.loads`` reads it);
- ``const`` and ``enum`` compare with ``==`` except that ``True``/``False`` never equal
  ``1``/``0``;
- ``pattern`` is ``re.search`` (so ``$`` also matches before a final newline);
- ``maxLength`` counts code points.

:func:`logs.decode` trusts a ``True`` and falls back to ``jsonschema`` on ``False``, whose error
message names the field; so a check here may only say ``True`` of a payload that the schema
accepts (``tests/logs/test_schemas_fast.py`` holds each to its schema with hypothesis, both
ways).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any

_MAC = re.compile("^[0-9a-f]{64}$")


def _int(v: Any) -> bool:
    t = type(v)
    return t is int or (t is float and v.is_integer()) or (isinstance(v, int) and t is not bool)


def _num(v: Any) -> bool:
    t = type(v)
    return t is int or t is float or (isinstance(v, int | float) and t is not bool)


def _int_min(v: Any, low: int) -> bool:
    return _int(v) and v >= low


def _const(v: Any, want: int) -> bool:
    return type(v) is not bool and _num(v) and v == want


def _cell(v: Any) -> bool:
    return type(v) is list and len(v) == 2 and _int_min(v[0], 0) and _int_min(v[1], 0)


def _cells(v: Any) -> bool:
    if type(v) is not list:
        return False
    for c in v:
        # The common case, two plain ints, in one test; anything else the long way.
        if not (type(c) is list and len(c) == 2 and _int_min(c[0], 0) and _int_min(c[1], 0)):
            return False
    return True


_ALERT_REQUIRED = frozenset(("version", "x", "y", "seq", "stamp_ns", "sim_s", "temperature_c",
                             "rule"))  # fmt: skip
_ALERT_KEYS = _ALERT_REQUIRED | {"threshold_c", "rise_c_per_min", "relay", "signature"}
_RELAY_KEYS = frozenset(("via", "cluster_head", "quadrant", "actor", "corner"))
_RULES = ("threshold", "rate_of_rise")
_VIAS = ("direct", "cluster_head", "corner")


def _relay(r: Any) -> bool:
    if type(r) is not dict or "via" not in r or not r.keys() <= _RELAY_KEYS:
        return False
    via = r["via"]
    if type(via) is not str or via not in _VIAS:
        return False
    if "cluster_head" in r and not _int_min(r["cluster_head"], 0):
        return False
    if "quadrant" in r and not (_int(r["quadrant"]) and 1 <= r["quadrant"] <= 4):
        return False
    if "actor" in r and not _int_min(r["actor"], 0):
        return False
    return "corner" not in r or _cell(r["corner"])


def _signature(s: Any) -> bool:
    if type(s) is not dict or s.keys() != {"key_id", "mac"}:
        return False
    key_id, mac = s["key_id"], s["mac"]
    return (
        type(key_id) is str
        and len(key_id) <= 64
        and type(mac) is str
        and _MAC.search(mac) is not None
    )


def alert_ok(obj: Any) -> bool:
    """Whether ``obj`` is a ``fireline.wsan.Alert`` (see ``logs._schemas_wsan.ALERT``).

    >>> alert_ok({"version": 1, "x": 3, "y": 4, "seq": 0, "stamp_ns": 5, "sim_s": 0.0,
    ...           "temperature_c": 80.0, "rule": "threshold"})
    True
    >>> alert_ok({"version": 1, "x": -3, "y": 4, "seq": 0, "stamp_ns": 5, "sim_s": 0.0,
    ...           "temperature_c": 80.0, "rule": "threshold"})
    False
    """
    if type(obj) is not dict:
        return False
    keys = obj.keys()
    if not (_ALERT_REQUIRED <= keys <= _ALERT_KEYS):
        return False
    rule = obj["rule"]
    if not (
        _const(obj["version"], 1)
        and _int_min(obj["x"], 0)
        and _int_min(obj["y"], 0)
        and _int_min(obj["seq"], 0)
        and _int_min(obj["stamp_ns"], 0)
        and _num(obj["sim_s"])
        and _num(obj["temperature_c"])
        and type(rule) is str
        and rule in _RULES
    ):
        return False
    if "threshold_c" in obj and not _num(obj["threshold_c"]):
        return False
    if "rise_c_per_min" in obj and not _num(obj["rise_c_per_min"]):
        return False
    if "relay" in obj and not _relay(obj["relay"]):
        return False
    return "signature" not in obj or _signature(obj["signature"])


_STATES = ("new", "assigned", "en_route", "extinguishing", "out", "unreachable")
_INCIDENT_REQUIRED = frozenset(("id", "cells", "state", "first_seen_ns", "reported_by"))
_STAMP_FIELDS = ("dispatched_ns", "mission_accepted_ns", "arrived_ns", "out_ns")


def _incident(i: Any) -> bool:
    if type(i) is not dict or not i.keys() >= _INCIDENT_REQUIRED:
        return False
    state = i["state"]
    if not (
        type(i["id"]) is str
        and type(state) is str
        and state in _STATES
        and _int_min(i["first_seen_ns"], 0)
        and _cells(i["cells"])
        and _cells(i["reported_by"])
    ):
        return False
    if "first_seen_sim_s" in i and not _num(i["first_seen_sim_s"]):
        return False
    if "vehicle" in i and not (i["vehicle"] is None or _int(i["vehicle"])):
        return False
    if "reason" in i and not (i["reason"] is None or type(i["reason"]) is str):
        return False
    for name in _STAMP_FIELDS:
        if name in i and not (i[name] is None or _int_min(i[name], 0)):
            return False
    return True


def incidents_ok(obj: Any) -> bool:
    """Whether ``obj`` is a ``fireline.gcs.Incidents`` (see ``logs._schemas_gcs.INCIDENTS``).

    >>> incidents_ok({"version": 1, "stamp_ns": 1, "incidents": [{"id": "F1",
    ...     "cells": [[1, 2]], "state": "new", "first_seen_ns": 1, "reported_by": [[1, 2]]}]})
    True
    """
    if type(obj) is not dict or obj.keys() != {"version", "stamp_ns", "incidents"}:
        return False
    incidents = obj["incidents"]
    return (
        _const(obj["version"], 1)
        and _int_min(obj["stamp_ns"], 0)
        and type(incidents) is list
        and all(_incident(i) for i in incidents)
    )


_WORLD_REQUIRED = frozenset(("version", "stamp_ns", "sim_s", "width", "height", "burning",
                             "blocked_added"))  # fmt: skip
_WORLD_COUNTS = ("burnt_count", "burning_count", "extinguished_count", "nodes_alive",
                 "nodes_total", "alerts_sent")  # fmt: skip


def world_ok(obj: Any) -> bool:
    """Whether ``obj`` is a ``fireline.sim.World`` (see ``logs._schemas_sim.WORLD``).

    >>> world_ok({"version": 1, "stamp_ns": 1, "sim_s": 0.0, "width": 4, "height": 4,
    ...           "burning": [[1, 1]], "blocked_added": []})
    True
    """
    if type(obj) is not dict or not obj.keys() >= _WORLD_REQUIRED:
        return False
    if not (
        _const(obj["version"], 1)
        and _int_min(obj["stamp_ns"], 0)
        and _num(obj["sim_s"])
        and _int_min(obj["width"], 1)
        and _int_min(obj["height"], 1)
        and _cells(obj["burning"])
        and _cells(obj["blocked_added"])
    ):
        return False
    for name in _WORLD_COUNTS:
        if name in obj and not _int_min(obj[name], 0):
            return False
    if "burning_truncated" in obj and type(obj["burning_truncated"]) is not bool:
        return False
    if "cell_size_m" in obj and not (_num(obj["cell_size_m"]) and obj["cell_size_m"] > 0):
        return False
    if "nodes_failed" in obj and not _cells(obj["nodes_failed"]):
        return False
    if "wind" in obj:
        wind = obj["wind"]
        if type(wind) is not dict:
            return False
        if "speed_m_s" in wind and not (_num(wind["speed_m_s"]) and wind["speed_m_s"] >= 0):
            return False
        if "from_deg" in wind and not _num(wind["from_deg"]):
            return False
    return True


_SIM_VEHICLE_REQUIRED = frozenset(("version", "sysid", "stamp_ns", "sim_s", "lat_deg",
                                   "lon_deg", "x_m", "y_m", "heading_deg", "speed_m_s",
                                   "pump_on"))  # fmt: skip
_SIM_VEHICLE_KEYS = _SIM_VEHICLE_REQUIRED | {"armed", "mode", "blocked"}


def _sysid(v: Any) -> bool:
    return _int(v) and 1 <= v <= 255


def sim_vehicle_ok(obj: Any) -> bool:
    """Whether ``obj`` is a ``fireline.sim.Vehicle`` (see ``logs._schemas_sim.VEHICLE``)."""
    if type(obj) is not dict or not (_SIM_VEHICLE_REQUIRED <= obj.keys() <= _SIM_VEHICLE_KEYS):
        return False
    lat, lon = obj["lat_deg"], obj["lon_deg"]
    if not (
        _const(obj["version"], 1)
        and _sysid(obj["sysid"])
        and _int_min(obj["stamp_ns"], 0)
        and _num(obj["sim_s"])
        and _num(lat)
        and -90 <= lat <= 90
        and _num(lon)
        and -180 <= lon <= 180
        and _num(obj["x_m"])
        and _num(obj["y_m"])
        and _num(obj["heading_deg"])
        and _num(obj["speed_m_s"])
        and type(obj["pump_on"]) is bool
    ):
        return False
    for name in ("armed", "blocked"):
        if name in obj and type(obj[name]) is not bool:
            return False
    return "mode" not in obj or type(obj["mode"]) is str


_GCS_VEHICLE_REQUIRED = frozenset(("version", "sysid", "stamp_ns", "link", "mode", "armed"))
_LINKS = ("connecting", "ok", "lost")
_NUM_OR_NULL = ("lat_deg", "lon_deg", "battery_pct", "heading_deg", "speed_m_s")
_INT_OR_NULL = ("mission_seq", "mission_total")


def gcs_vehicle_ok(obj: Any) -> bool:
    """Whether ``obj`` is a ``fireline.gcs.Vehicle`` (see ``logs._schemas_gcs.VEHICLE``)."""
    if type(obj) is not dict or not obj.keys() >= _GCS_VEHICLE_REQUIRED:
        return False
    link = obj["link"]
    if not (
        _const(obj["version"], 1)
        and _sysid(obj["sysid"])
        and _int_min(obj["stamp_ns"], 0)
        and type(link) is str
        and link in _LINKS
        and type(obj["mode"]) is str
        and type(obj["armed"]) is bool
    ):
        return False
    for name in _NUM_OR_NULL:
        if name in obj and not (obj[name] is None or _num(obj[name])):
            return False
    for name in _INT_OR_NULL:
        if name in obj and not (obj[name] is None or _int(obj[name])):
            return False
    if "incident" in obj and not (obj["incident"] is None or type(obj["incident"]) is str):
        return False
    if "cell" in obj:
        cell = obj["cell"]
        if not (cell is None or (type(cell) is list and len(cell) == 2 and all(map(_int, cell)))):
            return False
    if "path" in obj and not (obj["path"] is None or _cells(obj["path"])):
        return False
    if "connection" in obj and type(obj["connection"]) is not str:
        return False
    for name in ("held", "recalled"):
        if name in obj and type(obj[name]) is not bool:
            return False
    if "status_texts" in obj:
        texts = obj["status_texts"]
        if type(texts) is not list or not all(type(t) is str for t in texts):
            return False
    return True


FAST_CHECKS: dict[str, Callable[[Any], bool]] = {
    "fireline.wsan.Alert": alert_ok,
    "fireline.gcs.Incidents": incidents_ok,
    "fireline.gcs.Vehicle": gcs_vehicle_ok,
    "fireline.sim.World": world_ok,
    "fireline.sim.Vehicle": sim_vehicle_ok,
}
"""Schema name -> its hand-written check (only the high-volume payloads have one)."""
