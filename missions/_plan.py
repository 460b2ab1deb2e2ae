"""QGroundControl ``.plan`` files (JSON), read and written, fence and rally included.

The layout QGroundControl writes (``MissionController``, ``GeoFenceController``,
``RallyPointController``; ``fileType`` "Plan", version 1)::

    {"fileType": "Plan", "version": 1, "groundStation": ...,
     "mission": {"version": 2, "firmwareType": 3, "vehicleType": 10, "cruiseSpeed": ...,
                 "hoverSpeed": ..., "plannedHomePosition": [lat, lon, alt_amsl],
                 "items": [{"type": "SimpleItem", "command": 16, "frame": 3,
                            "params": [p1, p2, p3, p4, lat, lon, alt], "autoContinue": true,
                            "doJumpId": 1, ...}]},
     "geoFence": {"version": 2, "polygons": [{"inclusion": true, "polygon": [[lat, lon], ...],
                                              "version": 1}],
                  "circles": [{"inclusion": false, "circle": {"center": [lat, lon],
                                                              "radius": r}, "version": 1}],
                  "breachReturn": [lat, lon, alt]},
     "rallyPoints": {"version": 2, "points": [[lat, lon, alt], ...]}}

A ``null`` parameter is NaN ("unset"). A ``DO_JUMP``'s param1 names its target by ``doJumpId``
(QGroundControl numbers them from 1 in item order, the same as the ArduPilot sequence number),
and is read back as the target's sequence number. Complex items (surveys, corridor scans) are
rejected: flatten them in QGroundControl first.

Reading is all or nothing, and an error names the line where the offending JSON object starts.
"""

from __future__ import annotations

import json
import json.decoder
import json.scanner
import math
from collections.abc import Callable
from typing import Any

from missions._errors import MissionFileError, MissionItemError
from missions._items import POSITIONAL, RAW_XY, Cmd, Frame, MissionItem
from missions._mission import Fence, FenceCircle, FencePolygon, Home, Mission, RallyPoint

FIRMWARE_TYPE = {"ardupilot": 3, "px4": 12}  # MAV_AUTOPILOT
VEHICLE_TYPE_GROUND_ROVER = 10  # MAV_TYPE_GROUND_ROVER
# QGroundControl's AltitudeMode for the frames a coordinate item may use.
_ALTITUDE_MODE = {
    int(Frame.GLOBAL_RELATIVE_ALT): 1,
    int(Frame.GLOBAL): 2,
    int(Frame.GLOBAL_TERRAIN_ALT): 4,
}


# -- writing -------------------------------------------------------------------------------


def _json_num(value: float) -> float | None:
    return None if math.isnan(value) else value


def _item_json(item: MissionItem, jump_id: int) -> dict[str, Any]:
    params = [
        item.param1,
        item.param2,
        item.param3,
        item.param4,
        item.lat_deg,
        item.lon_deg,
        item.alt_m,
    ]
    out: dict[str, Any] = {
        "autoContinue": bool(item.autocontinue),
        "command": int(item.command),
        "doJumpId": jump_id,
        "frame": int(item.frame),
        "params": [_json_num(p) for p in params],
        "type": "SimpleItem",
    }
    mode = _ALTITUDE_MODE.get(int(item.frame))
    if item.command in POSITIONAL and mode is not None:
        out["AMSLAltAboveTerrain"] = None
        out["Altitude"] = _json_num(item.alt_m)
        out["AltitudeMode"] = mode
    return out


