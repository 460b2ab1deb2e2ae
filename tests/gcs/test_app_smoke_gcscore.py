from __future__ import annotations

import asyncio

from planners import Georef, Grid
from tests.gcs._gcscore_harness import running_gcs
from tests.gcs._gcscore_rover import FakeRover

GEO = Georef(origin_lat_deg=-35.36, origin_lon_deg=149.16, cell_size_m=5.0)


def test_alert_becomes_mission_and_fire_goes_out() -> None:
    grid = Grid.from_ascii("\n".join(["." * 20] * 10), georef=GEO)

    async def scenario() -> None:
        rover = FakeRover(sysid=1, grid=grid, cell=(1, 1), speedup=40.0)
        async with running_gcs({"fake:1": rover}, grid, extinguish_s=2.0) as h:
            h.alert(15, 5)
            await h.until(lambda: h.incident("F1") and h.incident("F1")["state"] == "out", 15)
            assert "pump on" in rover.commands
            assert "pump off" in rover.commands
            await h.until(lambda: "rtl" in rover.commands)

    asyncio.run(scenario())
