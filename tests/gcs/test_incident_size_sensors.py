"""The size estimate against the simulator's own sensor network and fire: what the nodes of
``sitl_bridge`` actually raise around a fire, and how close ``burning_cells`` of that alert area
comes to the cells that really burn. Ground control knows nothing of the simulator: its
default reach (``ALERT_REACH_CELLS``) is the figure these tests check.

The alert area is what ground control's incident holds: every cell whose node alerted since
the fire started (alerts latch, and ground control keeps a cell once reported).
"""

from __future__ import annotations

import numpy as np
import pytest

from gcs._incidents import ALERT_REACH_CELLS, alert_reach, burning_cells
from planners import Grid
from sitl_bridge import BURNING, BURNT, Fire, FireParams, SensorNetwork, Terrain, Wind
from tests.gcs._sensor_alerts import SENSE_S, alert_area, block

Cell = tuple[int, int]


SHAPES = {
    "one cell": [(30, 30)],
    "two cells": [(30, 30), (31, 30)],
    "3 x 3": block(29, 29, 3, 3),
    "5 x 5": block(28, 28, 5, 5),
    "10 x 10": block(25, 25, 10, 10),
    "line of 10": [(x, 30) for x in range(25, 35)],
    "L of 16": [(x, 30) for x in range(25, 33)] + [(25, y) for y in range(22, 30)],
    "disc of 113": [
        (x, y) for x in range(20, 41) for y in range(20, 41) if (x - 30) ** 2 + (y - 30) ** 2 <= 36
    ],
}


@pytest.mark.parametrize("name", SHAPES)
def test_a_static_fire_is_sized_at_its_burning_cells(name: str) -> None:
    burning = SHAPES[name]
    area = alert_area(burning)
    estimate = burning_cells(area)
    # The alert area is several times the fire; the estimate is the fire, within a tenth or
    # 3 cells (the L: its inner corner, narrower than the reach, counts as burning).
    assert len(area) >= 1.7 * len(burning)
    assert abs(estimate - len(burning)) <= max(3, 0.1 * len(burning)), (len(area), estimate)


def test_one_burning_cell_raises_the_disc_of_its_reach() -> None:
    """The shape the erosion assumes is the shape the sensors produce: a Euclidean disc of 21
    cells (not the 5 x 5 square, not the 29 within the heat radius)."""
    area = alert_area([(30, 30)])
    assert area == {(30 + dx, 30 + dy) for dx, dy in alert_reach(ALERT_REACH_CELLS)}
    assert burning_cells(area) == 1


def test_the_first_look_at_a_fire_is_never_zero() -> None:
    """Alerts arrive over time: the first sensing of a 5 x 5 fire, and any part of its alert
    area as it comes in, is at least one cell and never more than the alerts."""
    burning = SHAPES["5 x 5"]
    first = alert_area(burning, senses=1)
    full = alert_area(burning)
    rng = np.random.default_rng(3)
    order = sorted(full)
    rng.shuffle(order)
    last = 0
    for n in (1, 2, 5, 20, 40, len(order)):
        seen = order[:n]
        size = burning_cells(seen)
        assert 1 <= size <= n
        assert size >= last  # more alerts never make the fire smaller
        last = size
    assert 1 <= burning_cells(first) <= len(first)


def spreading(
    seed: int, wind_m_s: float, *, failed: float, steps: int
) -> list[tuple[int, int, int]]:
    """A fire spreading from one cell (the drill's 3-minute step and burn time) under the
    simulator's nodes, some failed: (true burnt cells, alert area, estimate) after each step."""
    n = 90
    terrain = Terrain.from_grid(Grid.from_ascii("\n".join(["." * n] * n)))
    fire = Fire(terrain, rng=np.random.default_rng(seed),
                params=FireParams(step_s=180.0, burn_time_s=180.0),
                wind=Wind(speed_m_s=wind_m_s, from_deg=45.0))  # fmt: skip
    net = SensorNetwork(width=n, height=n, cell_size_m=10.0, rng=np.random.default_rng(seed))
    if failed:
        dead = np.random.default_rng(seed + 7).random(n * n) < failed
        net.fail_index(np.flatnonzero(dead))
    fire.ignite([(n // 2, n // 2)])
    area: set[Cell] = set()
    out = []
    now_s = 0.0
    for _ in range(steps):
        for _ in range(int(180.0 / SENSE_S)):
            now_s += SENSE_S
            net.sense(burning=fire.burning_flat(), now_s=now_s, dt_s=SENSE_S)
            area |= {net.cell_of(int(i)) for i in np.flatnonzero(net.alerting & net.alive)}
        truth = int(((fire.state == BURNING) | (fire.state == BURNT)).sum())
        out.append((truth, len(area), burning_cells(area)))
        fire.step()
    return out


@pytest.mark.parametrize("failed", [0.0, 0.05])
@pytest.mark.parametrize(("seed", "wind_m_s"), [(1, 0.0), (2, 3.0), (3, 6.0)])
def test_a_spreading_fire_is_sized_close_to_what_burnt(
    seed: int, wind_m_s: float, failed: float
) -> None:
    """As the drill's fire spreads (for 21 minutes), the estimate stays within a few cells
    and a fifth of what has burnt, where the alert area was 1.7 to 21 times it; with one node
    in twenty failed (holes in the alert area) as well."""
    for truth, area, estimate in spreading(seed, wind_m_s, failed=failed, steps=7):
        assert area >= 1.7 * truth
        assert abs(estimate - truth) <= 3 + 0.2 * truth, (truth, area, estimate)
