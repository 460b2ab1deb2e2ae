"""Link impairment for tests and drills: seeded drop, latency, duplication and reordering.

Applied per MAVLink message (a frame stays whole: a lossy radio loses packets, not bytes), once
in each direction of each link. No I/O and no clock: the link gives ``now_s`` (its monotonic
clock) and takes out what is due.
"""

from __future__ import annotations

import heapq
import itertools
import math
import random
from dataclasses import dataclass, field
from typing import Generic, TypeVar

from sitl_bridge._rover_errors import RoverConfigError

T = TypeVar("T")

# A reordered message is held back this much longer than the others, so later ones overtake.
REORDER_HOLD_S = 0.03


@dataclass(frozen=True, slots=True, kw_only=True)
class Impairment:
    """What to do to a link. Probabilities are per message; ``seed`` makes it repeatable."""

    drop: float = 0.0
    latency_s: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("drop", "duplicate", "reorder"):
            p = getattr(self, name)
            if not (math.isfinite(p) and 0.0 <= p <= 1.0):
                raise RoverConfigError(option=name, value=p, reason="must be in 0..1")
        if not (math.isfinite(self.latency_s) and self.latency_s >= 0.0):
            raise RoverConfigError(option="latency_s", value=self.latency_s, reason="must be >= 0")

    @property
    def active(self) -> bool:
        return bool(self.drop or self.latency_s or self.duplicate or self.reorder)


@dataclass(slots=True)
class ImpairedQueue(Generic[T]):
    """Messages in, impaired messages out when due.

    >>> q: ImpairedQueue[str] = ImpairedQueue(Impairment(latency_s=0.1), random.Random(1))
    >>> q.push("a", now_s=0.0); q.push("b", now_s=0.01)
    >>> q.pop_due(now_s=0.05), q.pop_due(now_s=0.2)
    ([], ['a', 'b'])
    """

    impairment: Impairment
    rng: random.Random
    _heap: list[tuple[float, int, T]] = field(default_factory=list)
    _counter: itertools.count[int] = field(default_factory=itertools.count)

    def push(self, item: T, *, now_s: float) -> None:
        imp = self.impairment
        if imp.drop and self.rng.random() < imp.drop:
            return
        copies = 2 if imp.duplicate and self.rng.random() < imp.duplicate else 1
        for _ in range(copies):
            due = now_s + imp.latency_s
            if imp.reorder and self.rng.random() < imp.reorder:
                due += REORDER_HOLD_S + imp.latency_s
            heapq.heappush(self._heap, (due, next(self._counter), item))

    def pop_due(self, *, now_s: float) -> list[T]:
        out: list[T] = []
        while self._heap and self._heap[0][0] <= now_s:
            out.append(heapq.heappop(self._heap)[2])
        return out

    def __len__(self) -> int:
        return len(self._heap)
