"""Shared by the missions tests: a mission as plain JSON, and NaN-aware equality."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from missions import Mission, MissionItem

DATA = Path(__file__).parent / "data"


def _num(v: float) -> float | None:
    return None if math.isnan(v) else v


def item_json(item: MissionItem) -> dict[str, Any]:
    params = [item.param1, item.param2, item.param3, item.param4]
    params += [item.lat_deg, item.lon_deg, item.alt_m]
    return {
        "command": int(item.command),
        "frame": int(item.frame),
        "params": [_num(p) for p in params],
        "autocontinue": bool(item.autocontinue),
    }


def mission_json(m: Mission) -> dict[str, Any]:
    """The mission as the golden ``.json`` files write it (NaN as null)."""
    home = (
        None
        if m.home is None
        else {"lat_deg": m.home.lat_deg, "lon_deg": m.home.lon_deg, "alt_m": m.home.alt_m}
    )
    rp = m.fence.return_point
    return {
        "home": home,
        "items": [item_json(i) for i in m.items],
        "fence": {
            "polygons": [
                {"inclusion": p.inclusion, "vertices": [list(v) for v in p.vertices]}
                for p in m.fence.polygons
            ],
            "circles": [
                {
                    "inclusion": c.inclusion,
                    "lat_deg": c.lat_deg,
                    "lon_deg": c.lon_deg,
                    "radius_m": c.radius_m,
                }
                for c in m.fence.circles
            ],
            "return_point": None
            if rp is None
            else {"lat_deg": rp.lat_deg, "lon_deg": rp.lon_deg, "alt_m": rp.alt_m},
        },
        "rally": [{"lat_deg": r.lat_deg, "lon_deg": r.lon_deg, "alt_m": r.alt_m} for r in m.rally],
    }


def expected(name: str) -> dict[str, Any]:
    data: dict[str, Any] = json.loads((DATA / f"{name}.json").read_text())
    return data


def assert_same_mission(a: Mission, b: Mission) -> None:
    """Item by item, every field, NaN equal to NaN, floats exactly equal."""
    assert mission_json(a) == mission_json(b)
    assert len(a.items) == len(b.items)
    for x, y in zip(a.items, b.items, strict=True):
        assert item_json(x) == item_json(y)
        assert x.mission_type == y.mission_type