def format_plan(mission: Mission, *, autopilot: str = "ardupilot") -> str:
    """A mission, its fence and rally points as QGroundControl ``.plan`` JSON."""
    if autopilot not in FIRMWARE_TYPE:
        raise ValueError(f"unknown autopilot {autopilot!r}")
    speeds = [i.param2 for i in mission.items if i.command == Cmd.DO_CHANGE_SPEED]
    body: dict[str, Any] = {
        "cruiseSpeed": speeds[0] if speeds else 2.0,
        "firmwareType": FIRMWARE_TYPE[autopilot],
        "globalPlanAltitudeMode": 1,
        "hoverSpeed": 1.0,
        "items": [_item_json(item, n) for n, item in enumerate(mission.items, start=1)],
        "vehicleType": VEHICLE_TYPE_GROUND_ROVER,
        "version": 2,
    }
    if mission.home is not None:
        h = mission.home
        body["plannedHomePosition"] = [h.lat_deg, h.lon_deg, h.alt_m]
    fence: dict[str, Any] = {
        "circles": [
            {
                "circle": {"center": [c.lat_deg, c.lon_deg], "radius": c.radius_m},
                "inclusion": c.inclusion,
                "version": 1,
            }
            for c in mission.fence.circles
        ],
        "polygons": [
            {
                "inclusion": p.inclusion,
                "polygon": [[lat, lon] for lat, lon in p.vertices],
                "version": 1,
            }
            for p in mission.fence.polygons
        ],
        "version": 2,
    }
    if mission.fence.return_point is not None:
        rp = mission.fence.return_point
        fence["breachReturn"] = [rp.lat_deg, rp.lon_deg, rp.alt_m]
    doc = {
        "fileType": "Plan",
        "geoFence": fence,
        "groundStation": "Fireline",
        "mission": body,
        "rallyPoints": {
            "points": [[p.lat_deg, p.lon_deg, p.alt_m] for p in mission.rally],
            "version": 2,
        },
        "version": 1,
    }
    return json.dumps(doc, indent=4, allow_nan=False) + "\n"


# -- reading -------------------------------------------------------------------------------


# Undocumented but stable names of the standard library's pure-Python JSON scanner (typeshed
# leaves them out).
_JSON_OBJECT: Callable[..., tuple[Any, int]] = json.decoder.JSONObject  # type: ignore[attr-defined]
_PY_MAKE_SCANNER: Callable[..., Any] = json.scanner.py_make_scanner  # type: ignore[attr-defined]


class _Located(json.JSONDecoder):
    """A JSON decoder that remembers where each object starts (the pure-Python scanner, whose
    ``parse_object`` hook the C scanner lacks; plan files are small)."""

    def __init__(self, starts: dict[int, int]) -> None:
        super().__init__(parse_constant=self._constant)

        def parse_object(s_and_end: tuple[str, int], *args: Any) -> tuple[Any, int]:
            obj, end = _JSON_OBJECT(s_and_end, *args)
            starts[id(obj)] = s_and_end[1] - 1
            return obj, end

        self.parse_object = parse_object
        self.scan_once = _PY_MAKE_SCANNER(self)

    @staticmethod
    def _constant(name: str) -> float:
        raise ValueError(f"{name} is not a JSON number")


class _Reader:
    def __init__(self, text: str, source: str) -> None:
        self.text, self.source = text, source
        self.starts: dict[int, int] = {}

    def load(self) -> Any:
        try:
            return json.loads(self.text, cls=_Located, starts=self.starts)
        except json.JSONDecodeError as exc:
            raise MissionFileError(
                source=self.source, line=exc.lineno, reason=f"not JSON: {exc.msg}"
            ) from None
        except ValueError as exc:
            raise MissionFileError(source=self.source, reason=str(exc)) from None

    def fail(self, where: str, reason: str, obj: object = None) -> MissionFileError:
        start = self.starts.get(id(obj)) if obj is not None else None
        line = None if start is None else self.text.count("\n", 0, start) + 1
        return MissionFileError(source=self.source, line=line, reason=f"{where}: {reason}")

    def obj(self, value: Any, where: str, parent: object) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise self.fail(where, "expected a JSON object", parent)
        return value

    def array(self, value: Any, where: str, parent: object) -> list[Any]:
        if not isinstance(value, list):
            raise self.fail(where, "expected a JSON array", parent)
        return value

    def number(self, value: Any, where: str, parent: object, *, null: bool = False) -> float:
        if value is None and null:
            return math.nan
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(where, f"expected a number, got {value!r}", parent)
        if not math.isfinite(value):
            raise self.fail(where, f"{value} is not finite", parent)
        return float(value)

    def latlon(self, lat: float, lon: float, where: str, parent: object) -> None:
        if not -90.0 <= lat <= 90.0:
            raise self.fail(where, f"latitude {lat} is out of range -90..90", parent)
        if not -180.0 <= lon <= 180.0:
            raise self.fail(where, f"longitude {lon} is out of range -180..180", parent)

    def point(self, value: Any, n: int, where: str, parent: object) -> list[float]:
        values = self.array(value, where, parent)
        if len(values) != n:
            raise self.fail(where, f"expected {n} numbers, got {len(values)}", parent)
        out = [self.number(v, where, parent) for v in values]
        self.latlon(out[0], out[1], where, parent)
        return out


