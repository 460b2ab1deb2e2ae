"""Vehicle links that are not up yet, or drop: ground control starts anyway, retries, and gives
a lost vehicle's fire to another."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from gcs._errors import LinkError
from planners import Georef, Grid
from tests.gcs._gcscore_harness import running_gcs
from tests.gcs._gcscore_rover import FakeRover

GEO = Georef(origin_lat_deg=-35.36, origin_lon_deg=149.16, cell_size_m=4.0)
GRID = Grid.from_ascii("\n".join(["." * 40] * 5), georef=GEO)


def flaky(rovers: dict[str, FakeRover], refuse: dict[str, int]):  # type: ignore[no-untyped-def]
    """Refuse each connection's first ``refuse[c]`` opens (``-1``: every one after it dropped)."""
    opened: dict[str, int] = {}

    @asynccontextmanager
    async def open_rover(connection: str) -> AsyncIterator[FakeRover]:
        opened[connection] = opened.get(connection, 0) + 1
        limit = refuse.get(connection, 0)
        if opened[connection] <= limit or (limit < 0 and opened[connection] > 1):
            raise LinkError(connection=connection, reason="no HEARTBEAT within 10 s")
        rover = rovers[connection]
        rover.start()
        try:
            yield rover
        finally:
            await rover.stop()

    return open_rover


def test_a_vehicle_not_up_at_start_joins_when_its_link_opens() -> None:
    async def scenario() -> None:
        rovers = {"fake:1": FakeRover(sysid=1, grid=GRID, cell=(0, 2), speedup=40.0)}
        factory = flaky(rovers, {"fake:1": 4})  # up after 0.1 + 0.2 + 0.4 + 0.8 s
        async with running_gcs(rovers, GRID, factory=factory, reconnect_s=0.1,
                               extinguish_s=0.5) as h:  # fmt: skip
            status = await h.query("status")
            assert status["result"]["links"] == {"fake:1": "down"}
            h.alert(20, 2)
            await h.until(lambda: h.incident("F1"))
            await h.until(lambda: 1 in h.gcs.vehicles)
            assert (await h.query("status"))["result"]["links"] == {"fake:1": "up"}
            await h.until(lambda: h.incident("F1")["state"] == "out", 15)

    asyncio.run(scenario())


def test_a_vehicle_whose_link_drops_is_lost_and_its_fire_goes_to_another() -> None:
    async def scenario() -> None:
        first = FakeRover(sysid=1, grid=GRID, cell=(0, 2), speedup=3.0)
        second = FakeRover(sysid=2, grid=GRID, cell=(39, 0), speedup=3.0)
        rovers = {"fake:1": first, "fake:2": second}
        factory = flaky(rovers, {"fake:1": -1})
        async with running_gcs(rovers, GRID, factory=factory, reconnect_s=0.1,
                               lost_grace_s=0.5) as h:  # fmt: skip
            await h.query("hold")
            h.alert(12, 2)
            await h.until(lambda: h.incident("F1"))
            await h.query("dispatch", {"vehicle": 1, "incident": "F1"})
            await h.until(lambda: h.incident("F1")["vehicle"] == 1)
            await h.query("resume")
            first.hang_up()
            await h.until(lambda: h.gcs.vehicles[1].state.link == "lost")
            await h.until(lambda: h.incident("F1")["vehicle"] == 2, 15)
            await h.until(lambda: second.uploads)
            status = await h.query("status")
            assert status["result"]["vehicles"]["1"]["link"] == "lost"

    asyncio.run(scenario())


def test_a_vehicle_refusing_the_mission_is_not_offered_that_fire_again() -> None:
    async def scenario() -> None:
        stubborn = FakeRover(sysid=1, grid=GRID, cell=(10, 2), refuse_upload=True)
        other = FakeRover(sysid=2, grid=GRID, cell=(39, 4), speedup=40.0)
        rovers = {"fake:1": stubborn, "fake:2": other}
        async with running_gcs(rovers, GRID, extinguish_s=0.5) as h:
            h.alert(12, 2)  # nearest to the stubborn one
            await h.until(lambda: other.uploads)
            assert len(stubborn.upload_started_ns) == 1  # tried once, never again
            await h.until(lambda: h.incident("F1")["state"] == "out", 15)
            assert h.incident("F1")["vehicle"] == 2

    asyncio.run(scenario())


