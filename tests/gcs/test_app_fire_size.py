"""Ground control sends vehicles by a fire's burning area, not its alert area: a one-cell fire
raises 21 nodes (the simulator's own sensors, read here), and with two idle vehicles it gets
ONE; a large fire still gets both. Real ground control, real Zenoh alerts, in-test rovers."""

from __future__ import annotations

import asyncio
from typing import Any

import numpy as np
import pytest

from gcs._app import GcsConfig, GroundControl
from gcs._incidents import Incident
from planners import Georef, Grid
from sitl_bridge import SensorNetwork
from tests.gcs._gcscore_harness import fire_missions, running_gcs
from tests.gcs._gcscore_rover import FakeRover

GEO = Georef(origin_lat_deg=-35.36, origin_lon_deg=149.16, cell_size_m=4.0)
W, H = 44, 19
GRID = Grid.from_ascii("\n".join(["." * W] * H), georef=GEO)


def alerted(burning: list[tuple[int, int]]) -> list[tuple[int, int]]:
    """The cells whose nodes the simulator's sensor network raises around ``burning`` (a
    minute of sensing, every 10 s as the simulator does)."""
    net = SensorNetwork(width=W, height=H, cell_size_m=4.0, rng=np.random.default_rng(0))
    flat = np.array([y * W + x for x, y in burning], dtype=np.intp)
    cells: set[tuple[int, int]] = set()
    for k in range(1, 7):
        net.sense(burning=flat, now_s=10.0 * k, dt_s=10.0)
        cells |= {net.cell_of(int(i)) for i in np.flatnonzero(net.alerting)}
    return sorted(cells)


ONE = alerted([(22, 9)])
LARGE = alerted([(x, y) for x in range(18, 26) for y in range(5, 13)])  # 8 x 8 burning


def two_rovers() -> dict[str, FakeRover]:
    return {
        "fake:1": FakeRover(sysid=1, grid=GRID, cell=(8, 9), speedup=20.0),
        "fake:2": FakeRover(sysid=2, grid=GRID, cell=(W - 8, 9), speedup=20.0),
    }


def test_a_one_cell_fire_gets_one_vehicle_of_two_idle() -> None:
    assert len(ONE) == 21  # over the 20 cells a vehicle takes: the old count sent both

    async def scenario() -> None:
        rovers = two_rovers()
        # Ground control's defaults (--join-cells 1, as `fireline gcs` and the outcome lab).
        async with running_gcs(rovers, GRID, extinguish_s=1.0, cells_per_vehicle=20) as h:
            await h.file_fire(ONE)
            sent = await h.until(lambda: (i := h.incident("F1")) and i["vehicles"] and i)
            assert len(sent["vehicles"]) == 1
            out = await h.until(lambda: (i := h.incident("F1")) and i["state"] == "out" and i, 30)
            assert len(out["fought_by"]) == 1
            # The other rover never had a mission to it, at any time.
            assert sorted(len(fire_missions(r)) for r in rovers.values())[0] == 0
            assert all(len(i["vehicles"]) <= 1 for p in h.incidents for i in p["incidents"])

    asyncio.run(scenario())


def test_a_large_fire_still_gets_both() -> None:
    async def scenario() -> None:
        rovers = two_rovers()
        # --join-cells 3, as `fireline drill` starts it.
        async with running_gcs(rovers, GRID, extinguish_s=1.0, cells_per_vehicle=20,
                               join_cells=3) as h:  # fmt: skip
            await h.file_fire(LARGE)
            both = await h.until(lambda: (i := h.incident("F1")) and len(i["vehicles"]) == 2 and i)
            assert sorted(both["vehicles"]) == [1, 2]

    asyncio.run(scenario())


def test_wanted_counts_the_burning_area() -> None:
    def wanted(cells: list[tuple[int, int]], **config: Any) -> int:
        gcs = GroundControl(GcsConfig(grid=GRID, connections=("fake:1",), cells_per_vehicle=20,
                                      **config), session=None)  # fmt: skip
        return gcs.wanted(Incident(id="F9", cells=tuple(cells), reported_by=tuple(cells),
                                   first_seen_ns=1, first_seen_sim_s=0.0))  # fmt: skip

    # The 8 x 8 fire's alert area is over 130 cells (7 vehicles by the old count); it burns 64.
    assert len(LARGE) > 130
    assert wanted(ONE) == 1 and wanted(LARGE) == 4
    # The same whatever the join radius (which alerts are one fire is another question).
    assert wanted(ONE, join_cells=3) == 1 and wanted(LARGE, join_cells=3) == 4
    # A reach of 0 (sensors that alert only at a burning cell) counts every alerting cell.
    assert wanted(ONE, alert_reach_cells=0.0) == 2
    assert wanted(LARGE, alert_reach_cells=0.0) == 7
    for bad in (-1.0, float("nan"), "2"):
        with pytest.raises(ValueError, match="alert_reach_cells"):
            GcsConfig(grid=GRID, connections=("fake:1",), alert_reach_cells=bad)
