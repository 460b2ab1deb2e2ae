"""QGC WPL 110: the mission file of MAVProxy, Mission Planner and ArduPilot's autotests.

The format (as pymavlink's ``mavwp`` reads and writes it): a first line ``QGC WPL 110``, then
one item per line, twelve tab-separated fields in this order::

    seq current frame command param1 param2 param3 param4 x(lat) y(lon) z(alt) autocontinue

Line 0 of a mission is home (ArduPilot's item 0, absolute altitude); the mission proper starts
at seq 1. A file of fence items or of rally points alone (what MAVProxy's ``fence save`` and
``rally save`` write) has no home: its items start at seq 0.

Reading is all or nothing: the first bad line raises :class:`MissionFileError` with its line
number (the version line is line 1) and nothing is returned.
"""

from __future__ import annotations

import math

import numpy as np

from missions._errors import MissionFileError, MissionItemError
from missions._fence import fence_from_items, fence_items, rally_from_items, rally_items
from missions._items import RAW_XY, Cmd, Frame, MissionItem, MissionType
from missions._mission import Home, Mission

HEADER = "QGC WPL 110"
FIELDS = 12
_FENCE = frozenset(range(5000, 5005))
_RALLY = frozenset({int(Cmd.NAV_RALLY_POINT)})


def _num(value: float, decimals: int) -> str:
    """Fixed decimals like Mission Planner when that is exact, else the shortest exact form."""
    if math.isnan(value):
        return "nan"
    text = f"{value:.{decimals}f}"
    if float(text) == value:
        return text
    # The shortest digits that read back as the same double, never with an exponent (not
    # every reader parses one).
    return str(np.format_float_positional(value, unique=True, trim="0"))


def _line(seq: int, current: int, item: MissionItem) -> str:
    fields = [
        str(seq),
        str(current),
        str(int(item.frame)),
        str(int(item.command)),
        _num(item.param1, 6),
        _num(item.param2, 6),
        _num(item.param3, 6),
        _num(item.param4, 6),
        _num(item.lat_deg, 8),
        _num(item.lon_deg, 8),
        _num(item.alt_m, 6),
        str(int(item.autocontinue)),
    ]
    return "\t".join(fields)


def format_wpl(mission: Mission, mission_type: MissionType = MissionType.MISSION) -> str:
    """One of a mission's lists as QGC WPL 110 text.

    Raises
    ------
    MissionItemError
        A mission list (with items) and no home to put on line 0.

    Examples
    --------
    >>> m = Mission(home=Home(lat_deg=-35.3632621, lon_deg=149.1652374, alt_m=584.0),
    ...             items=(MissionItem(command=Cmd.NAV_RETURN_TO_LAUNCH, frame=Frame.MISSION),))
    >>> print(format_wpl(m).replace("\\t", " "), end="")
    QGC WPL 110
    0 1 0 16 0.000000 0.000000 0.000000 0.000000 -35.36326210 149.16523740 584.000000 1
    1 0 2 20 0.000000 0.000000 0.000000 0.000000 0.00000000 0.00000000 0.000000 1
    """
    lines = [HEADER]
    if mission_type == MissionType.MISSION:
        if mission.home is None:
            if mission.items:
                raise MissionItemError(reason="a QGC WPL mission needs a home position on line 0")
        else:
            home = mission.home
            lines.append(
                _line(
                    0,
                    1,
                    MissionItem(
                        command=Cmd.NAV_WAYPOINT,
                        frame=Frame.GLOBAL,
                        lat_deg=home.lat_deg,
                        lon_deg=home.lon_deg,
                        alt_m=home.alt_m,
                    ),
                )
            )
            lines.extend(_line(seq, 0, item) for seq, item in enumerate(mission.items, start=1))
    else:
        listed = (
            fence_items(mission.fence)
            if mission_type == MissionType.FENCE
            else rally_items(mission.rally)
        )
        lines.extend(_line(seq, 0, item) for seq, item in enumerate(listed))
    return "\n".join(lines) + "\n"


def _int(text: str, name: str, source: str, line: int) -> int:
    try:
        return int(text)
    except ValueError:
        raise MissionFileError(
            source=source, line=line, reason=f"{name} {text!r} is not an integer"
        ) from None


def _float(text: str, name: str, source: str, line: int) -> float:
    try:
        value = float(text)
    except ValueError:
        raise MissionFileError(
            source=source, line=line, reason=f"{name} {text!r} is not a number"
        ) from None
    if math.isinf(value):
        raise MissionFileError(source=source, line=line, reason=f"{name} is infinite")
    return value


