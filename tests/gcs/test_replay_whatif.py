"""What-if: a recorded drill's alerts, replayed into a fresh ground control, make the same
incidents in the same order (issue 9's replay promise, with the real recorder and replay)."""

from __future__ import annotations

import asyncio
import threading
from pathlib import Path
from typing import Any

import numpy as np

from logs import ZenohOptions, open_session, record, replay
from planners import Georef, Grid
from tests.gcs._gcscore_harness import SITE, running_gcs
from tests.gcs._gcscore_rover import FakeRover

GEO = Georef(origin_lat_deg=-35.36, origin_lon_deg=149.16, cell_size_m=4.0)
# Three separate fires, one reported by several neighbouring nodes, one cell reported twice.
ALERTS = [(20, 2), (21, 2), (5, 8), (20, 3), (5, 8), (28, 9), (6, 8)]


def _summary(h: Any) -> list[tuple[str, list[list[int]]]]:
    return [(i["id"], sorted(i["cells"])) for i in h.incidents[-1]["incidents"]]


def test_replayed_alerts_make_the_same_incidents_in_the_same_order(tmp_path: Path) -> None:
    grid = Grid.from_occupancy(np.zeros((10, 30), dtype=bool), georef=GEO)
    mcap = tmp_path / "drill.mcap"

    async def live() -> list[tuple[str, list[list[int]]]]:
        rover = FakeRover(sysid=1, grid=grid, cell=(0, 0), speedup=5.0)
        async with running_gcs({"fake:1": rover}, grid) as h:
            endpoint = h.gcs.config.zenoh.listen[0]
            stop, ready = threading.Event(), threading.Event()
            recorder = threading.Thread(
                target=record,
                args=(ZenohOptions(site=SITE, connect=(endpoint,)), mcap),
                kwargs={"stop": stop, "on_ready": ready.set},
            )
            recorder.start()
            try:
                assert await asyncio.to_thread(ready.wait, 10)
                await asyncio.sleep(0.5)  # the recorder's subscription has reached the peers
                for x, y in ALERTS:
                    h.alert(x, y)
                    await asyncio.sleep(0.05)
                await h.until(lambda: h.incidents and len(h.incidents[-1]["incidents"]) == 3)
                await asyncio.sleep(0.3)
            finally:
                stop.set()
                await asyncio.to_thread(recorder.join, 20)
            return _summary(h)

    async def replayed() -> list[tuple[str, list[list[int]]]]:
        rover = FakeRover(sysid=1, grid=grid, cell=(0, 0), speedup=5.0)
        async with running_gcs({"fake:1": rover}, grid) as h:
            endpoint = h.gcs.config.zenoh.listen[0]

            def play() -> int:
                with open_session(ZenohOptions(site=SITE, connect=(endpoint,))) as s:
                    report = replay(mcap, s.put, rate=4.0, topics=["*/wsan/alerts/*/*"])
                return int(report.published)

            assert await asyncio.to_thread(play) == len(ALERTS)
            await h.until(lambda: h.incidents and len(h.incidents[-1]["incidents"]) == 3)
            await asyncio.sleep(0.3)
            return _summary(h)

    first = asyncio.run(live())
    again = asyncio.run(replayed())
    # Incidents in the order their first alerts came: the fire at 20,2 first, merged cells and
    # duplicates folded in.
    assert first == [
        ("F1", [[20, 2], [20, 3], [21, 2]]),
        ("F2", [[5, 8], [6, 8]]),
        ("F3", [[28, 9]]),
    ]
    assert again == first