def test_a_fire_only_a_refusing_vehicle_could_serve_is_unreachable_with_why() -> None:
    async def scenario() -> None:
        stubborn = FakeRover(sysid=1, grid=GRID, cell=(10, 2), refuse_upload=True)
        async with running_gcs({"fake:1": stubborn}, GRID) as h:
            h.alert(12, 2)
            await h.until(lambda: h.incident("F1") and h.incident("F1")["state"] == "unreachable")
            assert "failed it before" in h.incident("F1")["reason"]
            await asyncio.sleep(1.5)
            assert len(stubborn.upload_started_ns) == 1

    asyncio.run(scenario())


def test_a_refused_fire_is_offered_again_once_it_has_grown() -> None:
    # The vehicle had no room for the mission to the fire as it was; the fire has since grown
    # (another path, another mission): left refused, it would burn unfought to the end.
    async def scenario() -> None:
        rover = FakeRover(sysid=1, grid=GRID, cell=(10, 2), refuse_upload=True, speedup=40.0)
        async with running_gcs({"fake:1": rover}, GRID, extinguish_s=0.5) as h:
            h.alert(12, 2)
            await h.until(lambda: h.incident("F1") and h.incident("F1")["state"] == "unreachable")
            await asyncio.sleep(0.5)
            assert len(rover.upload_started_ns) == 1  # the same fire is not offered again
            rover.refuse_upload = False
            h.alert(13, 2)  # the fire spreads to the next cell
            await h.until(lambda: rover.uploads)
            assert len(rover.upload_started_ns) == 2
            await h.until(lambda: h.incident("F1")["state"] == "out", 15)
            assert h.incident("F1")["vehicle"] == 1

    asyncio.run(scenario())


def test_a_vehicle_back_on_its_mission_keeps_its_fire_a_rebooted_one_gets_it_anew() -> None:
    async def scenario() -> None:
        rover = FakeRover(sysid=1, grid=GRID, cell=(0, 2), speedup=8.0)
        rovers = {"fake:1": rover}
        async with running_gcs(rovers, GRID, factory=flaky(rovers, {}), reconnect_s=0.1,
                               extinguish_s=0.5) as h:  # fmt: skip
            h.alert(30, 2)
            await h.until(lambda: h.incident("F1") and h.incident("F1")["state"] == "en_route")
            rover.hang_up()  # the link drops and comes back; the vehicle flew on
            await h.until(lambda: h.gcs.vehicles[1].state.link == "lost")
            await h.until(lambda: h.gcs.vehicles[1].state.link == "ok")
            await asyncio.sleep(0.3)
            assert len(rover.uploads) == 1
            assert h.gcs.vehicles[1].incident == "F1"
            # Now it reboots while the link is down: no mission, HOLD, disarmed.
            rover.hang_up()
            await h.until(lambda: h.gcs.vehicles[1].state.link == "lost")
            rover.mission = []
            await rover.set_mode("HOLD")
            await rover.disarm()
            await h.until(lambda: len(rover.uploads) == 2)
            await h.until(lambda: h.incident("F1")["state"] == "out", 20)

    asyncio.run(scenario())


def test_a_vehicle_reporting_nonsense_positions_does_not_stop_ground_control() -> None:
    async def scenario() -> None:
        rover = FakeRover(sysid=1, grid=GRID, cell=(0, 2))
        async with running_gcs({"fake:1": rover}, GRID) as h:
            for lat, lon in ((float("nan"), 149.0), (95.0, 149.0), (-35.0, 149.0)):
                rover._set(lat_deg=lat, lon_deg=lon)  # off the grid, off the Earth, NaN
                await asyncio.sleep(0.1)
            vehicles = (await h.query("vehicles"))["result"]["vehicles"]
            assert vehicles[0]["cell"] is not None  # the last one: off the grid, but a cell
            h.alert(5, 2)  # it cannot be sent from off the grid: the fire waits
            await h.until(lambda: h.incident("F1"))
            await asyncio.sleep(0.3)
            assert h.incident("F1")["state"] == "new"
            assert rover.uploads == []

    asyncio.run(scenario())
