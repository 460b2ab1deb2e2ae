"""The simulation clock every process of a drill shares.

Sim time runs ``speedup`` times faster than the wall clock from an agreed epoch (UTC
nanoseconds), so processes on different machines that were given the same ``epoch_ns`` and
``speedup`` agree on the drill's time without talking to each other. Timeouts and retries never
use this clock: they use the event loop's monotonic clock.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field


@dataclass(frozen=True, slots=True, kw_only=True)
class SimClock:
    """Drill time in seconds: ``(now_ns - epoch_ns) * speedup / 1e9``.

    >>> clock = SimClock(epoch_ns=0, speedup=10.0)
    >>> clock.sim_s(now_ns=2_000_000_000)
    20.0
    >>> clock.wall_ns(20.0)
    2000000000
    """

    epoch_ns: int = field(default_factory=time.time_ns)
    speedup: float = 1.0

    def __post_init__(self) -> None:
        if not self.speedup > 0:
            raise ValueError(f"speed-up {self.speedup} must be positive")

    def sim_s(self, now_ns: int | None = None) -> float:
        now = time.time_ns() if now_ns is None else now_ns
        return (now - self.epoch_ns) * self.speedup / 1e9

    def wall_ns(self, sim_s: float) -> int:
        """The wall-clock instant (UTC ns) at which drill time reaches ``sim_s``."""
        return self.epoch_ns + round(sim_s * 1e9 / self.speedup)

    def wall_delay_s(self, sim_seconds: float) -> float:
        """How long to sleep in wall time for ``sim_seconds`` of drill time."""
        return sim_seconds / self.speedup
