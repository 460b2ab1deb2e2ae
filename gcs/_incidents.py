"""Incidents: accepted alerts grouped into fires, each with its life cycle.

An incident is one burning cell or a cluster of 8-adjacent burning cells (a fire spreads to its
eight neighbours in the simulator and in the thesis's ch. 8 model, so two reports one diagonal
apart are the same fire). An alert next to a live incident joins it; an alert that touches two
live incidents merges them into the older one. "Next to" is ``join_cells`` cells in any
direction (1 by default: the eight neighbours): sensor nodes read the heat of fires a few
cells away, so a front is reported by nodes up to that far ahead of it, and with 1 each such
report would open an incident of its own (105-282 incidents for 20 fires at forest scale).
An incident that is ``out`` never grows again: a cell burning beside it later is a new fire.

An incident's cells are its *alert area*: every cell whose node alerted. The fire itself is
smaller, because a node alerts to the heat of fires around it: one burning cell raises the 21
nodes within about two cells (the bundled sensor model), so a count of the alert area took a
one-cell fire for 21 cells and sent it two vehicles. :meth:`IncidentBook.size` is the fire's
size as ground control counts vehicles by it: :func:`burning_cells`, the alert area eroded by
the reach of one burning cell's alerts (see there), kept up to date as alerts arrive.

The life cycle (every other move raises :class:`IncidentStateError`)::

    new ----------> assigned ----> en_route ----> extinguishing ----> out
     |  ^              |  ^           |  ^             |
     |  +--------------+--+-----------+--+-------------+   (vehicle lost, recalled, refused)
     v                 |              |
    unreachable <------+--------------+   (no vehicle can reach it: a reason says why)
     |
     +--> new, assigned                   (retried when something changed, or the operator)

``en_route -> en_route`` and ``assigned -> assigned`` are allowed: a replanned mission or a
different vehicle.

A large fire can have several vehicles (``vehicles``, in the order they were sent; ``vehicle``
is the first of them, and once none is left the last one, so an out fire keeps the vehicle that
put it out). The state is then that of the furthest along: ``assigned`` until one flies its
mission, ``en_route`` until one arrives, ``extinguishing`` from the first arrival until the fire
is out or back to ``new``. ``fought_by`` lists every vehicle that ever reached the fire and
pumped, for the record. The book publishes as ``fireline.gcs.Incidents`` (``logs/_schemas_gcs``);
the sensor network reads a cell listed there as the acknowledgement that stops its repeats.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Iterable
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

from gcs._alerts import Alert, Cell
from gcs._errors import IncidentStateError


class IncidentState(StrEnum):
    NEW = "new"
    ASSIGNED = "assigned"
    EN_ROUTE = "en_route"
    EXTINGUISHING = "extinguishing"
    OUT = "out"
    UNREACHABLE = "unreachable"


S = IncidentState
_MOVES: dict[IncidentState, frozenset[IncidentState]] = {
    S.NEW: frozenset({S.ASSIGNED, S.UNREACHABLE}),
    S.ASSIGNED: frozenset({S.ASSIGNED, S.EN_ROUTE, S.NEW, S.UNREACHABLE}),
    S.EN_ROUTE: frozenset({S.EN_ROUTE, S.EXTINGUISHING, S.NEW, S.UNREACHABLE}),
    S.EXTINGUISHING: frozenset({S.OUT, S.NEW}),
    S.UNREACHABLE: frozenset({S.NEW, S.ASSIGNED}),
    S.OUT: frozenset(),
}
LIVE = frozenset(set(IncidentState) - {S.OUT})
# The states in which a vehicle is committed to the incident.
WITH_VEHICLE = frozenset({S.ASSIGNED, S.EN_ROUTE, S.EXTINGUISHING})


@dataclass(frozen=True, slots=True, kw_only=True)
class Incident:
    """A fire as ground control knows it. Times are UTC nanoseconds (None: not yet)."""

    id: str
    cells: tuple[Cell, ...]
    reported_by: tuple[Cell, ...]
    first_seen_ns: int
    first_seen_sim_s: float
    state: IncidentState = IncidentState.NEW
    vehicle: int | None = None
    vehicles: tuple[int, ...] = ()
    fought_by: tuple[int, ...] = ()
    reason: str | None = None
    dispatched_ns: int | None = None
    accepted_ns: int | None = None
    arrived_ns: int | None = None
    out_ns: int | None = None
    # Set while ground control checks that a fire it has pumped is out: the cells it burnt in
    # are no longer acknowledged, so a node that still senses fire reports it again.
    checking_since_ns: int | None = None
    suspect: tuple[Cell, ...] = ()

    def to_json(self) -> dict[str, Any]:
        out = self.to_json_shallow()
        for name in ("cells", "reported_by", "suspect"):
            out[name] = [list(c) for c in out[name]]
        return out

    def to_json_shallow(self) -> dict[str, Any]:
        """:meth:`to_json` with the cells left as tuples (for ``json.dumps``, which writes a
        tuple as an array: the same bytes, without a list per cell)."""
        return {
            "id": self.id,
            "cells": self.cells,
            "state": self.state.value,
            "first_seen_ns": self.first_seen_ns,
            "first_seen_sim_s": self.first_seen_sim_s,
            "reported_by": self.reported_by,
            "vehicle": self.vehicle,
            "vehicles": list(self.vehicles),
            "fought_by": list(self.fought_by),
            "reason": self.reason,
            "dispatched_ns": self.dispatched_ns,
            "mission_accepted_ns": self.accepted_ns,
            "arrived_ns": self.arrived_ns,
            "out_ns": self.out_ns,
            "checking_since_ns": self.checking_since_ns,
            "suspect": self.suspect,
        }

    @classmethod
    def from_json(cls, obj: dict[str, Any]) -> Incident:
        state = IncidentState(obj["state"])
        vehicle = obj.get("vehicle")
        # Written before several vehicles could share a fire: its one committed vehicle.
        committed = [vehicle] if vehicle is not None and state in WITH_VEHICLE else []
        return cls(
            id=str(obj["id"]),
            cells=tuple((int(c[0]), int(c[1])) for c in obj["cells"]),
            reported_by=tuple((int(c[0]), int(c[1])) for c in obj["reported_by"]),
            first_seen_ns=int(obj["first_seen_ns"]),
            first_seen_sim_s=float(obj.get("first_seen_sim_s", 0.0)),
            state=state,
            vehicle=vehicle,
            vehicles=tuple(int(v) for v in obj.get("vehicles", committed)),
            fought_by=tuple(int(v) for v in obj.get("fought_by", ())),
            reason=obj.get("reason"),
            dispatched_ns=obj.get("dispatched_ns"),
            accepted_ns=obj.get("mission_accepted_ns"),
            arrived_ns=obj.get("arrived_ns"),
            out_ns=obj.get("out_ns"),
            checking_since_ns=obj.get("checking_since_ns"),
            suspect=tuple((int(c[0]), int(c[1])) for c in obj.get("suspect", ())),
        )


@dataclass(frozen=True, slots=True, kw_only=True)
class Added:
    """What one accepted alert did: the incident it is now part of, and any it absorbed."""

    incident: Incident
    created: bool
    absorbed: tuple[Incident, ...] = ()


def _offsets(reach: int) -> tuple[Cell, ...]:
    """The cells within ``reach`` in any direction (Chebyshev distance), the centre first.

    >>> len(_offsets(1)), len(_offsets(2)), _offsets(1)[0]
    (9, 25, (0, 0))
    """
    ring = [(dx, dy) for dy in range(-reach, reach + 1) for dx in range(-reach, reach + 1)]
    return ((0, 0), *(o for o in ring if o != (0, 0)))


# A cell missing from an alert area whose eight neighbours include this many that alerted is
# counted as alerting: a failed, silent or not yet heard node inside a fire. Measured on the
# sensor model with 5 % of the nodes failed (tests/gcs/test_incident_size_sensors.py): without
# it, each such hole cut a disc of 21 cells out of the estimate and a 142-cell fire counted as
# 66; with it, 146. A gap in the outline has at most five alerting neighbours: no fire grows.
_FILL_NEIGHBOURS = 7
_EIGHT = _offsets(1)[1:]


# How far (cells between centres, Euclidean) from a burning cell the sensor nodes alert to it:
# ground control's default, measured on the bundled sensor network (sitl_bridge._sensors, heat
# radius 3): one burning cell raises the 21 nodes within sqrt 5 cells, those within 3 only where
# several burning cells add up (tests/gcs/test_incident_size_sensors.py). A figure about the
# sensors ground control is told, as ``cells_per_vehicle`` is one about the pumps.
ALERT_REACH_CELLS = 2.5


def alert_reach(reach_cells: float) -> tuple[Cell, ...]:
    """The cells around a burning cell whose nodes alert to it, as offsets: those whose centre
    is within ``reach_cells`` (Euclidean) of its centre, the centre first.

    A Euclidean disc, not a Chebyshev square: the sensors' heat falls off with the distance
    between cell centres, so around one burning cell the corners of the 5 x 5 square, (2, 2),
    stay quiet while (2, 1) alerts.

    >>> len(alert_reach(0.0)), len(alert_reach(1.5)), len(alert_reach(2.5)), alert_reach(2.5)[0]
    (1, 9, 21, (0, 0))
    """
    if not (math.isfinite(reach_cells) and reach_cells >= 0):
        raise ValueError(f"the alert reach must be a number of cells >= 0, not {reach_cells}")
    limit = reach_cells * reach_cells
    return tuple(o for o in _offsets(int(reach_cells)) if o[0] * o[0] + o[1] * o[1] <= limit)


class BurningArea:
    """:func:`burning_cells` of an alert area that grows: fed cells as they alert, each cell
    costs a few dictionary updates (its reach and its eight neighbours), never the whole area
    again (at forest scale an incident of 20,000 cells grows by one cell per alert).

    The erosion is kept as counts: ``_count[c]`` is how many cells of the (filled) alert area
    lie in the reach around ``c``; ``c`` is burning when that is the whole reach (which
    includes ``c`` itself). The area only grows, so a count only rises, and a whole one is
    final (nothing in its reach is left to enter): it is dropped, as is a cell's count of
    alerting neighbours once it is in. What is kept is the area's edge, the set of its cells
    and the burning cells (a 20,000-cell area: about 2.5 MB, 125 bytes a cell, and as much
    again for what burns; 8.9 MB with every count kept).

    ``size`` (width, height) is the map's: a cell off it has no node to alert, so it counts as
    alerting, and a fire at the map's edge is not eroded away there; a cell off the map never
    burns. None: no edge (every cell has a node).

    >>> area = BurningArea(reach_cells=1.5)
    >>> area.add((x, y) for x in range(5) for y in range(5))
    >>> area.alerting, area.cells, area.fire[:3]
    (25, 9, ((1, 1), (1, 2), (1, 3)))
    >>> edge = BurningArea(reach_cells=1.5, size=(5, 5))
    >>> edge.add((x, y) for x in range(5) for y in range(5))
    >>> edge.cells
    25
    """

    __slots__ = ("_alerts", "_count", "_filled", "_fire", "_fire_tuple", "_near", "_radius",
                 "_reach", "_size")  # fmt: skip

    def __init__(
        self, *, reach_cells: float = ALERT_REACH_CELLS, size: tuple[int, int] | None = None
    ) -> None:
        self._reach = alert_reach(reach_cells)
        self._size = size
        self._radius = max(max(abs(dx), abs(dy)) for dx, dy in self._reach)
        self._alerts: set[Cell] = set()
        self._filled: set[Cell] = set()  # cells not alerting, counted as alerting (a hole)
        self._near: dict[Cell, int] = {}  # alerting eight-neighbours of a cell not yet in
        self._count: dict[Cell, int] = {}
        self._fire: dict[Cell, None] = {}  # the burning cells, in the order they were found
        self._fire_tuple: tuple[Cell, ...] = ()

    @property
    def alerting(self) -> int:
        """The alert area, in cells (distinct cells fed)."""
        return len(self._alerts)

    @property
    def cells(self) -> int:
        """The estimated burning area, in cells: at least 1 while any cell alerts, at most the
        alert area."""
        if not self._alerts:
            return 0
        return min(len(self._alerts), max(1, len(self._fire)))

    @property
    def fire(self) -> tuple[Cell, ...]:
        """The cells estimated burning, in the order they were found (every alerting cell
        with a reach under 1); empty while no cell's whole reach has alerted."""
        if len(self._fire_tuple) != len(self._fire):
            self._fire_tuple = tuple(self._fire)
        return self._fire_tuple

    def burns(self, cell: Cell) -> bool:
        """Is ``cell`` one of :attr:`fire`?"""
        return cell in self._fire

    def holds(self, cell: Cell) -> bool:
        """Has ``cell`` been fed (is it in the alert area)?"""
        return cell in self._alerts

    def add(self, cells: Iterable[Cell]) -> None:
        alerts, filled, near = self._alerts, self._filled, self._near
        erode = len(self._reach) > 1
        for cell in cells:
            if cell in alerts:
                continue
            alerts.add(cell)
            if not erode:
                self._fire[cell] = None
                continue
            if cell in filled:  # counted already; it is an alert now
                filled.discard(cell)
            else:
                near.pop(cell, None)
                self._enter(cell)
            x, y = cell
            for dx, dy in _EIGHT:
                n = (x + dx, y + dy)
                if n in alerts or n in filled:
                    continue
                k = near.get(n, 0) + 1
                if k < _FILL_NEIGHBOURS:
                    near[n] = k
                else:
                    del near[n]
                    filled.add(n)
                    self._enter(n)

    def _enter(self, cell: Cell) -> None:
        """``cell`` is in the (filled) area now: one more for every count whose reach holds it."""
        count, full = self._count, len(self._reach)
        x, y = cell
        for dx, dy in self._reach:  # the reach is symmetric: these are the cells it reaches
            c = (x + dx, y + dy)
            k = count.get(c)
            k = (self._off_map(c) if k is None else k) + 1
            if k < full:
                count[c] = k
            else:  # every cell of c's reach is in, c itself among them: c burns, for good
                count.pop(c, None)
                self._fire[c] = None

    def _off_map(self, cell: Cell) -> int:
        """How many cells of ``cell``'s reach have no node (off the map), counted as in from the
        start; a whole reach's worth less for a cell off the map itself, so that it never burns."""
        if self._size is None:
            return 0
        w, h = self._size
        x, y = cell
        if not (0 <= x < w and 0 <= y < h):
            return -len(self._reach)
        r = self._radius
        if r <= x < w - r and r <= y < h - r:
            return 0
        return sum(1 for dx, dy in self._reach if not (0 <= x + dx < w and 0 <= y + dy < h))


