"""Alert intake: every payload on ``wsan/alerts/<x>/<y>`` is checked before it can move a vehicle.

An alert is refused, counted under its reason and logged, never raised to the caller's loop:

- ``malformed``    not JSON, or breaks the ``fireline.wsan.Alert`` schema (``logs.decode``)
- ``key_mismatch`` the payload's cell is not the cell its key names (a relay bug or a forgery)
- ``outside_grid`` the cell is not on ground control's map
- ``stale``        sensed longer ago than ``max_age_s`` (a replay, or a node with a dead clock)
- ``future``       sensed more than ``max_skew_s`` ahead of ground control's clock
- ``forged``       the per-node signature is missing or wrong (when keys are configured)
- ``duplicate``    the cell was already reported: several nodes, a cluster head and its node,
  or a node repeating an unacknowledged alert. The first report wins, as in the thesis
  (ch. 5.3.2: "when more than one corner node sends the same coordinate information
  regarding the fire, it will be discarded").

A cell stays reported until its incident is out (:meth:`AlertIntake.close`); after that only an
alert sensed later than the moment it went out is a new fire, so late repeats of the old one
are still duplicates.
"""

from __future__ import annotations

import logging
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

from gcs._errors import AlertError
from logs import PayloadError, decode

Cell = tuple[int, int]
log = logging.getLogger("gcs.alerts")

# Defaults chosen for a drill: a node's alert older than five minutes is not a fire to drive to
# (its node would have repeated it with a fresh stamp), and 5 s covers clock skew between hosts
# without NTP discipline.
MAX_AGE_S = 300.0
MAX_SKEW_S = 5.0


class Rejection(StrEnum):
    MALFORMED = "malformed"
    KEY_MISMATCH = "key_mismatch"
    OUTSIDE_GRID = "outside_grid"
    STALE = "stale"
    FUTURE = "future"
    FORGED = "forged"
    DUPLICATE = "duplicate"


@dataclass(frozen=True, slots=True, kw_only=True)
class Alert:
    """An accepted fire alert: the node's cell and what it sensed."""

    cell: Cell
    seq: int
    stamp_ns: int
    sim_s: float
    temperature_c: float
    rule: str
    via: str
    received_ns: int


@dataclass(frozen=True, slots=True, kw_only=True)
class Refused:
    """Why one payload was refused (the error also names the key)."""

    reason: Rejection
    error: AlertError


Verifier = Callable[[dict[str, Any]], str | None]
"""Returns why a decoded alert is not authentic, or None when it is (see ``gcs._signing``)."""


def _cell_of_key(suffix: str) -> Cell | None:
    parts = suffix.split("/")
    if len(parts) != 4 or parts[:2] != ["wsan", "alerts"]:
        return None
    try:
        return (int(parts[2]), int(parts[3]))
    except ValueError:
        return None


