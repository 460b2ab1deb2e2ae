"""The MAVLink mission protocol, client side, as explicit state machines without I/O.

Source: the MAVLink Mission Protocol (https://mavlink.io/en/services/mission.html): upload
(MISSION_COUNT, then MISSION_REQUEST_INT / MISSION_ITEM_INT per item, ended by the vehicle's
MISSION_ACK), download (MISSION_REQUEST_LIST, MISSION_COUNT, requests, a final MISSION_ACK
from ground control), clear (MISSION_CLEAR_ALL, MISSION_ACK) and set current
(MISSION_SET_CURRENT, confirmed by MISSION_CURRENT), each for MISSION, FENCE and RALLY.

Each machine is fed by a driver: ``start(now)``, then ``on_message(msg, now)`` for every
mission message from the vehicle and ``on_timeout(now)`` once ``now >= deadline``; each call
returns the messages to send. ``now`` is the loop's monotonic clock in seconds, passed in so
tests control time. The machines hold the domain rules that MAVProxy scatters over its module
(``mavproxy_wp.py``):

- the vehicle may ask with the legacy MISSION_REQUEST (ArduPilot does), and may ask for any
  item again, in any order (a duplicated or reordered request is answered, never an error);
- MISSION_ACK ``INVALID_SEQUENCE`` is not final: ArduPilot sends it for an item it did not
  expect, then asks again;
- an upload is done only when the vehicle's MISSION_ACK ``ACCEPTED`` arrives after the last item
  went out (MAVProxy counts an upload done when it sends the last item, and silently fails when
  that item is lost);
- messages of another ``mission_type`` are ignored.

Timeouts come from a shared :class:`~gcs.link._rtt.RttEstimator`, so they follow the link's
measured round trip. Retries count timeouts *without progress*: any new item requested or
received resets the count. The spec recommends 5 retries; that figure is for a clean link. At
30 % loss each way a round trip succeeds with probability 0.49, five misses in a row happen on
0.51**5 = 3.5 % of items, and a 200-item upload would almost never finish. The default of 20
(0.51**20 = 1.4e-6 per item) makes a 200-item upload at that loss fail about once in 3500.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence

from gcs._errors import MissionTransferError
from gcs.link._messages import (
    GotAck,
    GotCount,
    GotCurrent,
    GotItem,
    GotRequest,
    Incoming,
    MissionResult,
    Outgoing,
    SendAck,
    SendClearAll,
    SendCount,
    SendItem,
    SendRequest,
    SendRequestList,
    SendSetCurrent,
    result_name,
)
from gcs.link._rtt import RttEstimator
from missions import ItemInt, MissionType

DEFAULT_MAX_RETRIES = 20
INITIAL_ITEM_TIMEOUT_S = 0.25


class Phase(enum.Enum):
    IDLE = "idle"
    AWAIT_REQUEST = "await_request"  # upload: MISSION_COUNT sent
    SENDING_ITEMS = "sending_items"  # upload: answering requests
    AWAIT_ACK = "await_ack"  # upload: last item sent, waiting for the vehicle's verdict
    AWAIT_COUNT = "await_count"  # download: MISSION_REQUEST_LIST sent
    RECEIVING_ITEMS = "receiving_items"  # download: requesting items
    CLEARING = "clearing"  # MISSION_CLEAR_ALL sent
    SETTING_CURRENT = "setting_current"  # MISSION_SET_CURRENT sent
    DONE = "done"
    FAILED = "failed"

    # Members are singletons: hash them by identity, in C. Enum's own __hash__ is a Python
    # function, and every move of a machine hashes its phase twice (_TRANSITIONS).
    __hash__ = object.__hash__


_TRANSITIONS: dict[Phase, frozenset[Phase]] = {
    Phase.IDLE: frozenset(
        {
            Phase.AWAIT_REQUEST,
            Phase.AWAIT_ACK,  # an empty upload: MISSION_COUNT 0 is answered by the ACK
            Phase.AWAIT_COUNT,
            Phase.CLEARING,
            Phase.SETTING_CURRENT,
        }
    ),
    Phase.AWAIT_REQUEST: frozenset(
        {Phase.AWAIT_REQUEST, Phase.SENDING_ITEMS, Phase.AWAIT_ACK, Phase.FAILED}
    ),
    Phase.SENDING_ITEMS: frozenset({Phase.SENDING_ITEMS, Phase.AWAIT_ACK, Phase.FAILED}),
    Phase.AWAIT_ACK: frozenset({Phase.AWAIT_ACK, Phase.DONE, Phase.FAILED}),
    Phase.AWAIT_COUNT: frozenset({Phase.RECEIVING_ITEMS, Phase.DONE, Phase.FAILED}),
    Phase.RECEIVING_ITEMS: frozenset({Phase.DONE, Phase.FAILED}),
    Phase.CLEARING: frozenset({Phase.DONE, Phase.FAILED}),
    Phase.SETTING_CURRENT: frozenset({Phase.DONE, Phase.FAILED}),
    Phase.DONE: frozenset(),
    Phase.FAILED: frozenset(),
}


class _Transfer:
    """What every machine shares: the phase, the deadline, retries and the RTT samples."""

    operation = "transfer"

    def __init__(
        self,
        mission_type: MissionType,
        *,
        rtt: RttEstimator | None = None,
        max_retries: int = DEFAULT_MAX_RETRIES,
        stale_until: float = -math.inf,
    ) -> None:
        if max_retries < 0:
            raise ValueError(f"max_retries must be >= 0, got {max_retries}")
        self.mission_type = MissionType(mission_type)
        self.rtt = rtt if rtt is not None else RttEstimator()
        self.max_retries = max_retries
        self.stale_until = stale_until
        self.phase = Phase.IDLE
        # DONE or FAILED (kept by _go: the driver asks after every message, so no property).
        self.finished = False
        self.deadline: float | None = None
        self.error: MissionTransferError | None = None
        self.retries = 0  # consecutive timeouts without progress
        self.timeouts = 0  # all timeouts, for the statistics
        self.sent = 0  # messages handed to the driver
        self._probe: tuple[object, float, bool] | None = None  # (awaited key, sent at, resent)

    # -- the driver's view ---------------------------------------------------------------------

    def on_message(self, msg: Incoming, now: float) -> list[Outgoing]:
        """Feed one mission message from the vehicle; returns what to send."""
        self._check_running("on_message")
        if isinstance(msg, GotCurrent):
            return self._handle(msg, now)
        kind = msg.item.mission_type if isinstance(msg, GotItem) else msg.mission_type
        if kind != self.mission_type:
            return []
        if isinstance(msg, GotAck) and msg.result == MissionResult.ERROR and now < self.stale_until:
            # ArduPilot answers each late copy of an item of the upload that just ended with
            # ERROR ("not receiving"); those arrive for a moment after it, and judge nothing.
            return []
        return self._handle(msg, now)

    def on_timeout(self, now: float) -> list[Outgoing]:
        """Call when ``now >= deadline``; earlier calls change nothing."""
        self._check_running("on_timeout")
        if self.deadline is None or now < self.deadline:
            return []
        self.timeouts += 1
        self.retries += 1
        if self.retries > self.max_retries:
            self._fail("TIMEOUT", f"no answer after {self.max_retries} retries in {self.phase}")
            return []
        if self._probe is not None:
            key, sent_at, _ = self._probe
            self._probe = (key, sent_at, True)
        return self._out(self._resend(now), now)

    # -- for the subclasses --------------------------------------------------------------------

    def _handle(self, msg: Incoming, now: float) -> list[Outgoing]:
        raise NotImplementedError

    def _resend(self, now: float) -> list[Outgoing]:
        raise NotImplementedError

    def _begin(self, phase: Phase, out: list[Outgoing], now: float) -> list[Outgoing]:
        if self.phase is not Phase.IDLE:
            raise RuntimeError(f"cannot start a {self.operation} in phase {self.phase.name}")
        self._go(phase)
        return self._out(out, now)

    def _go(self, phase: Phase) -> None:
        if phase not in _TRANSITIONS[self.phase]:
            raise RuntimeError(
                f"{self.operation}: cannot go from {self.phase.name} to {phase.name}"
            )
        self.phase = phase
        if phase is Phase.DONE or phase is Phase.FAILED:
            self.finished = True
            self.deadline = None

    def _check_running(self, what: str) -> None:
        if self.phase is Phase.IDLE or self.finished:
            raise RuntimeError(f"{self.operation}: {what} in phase {self.phase.name}")

    def _timeout_s(self) -> float:
        return self.rtt.rto_s

    def _out(self, out: list[Outgoing], now: float) -> list[Outgoing]:
        if not self.finished:
            self.deadline = now + self._timeout_s()
        self.sent += len(out)
        return out

    def _await(self, key: object, now: float) -> None:
        """The next reply that matches ``key`` measures the round trip (Karn's rule applies)."""
        self._probe = (key, now, False)

    def _answered(self, key: object, now: float) -> None:
        if self._probe is not None and self._probe[0] == key:
            _, sent_at, resent = self._probe
            if not resent:
                self.rtt.sample(now - sent_at)
            self._probe = None

    def _progress(self) -> None:
        self.retries = 0

    def _fail(self, result: str, detail: str = "") -> None:
        self.error = MissionTransferError(
            operation=self.operation,
            result=result,
            mission_type=self.mission_type.name.lower(),
            detail=detail,
        )
        self._go(Phase.FAILED)


class Upload(_Transfer):
    """Send ``items`` (``ItemInt`` with ``seq`` 0..n-1, all of one mission type).

    Recovery on a timeout is go-back-N: every item from the one the vehicle asked for last up
    to one past the furthest ever sent goes out again, in order. ArduPilot
    (``MissionItemProtocol.cpp``) takes any item whose ``seq`` is the one it expects, asked for
    or not, and answers any other with a non-final INVALID_SEQUENCE; so when the message lost
    was the vehicle's request for the next item, the extra items move the upload on at once
    instead of after ArduPilot's own 1 s re-request (which alone makes a 200-item upload at
    30 % loss fail about one time in four against its 8 s cancel). Each timeout without
    progress reaches one item further. On a clean link no timeout fires and nothing extra is
    sent.

    The final MISSION_ACK can be lost too. ArduPilot answers the repeated last item with
    MISSION_ACK ERROR, since it is no longer receiving; that ERROR, after a repeat, ends the
    upload as ``confirmed = False``: the vehicle's verdict was lost, and only reading the
    mission back can tell (the driver always does).
    """

    operation = "upload"

    def __init__(
        self,
        items: Sequence[ItemInt],
        mission_type: MissionType,
        *,
        rtt: RttEstimator | None = None,
        max_retries: int = DEFAULT_MAX_RETRIES,
        stale_until: float = -math.inf,
    ) -> None:
        super().__init__(mission_type, rtt=rtt, max_retries=max_retries, stale_until=stale_until)
        for index, item in enumerate(items):
            if item.seq != index:
                raise ValueError(f"item {index} has seq {item.seq}: items must be numbered 0..n-1")
            if item.mission_type != self.mission_type:
                raise ValueError(
                    f"item {index} is of type {MissionType(item.mission_type).name}, "
                    f"not {self.mission_type.name}"
                )
        self.items = tuple(items)
        # What each item's answer is, made once here rather than once per request.
        self._answers = tuple(SendItem(item=item) for item in self.items)
        self.confirmed = False  # the vehicle's ACCEPTED arrived
        self.requests = 0
        self._highest = -1  # highest seq requested so far
        self._furthest = -1  # highest seq sent so far
        self._last_out = False  # the last item has been sent at least once
        self._repeated_last = False  # ... and then something was sent again

    def _timeout_s(self) -> float:
        # Until the link is measured: the spec's defaults, 1.5 s for the count and 250 ms per
        # item. The item timeout must stay under the vehicle's own re-request period (1 s on
        # ArduPilot): a request the vehicle repeats on its timer would otherwise pass for a
        # slow reply and, measured, inflate every later timeout.
        if self.rtt.samples:
            return self.rtt.rto_s
        return INITIAL_ITEM_TIMEOUT_S if self._highest >= 0 else self.rtt.rto_s

    def start(self, now: float) -> list[Outgoing]:
        # The count's reply is not timed: ArduPilot may answer it from its re-request timer.
        self._last_out = not self.items
        return self._begin(
            Phase.AWAIT_REQUEST if self.items else Phase.AWAIT_ACK,
            [SendCount(count=len(self.items), mission_type=self.mission_type)],
            now,
        )

    def on_request(self, seq: int, mission_type: int, now: float) -> list[Outgoing]:
        """What :meth:`on_message` does with a :class:`GotRequest` for item ``seq`` (legacy
        or not: the answer is the same), without the message value. The vehicle's driver
        calls it for each request it reads straight from the link's bytes, once per item."""
        self._check_running("on_request")
        if mission_type != self.mission_type:
            return []
        return self._on_request(seq, now)

    def _handle(self, msg: Incoming, now: float) -> list[Outgoing]:
        if isinstance(msg, GotRequest):
            return self._on_request(msg.seq, now)
        if isinstance(msg, GotAck):
            return self._on_ack(msg, now)
        return []

    def _on_request(self, seq: int, now: float) -> list[Outgoing]:
        if not 0 <= seq < len(self.items):
            return []  # a request for an item we never announced: nothing sensible to send
        self.requests += 1
        self._answered(("request", seq), now)
        if seq > self._highest:
            self._highest = seq
            self._progress()
        self._await(("request", seq + 1) if seq + 1 < len(self.items) else "ack", now)
        # A stale, reordered request for an earlier item does not move us back: the vehicle
        # decides what it still needs, so answer it and wait for the next.
        return self._out(self._send(seq, seq + 1), now)

    def _send(self, first: int, end: int) -> list[Outgoing]:
        """Items ``first`` to ``end - 1``, in order."""
        if self._last_out:
            self._repeated_last = True
        if end == len(self.items):
            self._last_out = True
        if end - 1 > self._furthest:
            self._furthest = end - 1
        self._go(Phase.AWAIT_ACK if self._last_out else Phase.SENDING_ITEMS)
        return list(self._answers[first:end])

    def _on_ack(self, msg: GotAck, now: float) -> list[Outgoing]:
        if msg.result == MissionResult.INVALID_SEQUENCE:
            return []  # not final: the vehicle asks again for what it wants
        if msg.result == MissionResult.ACCEPTED:
            if self._last_out:
                self._answered("ack", now)
                self.confirmed = True
                self._go(Phase.DONE)
            # An ACCEPTED before the last item went out is a stale ACK of an earlier
            # transfer (a duplicate arriving late): it says nothing about this one.
            return []
        if msg.result == MissionResult.ERROR and self._repeated_last:
            self._go(Phase.DONE)  # unconfirmed: the verdict was lost (see the class docstring)
            return []
        self._fail(result_name(msg.result), f"the vehicle refused after {self._highest + 1} items")
        return []

    def _resend(self, now: float) -> list[Outgoing]:
        if self._highest < 0:
            return [SendCount(count=len(self.items), mission_type=self.mission_type)]
        end = min(self._furthest + 2, len(self.items))
        return self._send(self._highest, end)


class Download(_Transfer):
    """Read the vehicle's items of one mission type; ``items`` holds them when done.

    Up to ``window`` requests are outstanding at once (each answered on its own, so a lost
    one costs one timeout for the whole window instead of one per item); on a timeout every
    outstanding request is sent again, as MAVProxy re-requests missing items in batches.
    """

    operation = "download"

    def __init__(
        self,
        mission_type: MissionType,
        *,
        rtt: RttEstimator | None = None,
        max_retries: int = DEFAULT_MAX_RETRIES,
        window: int = 8,
        stale_until: float = -math.inf,
    ) -> None:
        super().__init__(mission_type, rtt=rtt, max_retries=max_retries, stale_until=stale_until)
        if window < 1:
            raise ValueError(f"window must be >= 1, got {window}")
        self.window = window
        self.count: int | None = None
        self._received: dict[int, ItemInt] = {}
        self._outstanding: dict[int, tuple[float, bool]] = {}  # seq -> (asked at, resent)
        self._next = 0  # lowest seq never asked for

    @property
    def items(self) -> list[ItemInt]:
        if self.phase is not Phase.DONE:
            raise RuntimeError(f"download: items read in phase {self.phase.name}")
        return [self._received[seq] for seq in range(self.count or 0)]

    def start(self, now: float) -> list[Outgoing]:
        self._await("count", now)
        return self._begin(
            Phase.AWAIT_COUNT, [SendRequestList(mission_type=self.mission_type)], now
        )

    def _handle(self, msg: Incoming, now: float) -> list[Outgoing]:
        if isinstance(msg, GotCount):
            return self._on_count(msg, now)
        if isinstance(msg, GotItem):
            return self._on_item(msg, now)
        if isinstance(msg, GotAck) and msg.result not in (
            MissionResult.ACCEPTED,
            MissionResult.INVALID_SEQUENCE,
        ):
            self._fail(result_name(msg.result), "the vehicle ended the download")
        return []

    def _on_count(self, msg: GotCount, now: float) -> list[Outgoing]:
        if self.phase is not Phase.AWAIT_COUNT:
            return []  # a duplicate of the count we already have
        self._answered("count", now)
        self._progress()
        self.count = msg.count
        if msg.count == 0:
            self._go(Phase.DONE)
            return self._out([self._ack()], now)
        self._go(Phase.RECEIVING_ITEMS)
        return self._out(self._fill(now), now)

    def _on_item(self, msg: GotItem, now: float) -> list[Outgoing]:
        if self.phase is not Phase.RECEIVING_ITEMS or self.count is None:
            return []
        seq = msg.item.seq
        if not 0 <= seq < self.count or seq in self._received:
            return []  # out of range, or a duplicate
        asked = self._outstanding.pop(seq, None)
        if asked is not None and not asked[1]:
            self.rtt.sample(now - asked[0])  # Karn: only a request sent once measures
        self._received[seq] = msg.item
        self._progress()
        if len(self._received) == self.count:
            self._go(Phase.DONE)
            return self._out([self._ack()], now)
        return self._out(self._fill(now), now)

    def _fill(self, now: float) -> list[Outgoing]:
        """Ask for the next items never asked for, up to ``window`` outstanding."""
        assert self.count is not None
        out: list[Outgoing] = []
        while len(self._outstanding) < self.window and self._next < self.count:
            seq, self._next = self._next, self._next + 1
            if seq in self._received:
                continue  # arrived unasked (a vehicle may send items on its own)
            self._outstanding[seq] = (now, False)
            out.append(SendRequest(seq=seq, mission_type=self.mission_type))
        return out

    def _ack(self) -> SendAck:
        return SendAck(result=MissionResult.ACCEPTED, mission_type=self.mission_type)

    def _resend(self, now: float) -> list[Outgoing]:
        if self.phase is Phase.AWAIT_COUNT:
            return [SendRequestList(mission_type=self.mission_type)]
        for seq in self._outstanding:
            self._outstanding[seq] = (now, True)
        return [SendRequest(seq=seq, mission_type=self.mission_type) for seq in self._outstanding]


class Clear(_Transfer):
    """Delete every item of one mission type on the vehicle."""

    operation = "clear"

    def start(self, now: float) -> list[Outgoing]:
        self._await("ack", now)
        return self._begin(Phase.CLEARING, [SendClearAll(mission_type=self.mission_type)], now)

    def _handle(self, msg: Incoming, now: float) -> list[Outgoing]:
        if not isinstance(msg, GotAck) or msg.result == MissionResult.INVALID_SEQUENCE:
            return []
        self._answered("ack", now)
        if msg.result == MissionResult.ACCEPTED:
            self._go(Phase.DONE)
        else:
            self._fail(result_name(msg.result))
        return []

    def _resend(self, now: float) -> list[Outgoing]:
        return [SendClearAll(mission_type=self.mission_type)]


class SetCurrent(_Transfer):
    """Make item ``seq`` the one the vehicle runs next (MISSION type only)."""

    operation = "set current"

    def __init__(
        self,
        seq: int,
        *,
        rtt: RttEstimator | None = None,
        max_retries: int = DEFAULT_MAX_RETRIES,
        stale_until: float = -math.inf,
    ) -> None:
        super().__init__(
            MissionType.MISSION, rtt=rtt, max_retries=max_retries, stale_until=stale_until
        )
        if seq < 0:
            raise ValueError(f"seq must be >= 0, got {seq}")
        self.seq = seq

    def start(self, now: float) -> list[Outgoing]:
        self._await("current", now)
        return self._begin(Phase.SETTING_CURRENT, [SendSetCurrent(seq=self.seq)], now)

    def _handle(self, msg: Incoming, now: float) -> list[Outgoing]:
        if isinstance(msg, GotCurrent) and msg.seq == self.seq:
            self._answered("current", now)
            self._go(Phase.DONE)
        elif isinstance(msg, GotAck) and msg.result not in (
            MissionResult.ACCEPTED,
            MissionResult.INVALID_SEQUENCE,
        ):
            self._fail(result_name(msg.result))
        return []

    def _resend(self, now: float) -> list[Outgoing]:
        return [SendSetCurrent(seq=self.seq)]


Transfer = Upload | Download | Clear | SetCurrent