def burning_cells(alert_cells: Iterable[Cell], *, reach_cells: float = ALERT_REACH_CELLS) -> int:
    """The burning area of a fire, in cells, estimated from its alert area.

    A node alerts to a burning cell within :func:`alert_reach` of it, so the alert area is the
    fire grown by that reach (its dilation); the fire is then the alert area eroded by the
    reach: the cells whose whole reach alerted. An erosion of a dilation is the shape's
    closing (R. C. Gonzalez, R. E. Woods, *Digital Image Processing*, ch. 9, opening and
    closing): the fire itself, with any gap narrower than the reach filled in. A cell that
    did not alert inside the area (seven of its eight neighbours did) counts as alerting, so a
    failed node does not cut a hole in the fire. At least 1 for a non-empty area (a fire that
    has just started alerts before all its reach has), never more than the alert area; with a
    reach under 1 it is the cell alone and this is the alert area.

    Parameters
    ----------
    alert_cells : cells
        The cells whose nodes alerted (the incident's ``cells``).
    reach_cells : float
        How far from a burning cell the nodes alert to it (``GcsConfig.alert_reach_cells``).

    Returns
    -------
    int
        The estimated burning cells.

    Examples
    --------
    The 21 nodes one burning cell raises, and a 5 x 5 fire's alert area (it grown by that
    reach: 9 x 9 without the corners):

    >>> one = alert_reach(2.5)
    >>> block = {(x + dx, y + dy) for x in range(5) for y in range(5) for dx, dy in one}
    >>> burning_cells(one), len(block), burning_cells(block)
    (1, 77, 25)
    >>> burning_cells(block, reach_cells=0.0), burning_cells([])
    (77, 0)
    """
    area = BurningArea(reach_cells=reach_cells)
    area.add(alert_cells)
    return area.cells


