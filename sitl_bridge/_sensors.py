"""The wireless sensor and actor network (thesis ch. 4-5), every node simulated in bulk.

Deployment (thesis ch. 4.3): one node at every cell centre, ``n^2`` nodes for ``n x n`` cells,
sensing radius ``r`` with ``2r = D`` the cell side. Each node is a row in flat numpy arrays
(index ``y * width + x``), so a 1000 x 1000 forest is a million rows, not a million processes.

Temperature. A node reads ambient plus the heat of every burning cell within
``heat_radius_cells``, plus Gaussian noise::

    T = ambient_c + sum_burning fire_rise_c / (1 + (d / r)^2) + N(0, noise_c)

with d the distance between cell centres and r = D/2 the sensing radius (the noise is read
from a seeded table of deviates at a random offset each step, see ``__init__``): the node at a
burning cell reads ``ambient + fire_rise_c``, its side neighbours a fifth of the rise. This is
a modelling choice (an inverse-square fall-off of radiant heat, softened inside the sensing
radius), not a measured curve; the parameters are in :class:`SensorParams`.

Alert rules, both configurable and both taken from heat-detector standards:

- fixed threshold 57 C: the lower bound of the "ordinary" temperature rating of fixed heat
  detectors (135 F; NFPA 72, National Fire Alarm and Signaling Code, temperature
  classification table of heat-sensing detectors);
- rate of rise 8.3 C per minute: the 15 F/min at which rate-of-rise heat detectors operate
  (UL 521, Heat Detectors for Fire Protective Signaling Systems; NFPA 72). The node estimates
  the rise as ``(T - T_ema) / tau`` with an exponential moving average of time constant
  ``rise_tau_s``, which for a steady ramp converges to the ramp's slope and keeps the noise
  (0.5 C) far below the trigger.

An alert latches until the node cools below ``threshold_c - hysteresis_c`` with no rise; a
latched alert is sent, and repeated, until ground control acknowledges it by listing the cell
in an incident (``cells`` or ``reported_by``). The repeats back off: ``repeat_s`` after the
first send, then twice the last wait, up to ``repeat_max_s`` (sim time; three times
``repeat_s`` unless set). So a node whose
ground control is down or slow still gets its alert through as soon as ground control listens
again (within ``repeat_max_s``), while the traffic of a front of unacknowledged nodes falls
off instead of staying at one alert per burning cell every ``repeat_s`` (issue 12: that flood
is what swamped ground control at forest scale). A node that ground control stops listing
while it still alerts (a pumped fire being checked) sends at once and starts over at
``repeat_s``.

Relays. ``cluster_head`` (thesis ch. 4): four quadrants about the domain centre (Algorithm 1;
a cell on an axis counts as positive), each with its cluster head at the quadrant's outer
corner cell; the alert carries the beacon packet (x, y, CHNO; Fig. 4.5.1) and the cluster
head's (x, y, QNO, AA; Fig. 4.5.2). ``corner`` (thesis ch. 5): the four corner nodes, each node
sending to the nearest. ``direct``: no relay. A failed relay hands its members to the nearest
live one; with none left their alerts cannot leave the forest and are counted, not sent.

Energy (the thesis's further work, ch. 11.1): each transmission costs the first-order radio
model of Heinzelman, Chandrakasan and Balakrishnan (2000, "Energy-efficient communication
protocol for wireless microsensor networks", HICSS): ``E_tx = E_elec k + eps_amp k d^2`` and
``E_rx = E_elec k`` for k bits over d metres, with E_elec = 50 nJ/bit and eps_amp =
100 pJ/bit/m^2. A node pays the hop to its relay; the relay pays receiving it and the uplink to
ground control (``uplink_m``). A node with an empty battery fails, as does one hit by the
random failure rate or failed by the drill; failed nodes drop their liveliness token.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

Relay = Literal["cluster_head", "corner", "direct"]
RELAYS: tuple[Relay, ...] = ("cluster_head", "corner", "direct")

RULE_NONE, RULE_THRESHOLD, RULE_RISE = np.uint8(0), np.uint8(1), np.uint8(2)
_RULE_NAMES = {int(RULE_THRESHOLD): "threshold", int(RULE_RISE): "rate_of_rise"}

# Heinzelman et al. (2000), section 3: the first-order radio model's constants.
E_ELEC_J_PER_BIT = 50e-9
EPS_AMP_J_PER_BIT_M2 = 100e-12


@dataclass(frozen=True, slots=True, kw_only=True)
class SensorParams:
    """Every number of the sensor network (sources in the module notes)."""

    ambient_c: float = 25.0
    noise_c: float = 0.5
    fire_rise_c: float = 300.0
    heat_radius_cells: int = 3
    threshold_c: float = 57.0
    rise_c_per_min: float = 8.3
    rise_tau_s: float = 60.0
    hysteresis_c: float = 5.0
    repeat_s: float = 10.0
    # The longest wait between repeats (sim s); None: three times repeat_s.
    repeat_max_s: float | None = None
    relay: Relay = "cluster_head"
    actor_address: int = 1
    battery_j: float = 2.0
    relay_battery_j: float = 200.0
    uplink_m: float = 100.0
    failure_rate_per_h: float = 0.0
    # Above this many nodes, liveliness tokens are held per relay, not per node.
    max_node_tokens: int = 10_000

    def __post_init__(self) -> None:
        if self.relay not in RELAYS:
            raise ValueError(f"relay {self.relay!r} is not one of {', '.join(RELAYS)}")
        for name in ("rise_tau_s", "repeat_s", "battery_j", "relay_battery_j"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive")
        if self.repeat_max_s is not None and not self.repeat_max_s >= self.repeat_s:
            raise ValueError("repeat_max_s must be at least repeat_s")
        if self.heat_radius_cells < 0 or self.noise_c < 0 or self.failure_rate_per_h < 0:
            raise ValueError("heat radius, noise and failure rate must not be negative")

    @property
    def longest_wait_s(self) -> float:
        return 3.0 * self.repeat_s if self.repeat_max_s is None else self.repeat_max_s


@dataclass(frozen=True, slots=True, kw_only=True)
class RelayNode:
    """A cluster head (numbered by its quadrant) or a corner node."""

    number: int
    cell: tuple[int, int]


def _relays(width: int, height: int, relay: Relay) -> tuple[RelayNode, ...]:
    if relay == "direct":
        return ()
    # Quadrants 1-4 (Algorithm 1): NE, NW, SW, SE; their outer corners.
    corners = ((width - 1, height - 1), (0, height - 1), (0, 0), (width - 1, 0))
    return tuple(RelayNode(number=q, cell=c) for q, c in enumerate(corners, start=1))


class SensorNetwork:
    """Every node of the forest as numpy rows; stepped by :meth:`sense`.

    Examples
    --------
    >>> net = SensorNetwork(width=4, height=4, cell_size_m=10.0, rng=np.random.default_rng(0))
    >>> net.sense(burning=np.array([5]), now_s=10.0, dt_s=10.0)
    >>> 5 in net.due(now_s=10.0), net.alert(5, stamp_ns=0)["rule"]
    (True, 'threshold')
    >>> net.relay_fields(5)
    {'via': 'cluster_head', 'cluster_head': 3, 'quadrant': 3, 'actor': 1}
    """

    def __init__(
        self,
        *,
        width: int,
        height: int,
        cell_size_m: float,
        rng: np.random.Generator,
        params: SensorParams | None = None,
    ) -> None:
        self.params = p = params or SensorParams()
        self.width, self.height, self.cell_size_m = width, height, cell_size_m
        self.rng = rng
        n = width * height
        self.alive = np.ones(n, dtype=np.bool_)
        self.battery_j = np.full(n, p.battery_j, dtype=np.float64)
        self.temperature_c = np.full(n, p.ambient_c, dtype=np.float32)
        self.ema_c = np.full(n, p.ambient_c, dtype=np.float32)
        self.rise_c_per_min = np.zeros(n, dtype=np.float32)
        self.alerting = np.zeros(n, dtype=np.bool_)
        self.acked = np.zeros(n, dtype=np.bool_)
        self.rule = np.zeros(n, dtype=np.uint8)
        self.seq = np.zeros(n, dtype=np.int64)
        self.next_send_s = np.full(n, np.inf, dtype=np.float64)
        # How long the node waits after its next send (sim s): the repeats' back-off.
        self.wait_s = np.full(n, p.repeat_s, dtype=np.float64)
        self.sensed_s = 0.0
        self.undeliverable = 0
        self.sent = 0
        self.relays = _relays(width, height, p.relay)
        self._relay_idx = np.array([c[1] * width + c[0] for c in (r.cell for r in self.relays)])
        for i in self._relay_idx:
            self.battery_j[i] = p.relay_battery_j
        xs, ys = np.meshgrid(np.arange(width), np.arange(height))
        self._x, self._y = xs.ravel(), ys.ravel()
        # Thesis ch. 4 Algorithm 1 on quadrant-centred coordinates; zero counts as positive.
        xc, yc = self._x + 0.5 - width / 2, self._y + 0.5 - height / 2
        self.quadrant = np.where(yc >= 0, np.where(xc >= 0, 1, 2), np.where(xc < 0, 3, 4))
        self._kernel = self._heat_kernel()
        # Noise: a million fresh Gaussian draws were half the cost of a 1000 x 1000 step, so
        # each step reads the nodes' noise from a seeded table of deviates (twice the node
        # count, at least 2^16) at a random offset: every reading is N(0, noise_c), nodes are
        # independent of each other, and steps are shifted draws of the same table.
        table = max(2 * n, 1 << 16)
        self._noise = rng.standard_normal(table, dtype=np.float32) * np.float32(p.noise_c)

    # -- geometry --------------------------------------------------------------------------

    @property
    def size(self) -> int:
        return self.width * self.height

    def cell_of(self, i: int) -> tuple[int, int]:
        return (int(i % self.width), int(i // self.width))

    def index_of(self, cells: npt.NDArray[np.intp]) -> npt.NDArray[np.intp]:
        out: npt.NDArray[np.intp] = cells[:, 1] * self.width + cells[:, 0]
        return out

    def _heat_kernel(self) -> list[tuple[int, int, float]]:
        p, r = self.params, self.params.heat_radius_cells
        out = []
        for dy in range(-r, r + 1):
            for dx in range(-r, r + 1):
                d = math.hypot(dx, dy)
                if d <= r:
                    out.append((dx, dy, p.fire_rise_c / (1.0 + (d / 0.5) ** 2)))
        return out

    def _relay_for(self, i: int) -> RelayNode | None:
        """The relay node ``i`` sends through: its own, else the nearest live one."""
        if not self.relays:
            return None
        live = [r for r, j in zip(self.relays, self._relay_idx, strict=True) if self.alive[j]]
        if self.params.relay == "cluster_head":
            own = self.relays[int(self.quadrant[i]) - 1]
            if own in live:
                return own
        x, y = self.cell_of(i)
        if not live:
            return None
        return min(live, key=lambda r: (r.cell[0] - x) ** 2 + (r.cell[1] - y) ** 2)

    def relay_fields(self, i: int) -> dict[str, Any] | None:
        """The alert's ``relay`` object for node ``i``, None when no relay is alive."""
        if self.params.relay == "direct":
            return {"via": "direct"}
        relay = self._relay_for(i)
        if relay is None:
            return None
        if self.params.relay == "corner":
            return {"via": "corner", "corner": list(relay.cell)}
        return {
            "via": "cluster_head",
            "cluster_head": relay.number,
            "quadrant": int(self.quadrant[i]),
            "actor": self.params.actor_address,
        }

    # -- sensing ---------------------------------------------------------------------------

    def heat_c(self, burning: npt.NDArray[np.intp]) -> npt.NDArray[np.float64]:
        """The heat every node feels from the burning cells (flat indices), no noise."""
        if not burning.size:
            return np.zeros(self.size, dtype=np.float64)
        bx, by = burning % self.width, burning // self.width
        targets, weights = [], []
        for dx, dy, rise in self._kernel:
            tx, ty = bx + dx, by + dy
            ok = (tx >= 0) & (tx < self.width) & (ty >= 0) & (ty < self.height)
            targets.append((ty * self.width + tx)[ok])
            weights.append(np.full(int(ok.sum()), rise))
        heat = np.bincount(
            np.concatenate(targets), weights=np.concatenate(weights), minlength=self.size
        )
        return heat.astype(np.float64, copy=False)

    def sense(self, *, burning: npt.NDArray[np.intp], now_s: float, dt_s: float) -> None:
        """Every live node reads its temperature and applies the two alert rules."""
        p = self.params
        start = int(self.rng.integers(0, self._noise.size - self.size + 1))
        temp = self._noise[start : start + self.size] + np.float32(p.ambient_c)
        np.add(temp, self.heat_c(burning), out=temp, casting="unsafe")
        self.temperature_c = temp
        alpha = np.float32(min(1.0, dt_s / p.rise_tau_s))
        self.ema_c += (temp - self.ema_c) * alpha
        self.rise_c_per_min = (temp - self.ema_c) * np.float32(60.0 / p.rise_tau_s)
        hot = temp >= p.threshold_c
        rising = self.rise_c_per_min >= p.rise_c_per_min
        fresh = self.alive & ~self.alerting & (hot | rising)
        if fresh.any():
            self.alerting[fresh] = True
            self.rule[fresh] = np.where(hot[fresh], RULE_THRESHOLD, RULE_RISE)
            self.next_send_s[fresh] = now_s
            self.wait_s[fresh] = p.repeat_s
        cool = self.alerting & ~rising & (temp < p.threshold_c - p.hysteresis_c)
        if cool.any():
            self.alerting[cool] = False
            self.rule[cool] = RULE_NONE
            self.next_send_s[cool] = np.inf
        if p.failure_rate_per_h > 0:
            chance = 1.0 - math.exp(-p.failure_rate_per_h * dt_s / 3600.0)
            self.fail_index(np.flatnonzero(self.alive & (self.rng.random(self.size) < chance)))
        self.sensed_s = now_s

    # -- alerts ----------------------------------------------------------------------------

    def due(self, *, now_s: float) -> npt.NDArray[np.intp]:
        """Nodes whose alert is to be sent (or repeated) now, in cell order."""
        out: npt.NDArray[np.intp] = np.flatnonzero(
            self.alive & self.alerting & ~self.acked & (self.next_send_s <= now_s + 1e-9)
        )
        return out

    def alert(self, i: int, *, stamp_ns: int) -> dict[str, Any] | None:
        """The ``fireline.wsan.Alert`` payload of node ``i``, None when no relay can carry it."""
        relay = self.relay_fields(i)
        if relay is None:
            return None
        x, y = self.cell_of(i)
        return {
            "version": 1,
            "x": x,
            "y": y,
            "seq": int(self.seq[i]),
            "stamp_ns": stamp_ns,
            "sim_s": self.sensed_s,
            "temperature_c": round(float(self.temperature_c[i]), 2),
            "threshold_c": self.params.threshold_c,
            "rise_c_per_min": round(float(self.rise_c_per_min[i]), 2),
            "rule": _RULE_NAMES[int(self.rule[i])],
            "relay": relay,
        }

    def mark_sent(self, i: int, *, now_s: float, payload_bytes: int) -> None:
        """Account for one transmission of node ``i``'s alert: battery, sequence, next repeat."""
        self.seq[i] += 1
        self.sent += 1
        self._back_off(i, now_s)
        self.transmit(i, payload_bytes=payload_bytes)

    def mark_undeliverable(self, i: int, *, now_s: float) -> None:
        self.undeliverable += 1
        self._back_off(i, now_s)

    def _back_off(self, i: int, now_s: float) -> None:
        wait = float(self.wait_s[i])
        self.next_send_s[i] = now_s + wait
        self.wait_s[i] = min(2.0 * wait, self.params.longest_wait_s)

    def transmit(self, i: int, *, payload_bytes: int) -> None:
        """Drain the batteries one packet costs (node hop, then the relay's receive and uplink)."""
        bits = 8 * payload_bytes
        relay = self._relay_for(i)
        x, y = self.cell_of(i)
        if relay is None:
            hop_m = self.params.uplink_m
        else:
            hop_m = math.hypot(relay.cell[0] - x, relay.cell[1] - y) * self.cell_size_m
        self._drain(i, bits * (E_ELEC_J_PER_BIT + EPS_AMP_J_PER_BIT_M2 * hop_m**2))
        if relay is not None:
            j = relay.cell[1] * self.width + relay.cell[0]
            up = bits * (2 * E_ELEC_J_PER_BIT + EPS_AMP_J_PER_BIT_M2 * self.params.uplink_m**2)
            self._drain(j, up)

    def _drain(self, i: int, joules: float) -> None:
        self.battery_j[i] -= joules
        if self.battery_j[i] <= 0.0:
            self.battery_j[i] = 0.0
            self.alive[i] = False

    def acknowledge(self, cells: npt.NDArray[np.intp]) -> int:
        """Ground control's whole incident list names these cells (``(n, 2)`` x, y): their
        nodes stop repeating, and any other node's alert is unacknowledged again (an incident
        that was dropped while its cell still burns is reported anew). Returns how many
        alerting nodes are acknowledged now that were not before.

        A node no longer listed while it still alerts sends at its next chance (its fire was
        pumped and ground control is checking it: it must hear at once that it still burns)
        and backs off from ``repeat_s`` again."""
        before = self.alerting & self.acked
        self.acked[:] = False
        if cells.size:
            ok = (cells[:, 0] >= 0) & (cells[:, 0] < self.width)
            ok &= (cells[:, 1] >= 0) & (cells[:, 1] < self.height)
            self.acked[self.index_of(cells[ok])] = True
        dropped = np.flatnonzero(before & ~self.acked)
        if dropped.size:
            self.next_send_s[dropped] = -np.inf
            self.wait_s[dropped] = self.params.repeat_s
        return int((self.alerting & self.acked & ~before).sum())

    # -- failures and presence -------------------------------------------------------------

    def fail_index(self, idx: npt.NDArray[np.intp]) -> None:
        self.alive[idx] = False

    def token_cells(self) -> set[tuple[int, int]]:
        """The cells whose liveliness token should exist now: every live node on a small
        forest, only the live relays on a large one (``max_node_tokens``)."""
        if self.size <= self.params.max_node_tokens:
            return {self.cell_of(int(i)) for i in np.flatnonzero(self.alive)}
        return {r.cell for r, j in zip(self.relays, self._relay_idx, strict=True) if self.alive[j]}

    def alive_count(self) -> int:
        return int(self.alive.sum())