class AlertIntake:
    """Validates alerts against the schema, the grid, the clock and what was already seen.

    Parameters
    ----------
    width, height : int
        The grid; a cell outside ``0..width-1, 0..height-1`` is refused.
    max_age_s, max_skew_s : float
        How old, or how far in the future, a ``stamp_ns`` may be against ``now_ns``.
    verify : callable, optional
        Checks a node's signature; None accepts unsigned alerts.

    Examples
    --------
    >>> intake = AlertIntake(width=10, height=10)
    >>> body = (b'{"version":1,"x":3,"y":4,"seq":0,"stamp_ns":1000,"sim_s":0,'
    ...         b'"temperature_c":80,"rule":"threshold"}')
    >>> intake.accept("wsan/alerts/3/4", body, now_ns=2000).cell
    (3, 4)
    >>> intake.accept("wsan/alerts/3/4", body, now_ns=2000).reason.value
    'duplicate'
    >>> intake.counts["accepted"], intake.counts["duplicate"]
    (1, 1)
    """

    def __init__(
        self,
        *,
        width: int,
        height: int,
        max_age_s: float = MAX_AGE_S,
        max_skew_s: float = MAX_SKEW_S,
        verify: Verifier | None = None,
    ) -> None:
        self.width, self.height = width, height
        self.max_age_ns = round(max_age_s * 1e9)
        self.max_skew_ns = round(max_skew_s * 1e9)
        self.verify = verify
        self.counts: Counter[str] = Counter()
        self._reported: dict[Cell, int] = {}  # cell -> stamp_ns of the first report
        self._closed: dict[Cell, int] = {}  # cell -> UTC ns at which its incident went out

    def accept(self, suffix: str, payload: bytes, *, now_ns: int) -> Alert | Refused:
        """Check one payload received on ``suffix`` (the key after ``fireline/<site>/``)."""
        result = self._check(suffix, payload, now_ns)
        if isinstance(result, Refused):
            self.counts[result.reason.value] += 1
            level = logging.INFO if result.reason is Rejection.DUPLICATE else logging.WARNING
            log.log(level, "%s (%s)", result.error, result.reason.value)
        else:
            self.counts["accepted"] += 1
            self._reported[result.cell] = result.stamp_ns
        return result

    def is_reported(self, cell: Cell) -> bool:
        return cell in self._reported

    def close(self, cells: list[Cell], *, out_ns: int) -> None:
        """The incident holding ``cells`` is out: a later alert there is a new fire."""
        for cell in cells:
            self._reported.pop(cell, None)
            self._closed[cell] = out_ns

    def restore(self, cells: list[Cell], *, stamp_ns: int) -> None:
        """Mark cells reported without an alert (ground control restarting from its state)."""
        for cell in cells:
            self._reported.setdefault(cell, stamp_ns)

    def _refuse(self, suffix: str, reason: Rejection, why: str) -> Refused:
        return Refused(reason=reason, error=AlertError(key=suffix, reason=why))

    def _check(self, suffix: str, payload: bytes, now_ns: int) -> Alert | Refused:
        key_cell = _cell_of_key(suffix)
        if key_cell is None:
            return self._refuse(suffix, Rejection.MALFORMED, "the key is not wsan/alerts/<x>/<y>")
        try:
            obj = decode(suffix, payload)
        except PayloadError as exc:
            return self._refuse(suffix, Rejection.MALFORMED, exc.reason)
        cell = (int(obj["x"]), int(obj["y"]))
        if cell != key_cell:
            return self._refuse(
                suffix, Rejection.KEY_MISMATCH, f"the payload names cell {cell[0]},{cell[1]}"
            )
        if not (0 <= cell[0] < self.width and 0 <= cell[1] < self.height):
            return self._refuse(
                suffix,
                Rejection.OUTSIDE_GRID,
                f"cell {cell[0]},{cell[1]} is outside the {self.width} x {self.height} grid",
            )
        stamp_ns = int(obj["stamp_ns"])
        if stamp_ns < now_ns - self.max_age_ns:
            age_s = (now_ns - stamp_ns) / 1e9
            return self._refuse(
                suffix,
                Rejection.STALE,
                f"sensed {age_s:.1f} s ago (limit {self.max_age_ns / 1e9:g} s)",
            )
        if stamp_ns > now_ns + self.max_skew_ns:
            ahead_s = (stamp_ns - now_ns) / 1e9
            return self._refuse(
                suffix,
                Rejection.FUTURE,
                f"stamped {ahead_s:.1f} s in the future (limit {self.max_skew_ns / 1e9:g} s)",
            )
        if self.verify is not None:
            why = self.verify(obj)
            if why is not None:
                return self._refuse(suffix, Rejection.FORGED, why)
        if cell in self._reported:
            return self._refuse(suffix, Rejection.DUPLICATE, "the cell is already reported")
        closed = self._closed.get(cell)
        if closed is not None and stamp_ns <= closed:
            return self._refuse(
                suffix, Rejection.DUPLICATE, "sensed before this cell's fire was put out"
            )
        relay = obj.get("relay") or {}
        return Alert(
            cell=cell,
            seq=int(obj["seq"]),
            stamp_ns=stamp_ns,
            sim_s=float(obj["sim_s"]),
            temperature_c=float(obj["temperature_c"]),
            rule=str(obj["rule"]),
            via=str(relay.get("via", "direct")),
            received_ns=now_ns,
        )