def _item(r: _Reader, raw: Any, where: str, parent: object) -> tuple[MissionItem, int | None]:
    it = r.obj(raw, where, parent)
    kind = it.get("type")
    if kind == "ComplexItem":
        name = it.get("complexItemType", "?")
        raise r.fail(where, f"complex item {name!r} is not supported (flatten it first)", it)
    if kind != "SimpleItem":
        raise r.fail(where, f"unknown item type {kind!r}", it)
    for key in ("command", "frame", "params"):
        if key not in it:
            raise r.fail(where, f"missing {key!r}", it)
    command, frame = it["command"], it["frame"]
    if not isinstance(command, int) or command not in Cmd._value2member_map_:
        raise r.fail(where, f"unknown command {command!r}", it)
    if not isinstance(frame, int) or frame not in Frame._value2member_map_:
        raise r.fail(where, f"unknown frame {frame!r}", it)
    params = r.array(it["params"], f"{where}.params", it)
    if len(params) != 7:
        raise r.fail(where, f"params has {len(params)} values, expected 7", it)
    p = [r.number(v, f"{where}.params[{k}]", it, null=True) for k, v in enumerate(params)]
    if command not in RAW_XY and not (math.isnan(p[4]) and math.isnan(p[5])):
        r.latlon(p[4], p[5], where, it)
    auto = it.get("autoContinue", True)
    if not isinstance(auto, bool):
        raise r.fail(where, f"autoContinue {auto!r} is not true or false", it)
    jump = it.get("doJumpId")
    if jump is not None and (isinstance(jump, bool) or not isinstance(jump, int)):
        raise r.fail(where, f"doJumpId {jump!r} is not an integer", it)
    item = MissionItem(
        command=Cmd(command),
        frame=Frame(frame),
        param1=p[0],
        param2=p[1],
        param3=p[2],
        param4=p[3],
        lat_deg=p[4],
        lon_deg=p[5],
        alt_m=p[6],
        autocontinue=auto,
    )
    return item, jump


def _resolve_jumps(
    r: _Reader, items: list[MissionItem], jump_ids: list[int | None], raws: list[Any]
) -> list[MissionItem]:
    seq_of = {jid: n for n, jid in enumerate(jump_ids, start=1) if jid is not None}
    out = []
    for k, item in enumerate(items):
        if item.command == Cmd.DO_JUMP:
            target = seq_of.get(int(item.param1)) if item.param1 == int(item.param1) else None
            if target is None:
                raise r.fail(
                    f"mission.items[{k}]",
                    f"DO_JUMP to doJumpId {item.param1:g}: no such item",
                    raws[k],
                )
            item = _replace_param1(item, float(target))
        out.append(item)
    return out


def _replace_param1(item: MissionItem, value: float) -> MissionItem:
    return MissionItem(
        command=item.command,
        frame=item.frame,
        param1=value,
        param2=item.param2,
        param3=item.param3,
        param4=item.param4,
        lat_deg=item.lat_deg,
        lon_deg=item.lon_deg,
        alt_m=item.alt_m,
        autocontinue=item.autocontinue,
        mission_type=item.mission_type,
    )


def _section(
    r: _Reader, doc: dict[str, Any], key: str, parse: Callable[[dict[str, Any]], Any]
) -> Any:
    if key not in doc:
        return None
    return parse(r.obj(doc[key], key, doc))