class IncidentBook:
    """Every incident of this run, keyed by id (``F1``, ``F2``... in order of first alert).

    Examples
    --------
    >>> from gcs._alerts import Alert
    >>> book = IncidentBook()
    >>> def alert(x, y):
    ...     return Alert(cell=(x, y), seq=0, stamp_ns=1, sim_s=0.0, temperature_c=90.0,
    ...                  rule="threshold", via="direct", received_ns=1)
    >>> book.add(alert(3, 3)).incident.id, book.add(alert(4, 4)).incident.cells
    ('F1', ((3, 3), (4, 4)))
    >>> book.add(alert(9, 9)).incident.id
    'F2'
    """

    def __init__(
        self,
        *,
        join_cells: int = 1,
        reach_cells: float = ALERT_REACH_CELLS,
        size: tuple[int, int] | None = None,
    ) -> None:
        if join_cells < 1:
            raise ValueError(f"join_cells must be at least 1, not {join_cells}")
        self._near = _offsets(join_cells)
        alert_reach(reach_cells)  # a bad reach fails here, not at the first fire's size
        self._reach = reach_cells
        self._size = size  # the map's (width, height): BurningArea
        # incident -> its burning area, fed its cells in order: valid while the incident's
        # cells tuple only grew at its end (an alert, a merge); dropped when it is replaced.
        self._areas: dict[str, BurningArea] = {}
        self._loose: tuple[Incident, BurningArea] | None = None
        # Since the last synced(): alert cells that only grew a live incident (incident id,
        # cell), or None when anything else changed the live cells (see growth()).
        self._growth: list[tuple[str, Cell]] | None = None
        self._fire_seen: dict[str, int] = {}  # incident -> len of its fire at synced()
        self._incidents: dict[str, Incident] = {}
        self._by_cell: dict[Cell, str] = {}  # live incidents only
        # incident -> (its reported_by tuple, the same as a set), kept while the tuple is that one
        self._reporters: dict[str, tuple[tuple[Cell, ...], set[Cell]]] = {}
        # incident -> (its suspect tuple, the same as an ordered dict), kept as _reporters is
        self._suspects: dict[str, tuple[tuple[Cell, ...], dict[Cell, None]]] = {}
        self._next = 1
        self.revision = 0
        """Counts every change to the book: a reader that keeps something derived from it
        (ground control's planning map) rebuilds it only when this moved."""

    def __len__(self) -> int:
        return len(self._incidents)

    def get(self, incident_id: str) -> Incident | None:
        return self._incidents.get(incident_id)

    def all(self) -> list[Incident]:
        return list(self._incidents.values())

    def live(self) -> list[Incident]:
        return [i for i in self._incidents.values() if i.state in LIVE]

    def at(self, cell: Cell) -> Incident | None:
        """The live incident a cell burns in, if any."""
        incident_id = self._by_cell.get(cell)
        return None if incident_id is None else self._incidents[incident_id]

    def size(self, incident: Incident) -> int:
        """The fire's burning area, in cells: :func:`burning_cells` of its alert area (its
        ``cells``), kept up to date alert by alert. What decides how many vehicles it takes.

        >>> from gcs._alerts import Alert
        >>> book = IncidentBook(reach_cells=1.5)
        >>> for x in range(4):
        ...     for y in range(4):
        ...         added = book.add(Alert(cell=(x, y), seq=0, stamp_ns=1, sim_s=0.0,
        ...             temperature_c=90.0, rule="threshold", via="direct", received_ns=1))
        >>> len(added.incident.cells), book.size(added.incident)
        (16, 4)
        """
        return self._area(incident).cells

    def fire(self, incident: Incident) -> tuple[Cell, ...]:
        """The fire's burning cells as estimated from its alert area (:class:`BurningArea`):
        where a vehicle plans to stand next to and aims its pump at. While no cell's whole
        reach has alerted yet (a fire just found, a reach under 1), its alert area itself.

        >>> from gcs._alerts import Alert
        >>> book = IncidentBook(reach_cells=1.5)
        >>> for x in range(3):
        ...     for y in range(3):
        ...         added = book.add(Alert(cell=(x, y), seq=0, stamp_ns=1, sim_s=0.0,
        ...             temperature_c=90.0, rule="threshold", via="direct", received_ns=1))
        ...         if (x, y) == (0, 0):
        ...             young = book.fire(added.incident)
        >>> young, book.fire(added.incident), book.burns(added.incident, (0, 0))
        (((0, 0),), ((1, 1),), False)
        """
        found = self._area(incident).fire
        return found if found else incident.cells

    def burns(self, incident: Incident, cell: Cell) -> bool:
        """Is ``cell`` one of :meth:`fire`'s cells of ``incident``?"""
        area = self._area(incident)
        return area.burns(cell) if area.fire else self.alerts(incident, cell)

    def alerts(self, incident: Incident, cell: Cell) -> bool:
        """Is ``cell`` in ``incident``'s alert area (its ``cells``), looked up in the book's
        area rather than the tuple (tens of thousands of cells at forest scale)?"""
        return self._area(incident).holds(cell)

    def _area(self, incident: Incident) -> BurningArea:
        if self._incidents.get(incident.id) is not incident:  # not (or no longer) the book's
            # Kept for the one asked last: a caller asks about a cell and its eight neighbours.
            if self._loose is None or self._loose[0] is not incident:
                loose = BurningArea(reach_cells=self._reach, size=self._size)
                loose.add(incident.cells)
                self._loose = (incident, loose)
            return self._loose[1]
        area = self._areas.get(incident.id)
        if area is None:
            area = BurningArea(reach_cells=self._reach, size=self._size)
            self._areas[incident.id] = area
        cells = incident.cells
        if area.alerting < len(cells):
            area.add(cells[area.alerting :])
        return area

    def burning(self) -> set[Cell]:
        """:meth:`fire` of every live incident (not the cells still being checked)."""
        return {c for i in self.live() for c in self.fire(i)}

    def alerting(self) -> set[Cell]:
        """Every cell of every live incident (its alert area; not the cells still being
        checked)."""
        return {c for i in self.live() for c in i.cells}

    def synced(self) -> None:
        """A reader has just taken :meth:`burning` and :meth:`alerting` whole: :meth:`growth`
        counts from here."""
        self._growth = []
        self._fire_seen = {i.id: len(self._area(i).fire) for i in self.live()}

    def growth(self) -> tuple[set[Cell], set[Cell]] | None:
        """What :meth:`burning` and :meth:`alerting` gained since :meth:`synced` (or the last
        call), as (burning, alerting) cells, when that is all that changed: a spreading fire,
        alert by alert, and new fires. None when a reader must take them whole again (a merged
        incident, a fire checked or out, a young fire's first estimated cell, which takes its
        alert area's other cells out of the burning ones), and after that until
        :meth:`synced`.

        A forest-scale fire is tens of thousands of cells: the whole sets cost ground control
        a few milliseconds each on every sync, the growth one alert's cells.

        >>> from gcs._alerts import Alert
        >>> book = IncidentBook(reach_cells=0.0)
        >>> def alert(x, y):
        ...     return Alert(cell=(x, y), seq=0, stamp_ns=1, sim_s=0.0, temperature_c=90.0,
        ...                  rule="threshold", via="direct", received_ns=1)
        >>> _ = book.add(alert(3, 3)); book.synced(); _ = book.add(alert(4, 4))
        >>> book.growth()
        ({(4, 4)}, {(4, 4)})
        >>> _ = book.add(alert(9, 9)); book.growth()  # a new fire
        ({(9, 9)}, {(9, 9)})
        >>> _ = book.start_check("F1", now_ns=2); book.growth() is None
        True
        """
        grown, self._growth = self._growth, []
        if grown is None:
            self._growth = None
            return None
        burning: set[Cell] = set()
        alerting: set[Cell] = set()
        for incident_id, cell in grown:
            alerting.add(cell)
            incident = self._incidents[incident_id]
            fire = self._area(incident).fire
            seen = self._fire_seen.get(incident_id)  # None: a fire new since then
            if not fire:  # young: its alert area is its fire
                burning.add(cell)
                self._fire_seen[incident_id] = 0
            elif seen == 0:  # its first estimated cells: the rest of its alerts burn no more
                self._growth = None
                return None
            else:
                burning.update(fire[seen or 0 :])
                self._fire_seen[incident_id] = len(fire)
        return burning, alerting

    def checking(self) -> list[Incident]:
        """The incidents whose pumped fire is being checked (see :meth:`start_check`)."""
        return [i for i in self.live() if i.checking_since_ns is not None]

    def start_check(self, incident_id: str, *, now_ns: int) -> Incident:
        """The vehicle has pumped: move the incident's cells to ``suspect``.

        A suspect cell is not acknowledged to the sensor network, so its node, if it still
        senses fire, reports it again; such an alert rejoins this incident (as a burning cell)
        rather than opening a new one. :meth:`end_check` drops the suspects.
        """
        old = self._incidents[incident_id]
        suspect = tuple(dict.fromkeys((*old.suspect, *old.cells, *old.reported_by)))
        return self.update(
            incident_id, cells=(), reported_by=(), suspect=suspect, checking_since_ns=now_ns
        )

    def end_check(self, incident_id: str) -> Incident:
        return self.update(incident_id, suspect=(), checking_since_ns=None)

    def add(self, alert: Alert) -> Added:
        """File an accepted alert: join the adjacent live incident, or open a new one."""
        x, y = alert.cell
        by_cell = self._by_cell
        touching = sorted(
            {by_cell[n] for n in ((x + dx, y + dy) for dx, dy in self._near) if n in by_cell},
            key=lambda i: (self._incidents[i].first_seen_ns, int(i[1:])),
        )
        if not touching:
            incident = Incident(
                id=f"F{self._next}",
                cells=(alert.cell,),
                reported_by=(alert.cell,),
                first_seen_ns=alert.stamp_ns,
                first_seen_sim_s=alert.sim_s,
            )
            self._next += 1
            growth = self._growth
            self._store(incident)
            if growth is not None:  # a new fire adds its one cell (young: it burns), no more
                growth.append((incident.id, alert.cell))
                self._growth = growth
            return Added(incident=incident, created=True)
        keep = self._keeper([self._incidents[i] for i in touching])
        if len(touching) == 1:
            return self._grow(keep, alert)
        absorbed = tuple(self._incidents.pop(i) for i in touching if i != keep.id)
        for other in absorbed:
            self._reporters.pop(other.id, None)
            self._suspects.pop(other.id, None)
            self._areas.pop(other.id, None)
        # Ordered unions (a dict keeps the first place of each cell): membership in a list
        # made merging two large fires quadratic, and at forest scale one merge held ground
        # control's loop for 8 s (a vehicle's upload waiting on it was cancelled).
        cells = dict.fromkeys(keep.cells)
        reporters = dict.fromkeys(keep.reported_by)
        suspect = dict.fromkeys(keep.suspect)
        for other in absorbed:
            cells.update(dict.fromkeys(other.cells))
            reporters.update(dict.fromkeys(other.reported_by))
            suspect.update(dict.fromkeys(other.suspect))
        suspect.pop(alert.cell, None)
        cells.setdefault(alert.cell)
        reporters.setdefault(alert.cell)
        oldest = min((keep, *absorbed), key=lambda i: i.first_seen_ns)
        merged = dataclasses.replace(
            keep,
            cells=tuple(cells),
            reported_by=tuple(reporters),
            suspect=tuple(suspect),
            first_seen_ns=oldest.first_seen_ns,
            first_seen_sim_s=oldest.first_seen_sim_s,
        )
        self._store(merged, grown=True)
        return Added(incident=merged, created=False, absorbed=absorbed)

    def _grow(self, incident: Incident, alert: Alert) -> Added:
        """One more cell for one incident: the common case of a spreading fire, without the
        scans and the re-indexing of a merge (an incident of 12,000 cells grows by one cell
        per alert; only its tuples are copied, in C: 10,000 alerts of one fire took 28 s
        before, 0.8 s now)."""
        cell = alert.cell
        cells, reporters, suspect = incident.cells, incident.reported_by, incident.suspect
        pending = self._suspect_dict(incident) if suspect else None
        if pending is not None and cell in pending:  # a pumped fire's cell reported again: it burns
            # Every cell of a large pumped fire is a suspect, and each comes back at once while
            # it still burns: asked of a dict, not the tuple, and found in the tuple from its
            # front, where the cells come back in about the order they went (the sensors'
            # order both times), then cut out by a copy in C. Three scans of the tuples per
            # alert made the check of an 8,000-cell fire cost 1.3-1.7 s of the loop.
            del pending[cell]
            i = suspect.index(cell)
            suspect = suspect[:i] + suspect[i + 1 :]
            self._suspects[incident.id] = (suspect, pending)
            known = self._area(incident).holds(cell)  # not a scan of the cells either
        else:
            # An indexed cell that is not a suspect is one of the incident's cells.
            known = self._by_cell.get(cell) == incident.id
        # Concatenation, not unpacking (RUF005): one copy in C instead of a list and a tuple.
        if not known:
            cells = cells + (cell,)  # noqa: RUF005
        seen = self._reporter_set(incident)
        if cell not in seen:
            reporters = reporters + (cell,)  # noqa: RUF005
            seen.add(cell)
        grown = dataclasses.replace(incident, cells=cells, reported_by=reporters, suspect=suspect)
        # What _store would do, without its scans: the cells of the incident (with its
        # suspects) are the same plus this one, and it is live.
        self._incidents[grown.id] = grown
        self._by_cell[cell] = grown.id
        self.revision += 1
        self._reporters[grown.id] = (reporters, seen)
        if self._growth is not None and not known:
            self._growth.append((grown.id, cell))
        return Added(incident=grown, created=False)

    def _suspect_dict(self, incident: Incident) -> dict[Cell, None]:
        cached = self._suspects.get(incident.id)
        if cached is None or cached[0] is not incident.suspect:
            cached = (incident.suspect, dict.fromkeys(incident.suspect))
            self._suspects[incident.id] = cached
        return cached[1]

    def _reporter_set(self, incident: Incident) -> set[Cell]:
        cached = self._reporters.get(incident.id)
        if cached is None or cached[0] is not incident.reported_by:
            cached = (incident.reported_by, set(incident.reported_by))
            self._reporters[incident.id] = cached
        return cached[1]

    @staticmethod
    def _keeper(candidates: list[Incident]) -> Incident:
        # The merged fire keeps the committed vehicle of the oldest incident that has one, so a
        # merge never takes a vehicle off a fire it is already driving to.
        committed = [c for c in candidates if c.state in WITH_VEHICLE]
        return (committed or candidates)[0]

    def move(self, incident_id: str, state: IncidentState, **fields: Any) -> Incident:
        """Change an incident's state (and any of its fields), checking the life cycle."""
        old = self._incidents.get(incident_id)
        if old is None:
            raise IncidentStateError(incident=incident_id, reason="no such incident")
        if state not in _MOVES[old.state]:
            raise IncidentStateError(
                incident=incident_id, reason=f"cannot go from {old.state} to {state}"
            )
        if state in (S.NEW, S.UNREACHABLE):  # an out fire keeps the vehicle that put it out
            fields.setdefault("vehicle", None)
            fields.setdefault("vehicles", ())
        new = dataclasses.replace(old, state=state, **fields)
        self._store(new)
        return new

    def join(self, incident_id: str, sysid: int, *, now_ns: int) -> Incident:
        """Commit vehicle ``sysid`` to the fire: its first (``assigned``) or one more.

        >>> from gcs._alerts import Alert
        >>> book = IncidentBook()
        >>> _ = book.add(Alert(cell=(3, 3), seq=0, stamp_ns=1, sim_s=0.0, temperature_c=90.0,
        ...                    rule="threshold", via="direct", received_ns=1))
        >>> i = book.join("F1", 2, now_ns=5)
        >>> i = book.join("F1", 1, now_ns=6)
        >>> i.state.value, i.vehicle, i.vehicles, i.dispatched_ns
        ('assigned', 2, (2, 1), 5)
        >>> book.leave("F1", 2).vehicles, book.get("F1").vehicle
        ((1,), 1)
        """
        old = self._incidents.get(incident_id)
        if old is None:
            raise IncidentStateError(incident=incident_id, reason="no such incident")
        if not old.vehicles:
            return self.move(incident_id, S.ASSIGNED, vehicle=sysid, vehicles=(sysid,),
                             reason=None, dispatched_ns=now_ns)  # fmt: skip
        if old.state not in WITH_VEHICLE:
            raise IncidentStateError(
                incident=incident_id, reason=f"cannot take another vehicle when {old.state}"
            )
        if sysid in old.vehicles:
            return old
        return self.update(incident_id, vehicles=(*old.vehicles, sysid))

    def leave(self, incident_id: str, sysid: int) -> Incident:
        """Vehicle ``sysid`` is no longer on the fire; the state is the caller's to change."""
        old = self._incidents[incident_id]
        rest = tuple(v for v in old.vehicles if v != sysid)
        return self.update(incident_id, vehicles=rest, vehicle=rest[0] if rest else old.vehicle)

    def fought(self, incident_id: str, sysid: int) -> Incident:
        """Vehicle ``sysid`` reached the fire (and pumps): it goes on its record."""
        old = self._incidents[incident_id]
        if sysid in old.fought_by:
            return old
        return self.update(incident_id, fought_by=(*old.fought_by, sysid))

    def update(self, incident_id: str, **fields: Any) -> Incident:
        """Change fields other than the state (a reason, a time)."""
        new = dataclasses.replace(self._incidents[incident_id], **fields)
        self._store(new)
        return new

    def restore(self, incidents: Iterable[Incident], next_number: int) -> None:
        """Load incidents saved by an earlier run of ground control."""
        for incident in incidents:
            self._store(incident)
        self._next = max(self._next, next_number)

    @property
    def next_number(self) -> int:
        return self._next

    def _store(self, incident: Incident, *, grown: bool = False) -> None:
        """Keep ``incident``; ``grown``: its cells are the old ones with more at the end."""
        old = self._incidents.get(incident.id)
        self._incidents[incident.id] = incident
        self.revision += 1
        if incident.state not in LIVE or not (
            grown or (old is not None and old.cells is incident.cells)
        ):
            self._areas.pop(incident.id, None)
        cached = self._reporters.get(incident.id)
        if cached is not None and cached[0] is not incident.reported_by:
            del self._reporters[incident.id]
        pending = self._suspects.get(incident.id)
        if pending is not None and pending[0] is not incident.suspect:
            del self._suspects[incident.id]
        if (
            old is not None
            and old.cells is incident.cells
            and old.suspect is incident.suspect
            and (old.state in LIVE) == (incident.state in LIVE)
        ):
            # The same cells, as live as before (a vehicle joined or left, a time was set):
            # nothing to index again -- at forest scale 20,000 cells, 2-3 ms a change, and a
            # dispatch makes three.
            return
        self._growth = None  # the live cells changed otherwise than by growing: see growth()
        mine = (*incident.cells, *incident.suspect)
        if old is not None:  # cells an incident no longer holds (suspects dropped, say)
            kept = set(mine)
            for cell in (*old.cells, *old.suspect):
                if cell not in kept and self._by_cell.get(cell) == incident.id:
                    del self._by_cell[cell]
        for cell in mine:
            if incident.state in LIVE:
                self._by_cell[cell] = incident.id
            elif self._by_cell.get(cell) == incident.id:
                del self._by_cell[cell]

    def payload_bytes(self, stamp_ns: int) -> bytes:
        """:meth:`payload` as the JSON bytes that go on the wire, built without copying the
        cells into lists (``json`` writes a tuple as an array): at forest scale the list names
        tens of thousands of cells twice, several times a second."""
        incidents = [i.to_json_shallow() for i in self._incidents.values()]
        body = {"version": 1, "stamp_ns": stamp_ns, "incidents": incidents}
        return json.dumps(body, separators=(",", ":"), allow_nan=False).encode()

    def payload(self, stamp_ns: int) -> dict[str, Any]:
        """The ``fireline.gcs.Incidents`` message for the whole book."""
        return {
            "version": 1,
            "stamp_ns": stamp_ns,
            "incidents": [i.to_json() for i in self._incidents.values()],
        }
