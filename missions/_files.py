"""Mission files on disk: the format chosen by content when reading, by suffix when writing.

``.waypoints`` and ``.txt`` are QGC WPL 110; ``.plan`` is QGroundControl's JSON. A WPL file holds
one list, so a mission with a fence or rally points is written as up to three files, the way
MAVProxy keeps them (``wp save``, ``fence save``, ``rally save``): ``name.waypoints``,
``name.fence.waypoints`` and ``name.rally.waypoints``. Writing goes to a temporary file renamed
into place, so a reader never sees half a file.
"""

from __future__ import annotations

import itertools
import os
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path as FsPath

import pymap3d.vincenty

from missions._errors import MissionFileError, MissionItemError
from missions._items import DRIVEN, Cmd, MissionType
from missions._mission import Mission
from missions._plan import format_plan, parse_plan
from missions._wpl import HEADER, format_wpl, parse_wpl

WPL_SUFFIXES = (".waypoints", ".txt")
PLAN_SUFFIXES = (".plan",)
MAX_FILE_BYTES = 16 * 1024 * 1024


def read_mission(path: str | os.PathLike[str], *, companions: bool = True) -> Mission:
    """Read a ``.waypoints``/``.txt`` (QGC WPL 110) or ``.plan`` file, whatever its suffix.

    With ``companions``, a WPL mission also takes the fence and rally points from
    ``name.fence.waypoints`` and ``name.rally.waypoints`` beside it when they exist (what
    :func:`write_mission` writes), so a write and a read give back the same mission.

    Raises
    ------
    MissionFileError
        The file is missing, unreadable, too large, in neither format, or has a bad line
        (with its number).
    """
    p = FsPath(path)
    mission = _read_one(p)
    if not companions or p.suffix.lower() not in WPL_SUFFIXES:
        return mission
    fence, rally = mission.fence, mission.rally
    fence_path, rally_path = _companion(p, "fence"), _companion(p, "rally")
    if fence.empty and fence_path.is_file():
        fence = _read_one(fence_path).fence
    if not rally and rally_path.is_file():
        rally = _read_one(rally_path).rally
    return Mission(home=mission.home, items=mission.items, fence=fence, rally=rally)


def _read_one(p: FsPath) -> Mission:
    try:
        size = p.stat().st_size
        if size > MAX_FILE_BYTES:
            raise MissionFileError(
                source=str(p), reason=f"{size} bytes is more than a mission file holds"
            )
        text = p.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise MissionFileError(source=str(p), reason="no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise MissionFileError(source=str(p), reason=f"cannot read: {exc}") from None
    return parse_mission(text, source=str(p))


def parse_mission(text: str, *, source: str = "<mission>") -> Mission:
    """Mission text in either format, told apart by its first characters."""
    head = text.lstrip("\ufeff \t\r\n")
    if head.startswith("{"):
        return parse_plan(text, source=source)
    if head.startswith("QGC WPL"):
        return parse_wpl(text, source=source)
    raise MissionFileError(
        source=source, line=1, reason=f"neither {HEADER!r} nor QGroundControl .plan JSON"
    )


def _companion(p: FsPath, kind: str) -> FsPath:
    return p.with_name(f"{p.stem}.{kind}{p.suffix}")


def _atomic_write(p: FsPath, text: str) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", dir=p.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as f:
            f.write(text)
        os.replace(tmp, p)
    except BaseException:
        os.unlink(tmp)
        raise


def write_mission(
    path: str | os.PathLike[str], mission: Mission, *, autopilot: str = "ardupilot"
) -> list[FsPath]:
    """Write a mission in the format its suffix names; return every file written.

    For a WPL mission, ``name.fence<suffix>`` and ``name.rally<suffix>`` hold its fence and rally
    points; a companion the mission no longer has is removed.

    Raises
    ------
    MissionFileError
        An unknown suffix, a directory that does not exist, or a mission the format cannot
        hold (a WPL mission without home).
    """
    p = FsPath(path)
    suffix = p.suffix.lower()
    try:
        if suffix in PLAN_SUFFIXES:
            outputs = [(p, format_plan(mission, autopilot=autopilot))]
        elif suffix in WPL_SUFFIXES:
            outputs = []
            if (
                mission.items
                or mission.home is not None
                or (mission.fence.empty and not mission.rally)
            ):
                outputs.append((p, format_wpl(mission, MissionType.MISSION)))
            if not mission.fence.empty:
                outputs.append((_companion(p, "fence"), format_wpl(mission, MissionType.FENCE)))
            if mission.rally:
                outputs.append((_companion(p, "rally"), format_wpl(mission, MissionType.RALLY)))
        else:
            raise MissionFileError(
                source=str(p),
                reason=f"unknown suffix {p.suffix!r}: use "
                + ", ".join(PLAN_SUFFIXES + WPL_SUFFIXES),
            )
    except MissionItemError as exc:
        raise MissionFileError(source=str(p), reason=exc.reason) from None
    for target, _text in outputs:
        if not target.parent.is_dir():
            raise MissionFileError(source=str(target), reason="the directory does not exist")
    for target, text in outputs:
        _atomic_write(target, text)
    if suffix in WPL_SUFFIXES:
        # A companion left from an earlier write would be read back as this mission's fence.
        for kind in ("fence", "rally"):
            stale = _companion(p, kind)
            if stale not in {t for t, _ in outputs} and stale.is_file():
                stale.unlink()
    return [target for target, _ in outputs]


# -- what a mission covers -----------------------------------------------------------------


@dataclass(frozen=True, slots=True, kw_only=True)
class Bounds:
    south_deg: float
    west_deg: float
    north_deg: float
    east_deg: float


def _route(mission: Mission) -> Iterator[tuple[float, float]]:
    """The places a vehicle drives through in order: home, each navigation item with a
    position, and home again on ``NAV_RETURN_TO_LAUNCH``."""
    home = None if mission.home is None else (mission.home.lat_deg, mission.home.lon_deg)
    if home is not None:
        yield home
    for item in mission.items:
        if item.command in DRIVEN and (item.lat_deg, item.lon_deg) != (0.0, 0.0):
            yield (item.lat_deg, item.lon_deg)
        elif item.command == Cmd.NAV_RETURN_TO_LAUNCH and home is not None:
            yield home


def route_length_m(mission: Mission) -> float:
    """The geodesic length of the route (Vincenty on WGS84, via pymap3d), in metres."""
    pts = list(_route(mission))
    total = 0.0
    for (lat1, lon1), (lat2, lon2) in itertools.pairwise(pts):
        if (lat1, lon1) != (lat2, lon2):
            total += float(pymap3d.vincenty.vdist(lat1, lon1, lat2, lon2)[0])
    return total


def mission_bounds(mission: Mission) -> Bounds | None:
    """The box around home, every positioned item, fence vertex and rally point."""
    pts = list(_route(mission))
    pts += [(i.lat_deg, i.lon_deg) for i in mission.items if i.command in DRIVEN]
    for poly in mission.fence.polygons:
        pts.extend(poly.vertices)
    pts += [(c.lat_deg, c.lon_deg) for c in mission.fence.circles]
    pts += [(r.lat_deg, r.lon_deg) for r in mission.rally]
    pts = [p for p in pts if p != (0.0, 0.0)]
    if not pts:
        return None
    lats = [p[0] for p in pts]
    lons = [p[1] for p in pts]
    return Bounds(south_deg=min(lats), west_deg=min(lons), north_deg=max(lats), east_deg=max(lons))
