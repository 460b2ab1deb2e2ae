"""What the simulator's own sensor network raises around a fire: the alert area ground control
receives (alerts latch, and ground control keeps a cell once reported)."""

from __future__ import annotations

import numpy as np

from sitl_bridge import SensorNetwork

Cell = tuple[int, int]
SIZE = 60
SENSE_S = 10.0  # the simulator's nodes sense every repeat period (10 s), fire step or not


def alert_area(
    burning: list[Cell], *, seed: int = 0, senses: int = 12, size: int = SIZE
) -> set[Cell]:
    """Every cell that alerted while ``burning`` burnt for ``senses`` sensing periods on a
    ``size`` x ``size`` forest of 10 m cells."""
    net = SensorNetwork(width=size, height=size, cell_size_m=10.0, rng=np.random.default_rng(seed))
    flat = np.array([y * size + x for x, y in burning], dtype=np.intp)
    area: set[Cell] = set()
    for k in range(1, senses + 1):
        net.sense(burning=flat, now_s=k * SENSE_S, dt_s=SENSE_S)
        area |= {net.cell_of(int(i)) for i in np.flatnonzero(net.alerting)}
    return area


def block(x0: int, y0: int, w: int, h: int) -> list[Cell]:
    return [(x, y) for x in range(x0, x0 + w) for y in range(y0, y0 + h)]