def parse_plan(text: str, *, source: str = "<plan>") -> Mission:
    """Read QGroundControl ``.plan`` JSON.

    Raises
    ------
    MissionFileError
        Not JSON, not a Plan, a complex item, an unknown command or frame, a parameter that is
        not a number, a latitude or longitude out of range, a DO_JUMP to no item, a fence
        polygon under 3 vertices or a circle without a positive radius; with the line where
        the offending object starts.
    """
    r = _Reader(text, source)
    doc = r.obj(r.load(), "the file", None)
    if doc.get("fileType") != "Plan":
        raise r.fail("the file", f"fileType is {doc.get('fileType')!r}, not 'Plan'", doc)

    def mission_section(m: dict[str, Any]) -> tuple[Home | None, tuple[MissionItem, ...]]:
        home = None
        if "plannedHomePosition" in m:
            lat, lon, alt = r.point(m["plannedHomePosition"], 3, "plannedHomePosition", m)
            home = Home(lat_deg=lat, lon_deg=lon, alt_m=alt)
        raws = r.array(m.get("items", []), "mission.items", m)
        parsed = [_item(r, raw, f"mission.items[{k}]", m) for k, raw in enumerate(raws)]
        items = [p[0] for p in parsed]
        jump_ids = [p[1] for p in parsed]
        if any(j is None for j in jump_ids):
            jump_ids = list(range(1, len(items) + 1))
        return home, tuple(_resolve_jumps(r, items, jump_ids, raws))

    def fence_section(f: dict[str, Any]) -> Fence:
        polygons, circles = [], []
        for k, raw in enumerate(r.array(f.get("polygons", []), "geoFence.polygons", f)):
            where = f"geoFence.polygons[{k}]"
            pg = r.obj(raw, where, f)
            vertices = r.array(pg.get("polygon"), f"{where}.polygon", pg)
            pts: list[tuple[float, float]] = []
            for j, v in enumerate(vertices):
                lat, lon = r.point(v, 2, f"{where}.polygon[{j}]", pg)
                pts.append((lat, lon))
            inclusion = pg.get("inclusion")
            if not isinstance(inclusion, bool):
                raise r.fail(where, "inclusion must be true or false", pg)
            try:
                polygons.append(FencePolygon(vertices=tuple(pts), inclusion=inclusion))
            except MissionItemError as exc:
                raise r.fail(where, exc.reason, pg) from None
        for k, raw in enumerate(r.array(f.get("circles", []), "geoFence.circles", f)):
            where = f"geoFence.circles[{k}]"
            cr = r.obj(raw, where, f)
            circle = r.obj(cr.get("circle"), f"{where}.circle", cr)
            lat, lon = r.point(circle.get("center"), 2, f"{where}.center", cr)
            radius = r.number(circle.get("radius"), f"{where}.radius", cr)
            inclusion = cr.get("inclusion")
            if not isinstance(inclusion, bool):
                raise r.fail(where, "inclusion must be true or false", cr)
            try:
                circles.append(
                    FenceCircle(lat_deg=lat, lon_deg=lon, radius_m=radius, inclusion=inclusion)
                )
            except MissionItemError as exc:
                raise r.fail(where, exc.reason, cr) from None
        return_point = None
        if f.get("breachReturn") is not None:
            lat, lon, alt = r.point(f["breachReturn"], 3, "geoFence.breachReturn", f)
            return_point = Home(lat_deg=lat, lon_deg=lon, alt_m=alt)
        return Fence(polygons=tuple(polygons), circles=tuple(circles), return_point=return_point)

    def rally_section(rp: dict[str, Any]) -> tuple[RallyPoint, ...]:
        points = r.array(rp.get("points", []), "rallyPoints.points", rp)
        out = []
        for k, raw in enumerate(points):
            lat, lon, alt = r.point(raw, 3, f"rallyPoints.points[{k}]", rp)
            out.append(RallyPoint(lat_deg=lat, lon_deg=lon, alt_m=alt))
        return tuple(out)

    home, items = _section(r, doc, "mission", mission_section) or (None, ())
    fence = _section(r, doc, "geoFence", fence_section) or Fence()
    rally = _section(r, doc, "rallyPoints", rally_section) or ()
    return Mission(home=home, items=items, fence=fence, rally=rally)
