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
import threading
from collections.abc import Iterator, Mapping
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
    target = Path(path)
    tmp = target.with_name(f".{target.name}.tmp")
    with open(tmp, "w", encoding="utf-8") as f:
        f.write("".join(_encoded(state)))
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, target)


def _encoded(state: SavedState) -> Iterator[str]:
    """The file's JSON in pieces, one per incident: a thread encoding it lets the others run
    between two (the C encoder holds the GIL for a whole call, and one call over the book of a
    forest-scale drill, 2 MB, held ground control's loop 0.5-1 s)."""
    head = {
        "version": VERSION,
        "site": state.site,
        "planner": state.planner,
        "auto_held": state.auto_held,
        "next_number": state.next_number,
    }
    yield _dumps(head)[:-1] + ',"incidents":['
    for k, incident in enumerate(state.incidents):
        # Shallow: the cells' tuples go out as arrays, without a list per cell.
        yield ("," if k else "") + _dumps(incident.to_json_shallow())
    missions = {
        str(sysid): {"incident": incident_id, "mission": _mission_json(mission)}
        for sysid, (incident_id, mission) in state.missions.items()
        if mission is not None
    }
    obstacles = [list(c) for c in state.obstacles]
    yield f'],"obstacles":{_dumps(obstacles)},"missions":{_dumps(missions)}}}'


def _dumps(obj: Any) -> str:
    # dumps, not dump: json.dump streams through the pure-Python encoder, ten times slower
    # (70 ms a save for a fire of a few thousand cells, measured).
    return json.dumps(obj, separators=(",", ":"))


class StateWriter:
    """Writes the state file from a thread of its own, so that neither the encoding (in
    pieces, see :func:`_encoded`) nor the disk (``fsync`` held ground control's loop up to
    1.3 s at forest scale) stops the loop.

    :meth:`put` hands over a snapshot and returns at once (a :class:`SavedState` holds only
    frozen values); the thread writes the snapshots in the order given, and of those that wait
    while it writes, only the newest. :meth:`close` writes what waits and ends the thread. A
    write that fails (a full disk) is logged and the next one tried: ground control runs on.
    """

    def __init__(self, path: str) -> None:
        self.path = path
        self.written = 0  # snapshots on disk
        self.failed = 0  # and those whose write failed (logged)
        self._cond = threading.Condition()
        self._next: SavedState | None = None
        self._busy = False
        self._closed = False
        self._thread = threading.Thread(target=self._run, name="gcs-state-writer", daemon=True)
        self._thread.start()

    def put(self, state: SavedState) -> None:
        with self._cond:
            if self._closed:
                raise RuntimeError("the state writer is closed")
            self._next = state
            self._cond.notify_all()

    def flush(self) -> None:
        """Return once everything put so far is on disk (or failed, logged)."""
        with self._cond:
            while self._next is not None or self._busy:
                self._cond.wait()

    def close(self) -> None:
        self.flush()
        with self._cond:
            self._closed = True
            self._cond.notify_all()
        self._thread.join()

    def _run(self) -> None:
        while True:
            with self._cond:
                while self._next is None and not self._closed:
                    self._cond.wait()
                if self._next is None:
                    return
                state, self._next, self._busy = self._next, None, True
            written = False
            try:
                save_state(self.path, state)
                written = True
            except OSError as exc:
                log.error("state file %s not written: %s", self.path, exc)
            except Exception:  # the thread's end: it must outlive a bad snapshot
                log.exception("state file %s not written", self.path)
            finally:
                with self._cond:
                    self._busy = False
                    self.written += written
                    self.failed += not written
                    self._cond.notify_all()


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