def _parse_line(fields: list[str], source: str, line: int) -> tuple[int, MissionItem]:
    seq = _int(fields[0], "seq", source, line)
    current = _int(fields[1], "current", source, line)
    frame = _int(fields[2], "frame", source, line)
    command = _int(fields[3], "command", source, line)
    params = [_float(fields[4 + k], f"param{k + 1}", source, line) for k in range(4)]
    lat = _float(fields[8], "latitude", source, line)
    lon = _float(fields[9], "longitude", source, line)
    alt = _float(fields[10], "altitude", source, line)
    autocontinue = _int(fields[11], "autocontinue", source, line)
    if seq == 0 and command == 0:
        # Mission Planner writes home as command 0; pymavlink's loader reads it as a waypoint.
        command = int(Cmd.NAV_WAYPOINT)
    if command not in Cmd._value2member_map_:
        raise MissionFileError(source=source, line=line, reason=f"unknown command {command}")
    if frame not in Frame._value2member_map_:
        raise MissionFileError(source=source, line=line, reason=f"unknown frame {frame}")
    if current not in (0, 1) or autocontinue not in (0, 1):
        raise MissionFileError(
            source=source, line=line, reason="current and autocontinue must be 0 or 1"
        )
    if command not in RAW_XY:
        if not -90.0 <= lat <= 90.0:
            raise MissionFileError(
                source=source, line=line, reason=f"latitude {fields[8]} is out of range -90..90"
            )
        if not -180.0 <= lon <= 180.0:
            raise MissionFileError(
                source=source, line=line, reason=f"longitude {fields[9]} is out of range -180..180"
            )
    item = MissionItem(
        command=Cmd(command),
        frame=Frame(frame),
        param1=params[0],
        param2=params[1],
        param3=params[2],
        param4=params[3],
        lat_deg=lat,
        lon_deg=lon,
        alt_m=alt,
        autocontinue=bool(autocontinue),
    )
    return seq, item


def parse_wpl(text: str, *, source: str = "<waypoints>") -> Mission:
    """Read QGC WPL 110 text: a mission (line 0 home), or a fence or rally list alone.

    Raises
    ------
    MissionFileError
        With the line number: a wrong version line, a bad field count, a truncated last
        line, an unknown command or frame, a latitude or longitude out of range, a number
        that does not parse, a sequence gap, or a fence/rally item inside a mission.
    """
    lines = text.split("\n")
    if not lines or lines[0].strip() != HEADER:
        first = lines[0].strip() if lines else ""
        raise MissionFileError(
            source=source, line=1, reason=f"expected {HEADER!r} on the first line, got {first!r}"
        )
    ends_cleanly = text.endswith("\n")
    rows: list[tuple[int, MissionItem]] = []  # (line number, item)
    for index, raw in enumerate(lines[1:], start=2):
        stripped = raw.strip()
        if not stripped or stripped.startswith("#"):
            continue
        fields = stripped.split()
        last = index == len(lines)
        if len(fields) != FIELDS:
            if last and not ends_cleanly and len(fields) < FIELDS:
                reason = f"truncated line: the file ends after {len(fields)} of {FIELDS} fields"
            else:
                reason = f"expected {FIELDS} tab-separated fields, got {len(fields)}"
            raise MissionFileError(source=source, line=index, reason=reason)
        seq, item = _parse_line(fields, source, index)
        if seq != len(rows):
            raise MissionFileError(
                source=source, line=index, reason=f"seq {seq} where {len(rows)} was expected"
            )
        rows.append((index, item))
    if not rows:
        return Mission(home=None)
    commands = {int(item.command) for _, item in rows}
    if commands <= _FENCE:
        items = [
            MissionItem(
                command=i.command,
                frame=i.frame,
                param1=i.param1,
                param2=i.param2,
                param3=i.param3,
                param4=i.param4,
                lat_deg=i.lat_deg,
                lon_deg=i.lon_deg,
                alt_m=i.alt_m,
                autocontinue=i.autocontinue,
                mission_type=MissionType.FENCE,
            )
            for _, i in rows
        ]
        try:
            return Mission(home=None, fence=fence_from_items(items))
        except MissionItemError as exc:
            line = rows[exc.seq][0] if exc.seq is not None and exc.seq < len(rows) else None
            raise MissionFileError(source=source, line=line, reason=exc.reason) from None
    if commands <= _RALLY:
        return Mission(home=None, rally=rally_from_items([i for _, i in rows]))
    home_line, home = rows[0]
    if home.command != Cmd.NAV_WAYPOINT:
        raise MissionFileError(
            source=source,
            line=home_line,
            reason=f"item 0 is home and must be NAV_WAYPOINT (16), not {int(home.command)}",
        )
    for line, item in rows[1:]:
        if int(item.command) in _FENCE | _RALLY:
            raise MissionFileError(
                source=source,
                line=line,
                reason=f"{Cmd(item.command).name} belongs in a fence or rally file, not a mission",
            )
    return Mission(
        home=Home(lat_deg=home.lat_deg, lon_deg=home.lon_deg, alt_m=home.alt_m),
        items=tuple(item for _, item in rows[1:]),
    )
