"""Ground control's durable state: one JSON file, replaced atomically after every change.

What a restarted ground control cannot learn again from the network is written down: the
incident book (ids, cells, states, times, the vehicles each is assigned to), the obstacles
vehicles reported, the planner and the hold flag, and for each committed vehicle the mission it
was given (several vehicles may share one incident: each has its own mission, and a restarted
ground control follows every one that still flies it). What the network does tell again is
not: vehicles are re-read (mode, position, and their mission downloaded and compared with the
saved one), and alerts that arrived while ground control was down come back because the sensor
network repeats every alert until its cell is listed in ``gcs/incidents``.

The file is written to a temporary name in the same directory, flushed to disk and renamed
over the old one, so a crash leaves either the previous state or the new one, never half of
each. A file that cannot be read is reported and left in place (renamed ``.bad``) rather than
silently ignored or overwritten.
"""

from __future__ import annotations

import json
import logging
import os
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from gcs._fire_mission import PlannedMission
from gcs._incidents import Incident
from missions import MissionItem, MissionType

log = logging.getLogger("gcs.state")
VERSION = 1
Cell = tuple[int, int]


@dataclass(frozen=True, slots=True, kw_only=True)
class SavedState:
    site: str
    planner: str
    auto_held: bool
    next_number: int
    incidents: tuple[Incident, ...]
    obstacles: tuple[Cell, ...]
    missions: Mapping[int, tuple[str | None, PlannedMission | None]]


def _mission_json(m: PlannedMission) -> dict[str, Any]:
    return {
        "items": [{**asdict(i), "mission_type": int(i.mission_type)} for i in m.items],
        "cells": [list(c) for c in m.cells],
        "waypoint_index": list(m.waypoint_index),
        "arrive_seq": m.arrive_seq,
        "done_seq": m.done_seq,
    }


def _mission_from(obj: dict[str, Any]) -> PlannedMission:
    items = tuple(
        MissionItem(**{**i, "mission_type": MissionType(i["mission_type"])}) for i in obj["items"]
    )
    return PlannedMission(
        items=items,
        cells=tuple((int(c[0]), int(c[1])) for c in obj["cells"]),
        waypoint_index=tuple(int(i) for i in obj["waypoint_index"]),
        arrive_seq=int(obj["arrive_seq"]),
        done_seq=int(obj["done_seq"]),
    )


def save_state(path: str, state: SavedState) -> None:
    """Write ``state`` to ``path`` atomically."""
    obj = {
        "version": VERSION,
        "site": state.site,
        "planner": state.planner,
        "auto_held": state.auto_held,
        "next_number": state.next_number,
        # Shallow: json writes the cells' tuples as arrays, the same bytes without a list per cell.
        "incidents": [i.to_json_shallow() for i in state.incidents],
        "obstacles": [list(c) for c in state.obstacles],
        "missions": {
            str(sysid): {"incident": incident, "mission": _mission_json(mission)}
            for sysid, (incident, mission) in state.missions.items()
            if mission is not None
        },
    }
    target = Path(path)
    tmp = target.with_name(f".{target.name}.tmp")
    with open(tmp, "w", encoding="utf-8") as f:
        # dumps, not dump: json.dump streams through the pure-Python encoder, ten times slower
        # (70 ms a save for a fire of a few thousand cells, measured).
        f.write(json.dumps(obj, separators=(",", ":")))
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, target)


def load_state(path: str, *, site: str) -> SavedState | None:
    """The state saved at ``path``, or None when there is none (a first start).

    A file from another site, or one that cannot be parsed, is moved aside to ``<path>.bad``
    and reported: starting empty is then a decision the log shows, not an accident.
    """
    target = Path(path)
    if not target.exists():
        return None
    try:
        obj = json.loads(target.read_text(encoding="utf-8"))
        if obj.get("version") != VERSION:
            raise ValueError(f"state version {obj.get('version')!r}, expected {VERSION}")
        if obj.get("site") != site:
            raise ValueError(f"state of site {obj.get('site')!r}, not {site!r}")
        return SavedState(
            site=obj["site"],
            planner=str(obj["planner"]),
            auto_held=bool(obj["auto_held"]),
            next_number=int(obj["next_number"]),
            incidents=tuple(Incident.from_json(i) for i in obj["incidents"]),
            obstacles=tuple((int(c[0]), int(c[1])) for c in obj["obstacles"]),
            missions={
                int(sysid): (m["incident"], _mission_from(m["mission"]))
                for sysid, m in obj["missions"].items()
            },
        )
    except (ValueError, KeyError, TypeError, IndexError) as exc:
        bad = target.with_name(target.name + ".bad")
        os.replace(target, bad)
        log.error("state file %s unreadable (%s): moved to %s, starting empty", path, exc, bad)
        return None
