"""End to end through ground control on real Zenoh: an alert becomes a mission on the
vehicle, the vehicle reaches the fire, pumps, the fire is out and the vehicle goes home."""

from __future__ import annotations

import asyncio

from missions import Cmd, latlon_to_cell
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
            # The mission read back from the vehicle: waypoints to a cell next to the fire,
            # then the wait while the pump runs.
            # (As uploaded: once out, the vehicle flies its way home, a mission of its own.)
            items = rover.uploads[0][1]
            assert [i.command for i in items][-1] == Cmd.NAV_LOITER_TIME
            assert items[-1].param1 == 2.0
            end = latlon_to_cell(GEO, items[-1].lat_deg, items[-1].lon_deg)
            assert max(abs(end[0] - 15), abs(end[1] - 5)) == 1
            assert end in rover.driven_cells
            assert rover.commands.index("pump on") < rover.commands.index("pump off")
            # Home by a planned path, not RTL.
            await h.until(lambda: rover.cell() == (1, 1), 15)
            assert "rtl" not in rover.commands
            f1 = h.incident("F1")
            assert f1["vehicle"] == 1
            times = [f1[k] for k in ("first_seen_ns", "dispatched_ns", "mission_accepted_ns",
                                     "arrived_ns", "out_ns")]  # fmt: skip
            assert times == sorted(times)
            # Vehicle state went out on gcs/vehicles/1, valid against its schema.
            assert any(v["sysid"] == 1 and v["incident"] == "F1" for v in h.vehicles)

    asyncio.run(scenario())
