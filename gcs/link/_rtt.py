"""The link's measured round trip, and the retransmission timeout derived from it.

The estimator is TCP's (RFC 6298, "Computing TCP's Retransmission Timer", Paxson et al. 2011):
``SRTT``/``RTTVAR`` smoothed with ``alpha = 1/8``, ``beta = 1/4`` and ``RTO = SRTT + K *
RTTVAR`` with ``K = 4``. Samples follow Karn's rule: an exchange whose request was sent more
than once gives no sample, since the reply cannot be matched to one of the copies. Two
departures from the RFC, for a radio link rather than a congested network: the RTO is clamped
to ``[min_rto_s, max_rto_s]`` with a much lower floor than TCP's 1 s (a MAVLink vehicle answers
a mission request in milliseconds), and a timeout does not double the RTO, because on these
links a loss is noise, not congestion.
"""

from __future__ import annotations

from dataclasses import dataclass

ALPHA = 1 / 8
BETA = 1 / 4
K = 4.0
# The mission protocol's recommended default timeout (mavlink.io, "Mission Protocol: Timeouts
# and Retries"), used until the first sample is measured.
INITIAL_RTO_S = 1.5


@dataclass(frozen=True, slots=True, kw_only=True)
class RttStats:
    """What the estimator has measured so far (``None`` before the first sample)."""

    srtt_s: float | None
    rttvar_s: float | None
    rto_s: float
    samples: int


class RttEstimator:
    """Smoothed round-trip time of one link (RFC 6298 section 2).

    >>> rtt = RttEstimator(min_rto_s=0.05)
    >>> rtt.rto_s
    1.5
    >>> rtt.sample(0.010)
    >>> round(rtt.srtt_s, 3), round(rtt.rto_s, 3)
    (0.01, 0.05)
    """

    def __init__(
        self,
        *,
        initial_rto_s: float = INITIAL_RTO_S,
        min_rto_s: float = 0.05,
        max_rto_s: float = 3.0,
    ) -> None:
        if not 0 < min_rto_s <= max_rto_s:
            raise ValueError(f"need 0 < min_rto_s <= max_rto_s, got {min_rto_s}, {max_rto_s}")
        self._min_rto_s, self._max_rto_s = min_rto_s, max_rto_s
        self.srtt_s: float | None = None
        self.rttvar_s: float | None = None
        self.samples = 0
        # Kept up to date by sample(): an upload asks for it once per item.
        self._rto_s = initial_rto_s

    def sample(self, rtt_s: float) -> None:
        """Fold one measured round trip (seconds) into the estimate."""
        if rtt_s < 0:
            return
        if self.srtt_s is None or self.rttvar_s is None:
            self.srtt_s, self.rttvar_s = rtt_s, rtt_s / 2
        else:
            self.rttvar_s = (1 - BETA) * self.rttvar_s + BETA * abs(self.srtt_s - rtt_s)
            self.srtt_s = (1 - ALPHA) * self.srtt_s + ALPHA * rtt_s
        self.samples += 1
        rto = self.srtt_s + K * self.rttvar_s
        self._rto_s = min(max(rto, self._min_rto_s), self._max_rto_s)

    @property
    def rto_s(self) -> float:
        """The retransmission timeout to use for the next request."""
        return self._rto_s

    def stats(self) -> RttStats:
        return RttStats(
            srtt_s=self.srtt_s, rttvar_s=self.rttvar_s, rto_s=self.rto_s, samples=self.samples
        )
