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

At forest scale (issue 12: a front of thousands of burning cells, every node repeating until it
is acknowledged) the intake must not be the bottleneck, and it must not lose a fire:

- Zenoh's thread only leaves each payload in an :class:`AlertInbox` (a dict lookup and an
  append under a lock); the loop takes the whole inbox at once. The inbox holds at most
  ``per_key`` payloads per key (the first ones, and the newest in the last place: the payloads
  between are counted ``coalesced``, never examined) and at most ``max_keys`` keys (a payload
  on a new key beyond that is counted ``shed`` and logged). Both are repeats a node makes
  again: a node repeats until ground control lists its cell, so neither loses a fire.
- A payload on the key of a cell that is already reported is counted a ``duplicate`` at once,
  without being parsed: whatever it holds, it cannot make a fire that ground control does not
  already know. **This is the one change of reason:** a malformed, mismatched, stale, future
  or forged payload on such a key is counted ``duplicate``, not under its own reason (it is
  still refused, and nothing of it is used). A payload on any other key is checked in full.
- The schema check is ``logs.decode``'s: jsonschema-rs, with python-jsonschema only for the
  message of a payload it refuses.
- Duplicates are logged at DEBUG, with a count at INFO every ``LOG_WINDOW_S``; every other
  reason at WARNING, the first ``LOG_BURST`` of each reason per window, then a count.
"""

from __future__ import annotations

import logging
import threading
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
# Logging every refused payload of a fire front took more of ground control's loop than checking
# them (a file handler flushes each record; measured: 4 ms per duplicate under a profiler).
LOG_WINDOW_S = 10.0
LOG_BURST = 20
# A node's repeats between two takes of the inbox beyond this many are coalesced; and the inbox
# holds this many keys at most (a 1000 x 1000 forest has a million cells).
PER_KEY = 8
MAX_KEYS = 1 << 21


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


_LEVEL = {r: logging.INFO if r is Rejection.DUPLICATE else logging.WARNING for r in Rejection}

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
        self._window_len_ns = round(LOG_WINDOW_S * 1e9)
        self._window_ns = 0
        self._logged: Counter[Rejection] = Counter()
        self._unlogged: Counter[Rejection] = Counter()

    def accept(self, suffix: str, payload: bytes, *, now_ns: int) -> Alert | Refused:
        """Check one payload received on ``suffix`` (the key after ``fireline/<site>/``)."""
        key_cell = _cell_of_key(suffix)
        if key_cell is not None and key_cell in self._reported:
            # The flood of a fire front: a repeat of a known fire, counted without parsing.
            known = self._refuse(suffix, Rejection.DUPLICATE, "the cell is already reported")
            self.counts[Rejection.DUPLICATE.value] += 1
            self._note(Rejection.DUPLICATE, suffix, known.error, now_ns)
            return known
        result = self._check(suffix, key_cell, payload, now_ns)
        if isinstance(result, Refused):
            self.counts[result.reason.value] += 1
            self._note(result.reason, suffix, result.error, now_ns)
        else:
            self.counts["accepted"] += 1
            self._reported[result.cell] = result.stamp_ns
        return result

    def missed(self, *, coalesced: int, shed: int) -> None:
        """Count what the inbox did not keep (see :class:`AlertInbox`)."""
        if coalesced:
            self.counts["coalesced"] += coalesced
            log.debug("%d repeated alerts coalesced", coalesced)
        if shed:
            self.counts["shed"] += shed
            log.warning("%d alerts shed: more than %d keys waiting at once", shed, MAX_KEYS)

    def _note(self, reason: Rejection, suffix: str, error: object, now_ns: int) -> None:
        if now_ns - self._window_ns >= self._window_len_ns:
            for r, n in sorted(self._unlogged.items()):
                log.log(_LEVEL[r], "%d more %s alerts in the last %.0f s", n, r.value,
                        (now_ns - self._window_ns) / 1e9)  # fmt: skip
            self._unlogged.clear()
            self._logged.clear()
            self._window_ns = now_ns
        if reason is Rejection.DUPLICATE:
            log.debug("%s (%s)", error, reason.value)
            self._unlogged[reason] += 1
        elif self._logged[reason] < LOG_BURST:
            self._logged[reason] += 1
            log.warning("%s (%s)", error, reason.value)
        else:
            self._unlogged[reason] += 1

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

    def _check(
        self, suffix: str, key_cell: Cell | None, payload: bytes, now_ns: int
    ) -> Alert | Refused:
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


class AlertInbox:
    """Where Zenoh's thread leaves alert payloads for the loop: O(1) per sample, and bounded.

    Payloads wait by key, in the order they came; a key holds at most ``per_key`` of them (when
    it is full, the newest replaces the last, and the one replaced is counted ``coalesced``), and
    the inbox at most ``max_keys`` keys (a payload on one more is counted ``shed``). The loop
    takes everything at once with :meth:`take`.

    Examples
    --------
    >>> inbox = AlertInbox(per_key=2)
    >>> inbox.offer("a", b"1", 1), inbox.offer("a", b"2", 2), inbox.offer("a", b"3", 3)
    (True, False, False)
    >>> taken = inbox.take()
    >>> [p for _, p, _ in taken.payloads], taken.coalesced, len(inbox)
    ([b'1', b'3'], 1, 0)
    """

    def __init__(self, *, per_key: int = PER_KEY, max_keys: int = MAX_KEYS) -> None:
        if per_key < 2 or max_keys < 1:
            raise ValueError("an inbox keeps at least two payloads per key and one key")
        self.per_key, self.max_keys = per_key, max_keys
        self._lock = threading.Lock()
        self._slots: dict[str, list[tuple[bytes, int]]] = {}
        self._size = 0
        self._coalesced = 0
        self._shed = 0
        self.peak = 0
        """The most payloads that waited at once."""

    def __len__(self) -> int:
        return self._size

    def offer(self, key: str, payload: bytes, received_perf_ns: int) -> bool:
        """Leave one payload (any thread). True when the inbox was empty: wake the loop."""
        with self._lock:
            slot = self._slots.get(key)
            if slot is None:
                if len(self._slots) >= self.max_keys:
                    self._shed += 1
                    return False
                self._slots[key] = [(payload, received_perf_ns)]
            elif len(slot) < self.per_key:
                slot.append((payload, received_perf_ns))
            else:
                slot[-1] = (payload, received_perf_ns)
                self._coalesced += 1
                return False
            self._size += 1
            self.peak = max(self.peak, self._size)
            return self._size == 1

    def take(self) -> Taken:
        """Everything waiting, key by key in the order the keys first came; the inbox empties."""
        with self._lock:  # only the swap: Zenoh's thread waits for no more than that
            slots, self._slots = self._slots, {}
            coalesced, shed = self._coalesced, self._shed
            self._size = self._coalesced = self._shed = 0
        return Taken(
            payloads=[(k, p, t) for k, slot in slots.items() for p, t in slot],
            coalesced=coalesced,
            shed=shed,
        )


@dataclass(frozen=True, slots=True, kw_only=True)
class Taken:
    """One take of the inbox: (key, payload, received perf ns) in order, and what it dropped."""

    payloads: list[tuple[str, bytes, int]]
    coalesced: int
    shed: int
