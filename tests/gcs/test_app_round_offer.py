"""The decision round when the vehicles on offer change while fires wait: a fire called
unreachable because its only idle vehicle was walled off gets a busy vehicle as soon as that
vehicle's mission has started (not when the fire next grows), and a fire that waits for a
vehicle coming free is decided before the rest of the round's replans."""

from __future__ import annotations

import asyncio
import threading
import time
from typing import Any

import pytest

import gcs._app
from gcs._alerts import Alert
from gcs._app import GcsConfig, GroundControl, _Tracked
from gcs._dispatch import approach_or_reason
from planners import Georef, Grid
from tests.gcs._gcscore_harness import running_gcs
from tests.gcs._gcscore_rover import FakeRover

GEO = Georef(origin_lat_deg=-35.36, origin_lon_deg=149.16, cell_size_m=4.0)
# A wall from top to bottom at x = 34: a rover east of it reaches no fire west of it.
GRID = Grid.from_ascii("\n".join(["." * 34 + "#" + "." * 5] * 12), georef=GEO)
WALLED = (37, 6)


class HeldStart(FakeRover):
    """A rover whose mission starts only once ``go`` is set (a slow arm, a busy link)."""

    def __init__(self, *, go: asyncio.Event, **kw: Any) -> None:
        super().__init__(**kw)
        self.go = go

    async def start_mission(self) -> None:
        await self.go.wait()
        await super().start_mission()


def test_an_unreachable_fire_takes_a_busy_vehicle_once_its_mission_has_started() -> None:
    async def scenario() -> None:
        go = asyncio.Event()
        # Slow (0.25 cells/s): they are still on their way when the second fire comes.
        slow: dict[str, Any] = {"grid": GRID, "speed_m_s": 1.0, "speedup": 1.0}
        rovers = {
            "fake:1": HeldStart(go=go, sysid=1, cell=(1, 2), **slow),
            "fake:2": HeldStart(go=go, sysid=2, cell=(1, 9), **slow),
            "fake:3": FakeRover(sysid=3, cell=WALLED, **slow),
        }
        async with running_gcs(rovers, GRID, cells_per_vehicle=2) as h:
            # Alerts from 6 x 6 cells, 4 of them burning: two vehicles (rovers 1 and 2; rover 3 is
            # walled off).
            await h.file_fire([(x, y) for x in range(13, 19) for y in range(3, 9)])
            await h.until(lambda: all(r.uploads for r in list(rovers.values())[:2]))
            # A second fire while both missions wait to start: the only idle rover cannot
            # reach it, and a busy one is offered only once its mission has started.
            h.alert(28, 5)
            await h.until(lambda: (i := h.incident("F2")) and i["state"] == "unreachable")
            go.set()
            # No further alert from it: the started missions alone must get it a vehicle.
            f2 = await h.until(
                lambda: (i := h.incident("F2")) and i["vehicles"] and i, timeout_s=5.0
            )
            assert set(f2["vehicles"]) <= {1, 2}
            (t,) = [t for t in h.gcs.timings if t.incident == "F2"]
            assert t.repointed_from == "F1"

    asyncio.run(scenario())


def _alert(cell: tuple[int, int], seq: int) -> Alert:
    now = time.time_ns()
    return Alert(cell=cell, seq=seq, stamp_ns=now, sim_s=0.0, temperature_c=95.0,
                 rule="threshold", via="test", received_ns=now)  # fmt: skip


def test_a_fire_waiting_for_a_vehicle_that_comes_free_goes_before_the_rounds_replans(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Ground control itself, no links: the round's steps run as its decision loop runs them,
    and the first replan is held on its planning thread while a vehicle comes free."""
    grid = Grid.from_ascii("\n".join(["." * 60] * 20), georef=GEO)
    planning = threading.Event()
    release = threading.Event()
    real = approach_or_reason

    def held_replan(*args: Any, **kw: Any) -> Any:
        if not planning.is_set():
            planning.set()
            release.wait(10)
        return real(*args, **kw)

    async def scenario() -> None:
        connections = ("fake:1", "fake:2", "fake:3")
        g = GroundControl(GcsConfig(grid=grid, connections=connections), session=None)
        g.warm_map()
        cells = {1: (1, 3), 2: (1, 16), 3: (30, 10)}
        rovers = {s: FakeRover(sysid=s, grid=grid, cell=c, speed_m_s=1.0, speedup=1.0)
                  for s, c in cells.items()}  # fmt: skip
        async with asyncio.TaskGroup() as tg:
            g._tg = tg
            for s, rover in rovers.items():
                g.vehicles[s] = _Tracked(control=rover, connection=connections[s - 1])
            # Rover 3 to a fire near it, then rovers 1 and 2 to two fires in the east.
            seq = 0
            for cell in ((40, 10), (55, 3), (55, 16)):
                seq += 1
                g._file(_alert(cell, seq), time.perf_counter_ns())
                await g._assign()
                await asyncio.sleep(0.05)  # the upload and the mission start
            assert {t.incident: t.sysid for t in g.timings} == {"F1": 3, "F2": 1, "F3": 2}
            # A fourth fire waits: every vehicle is busy, and none may be re-pointed.
            seq += 1
            g._file(_alert((30, 4), seq), time.perf_counter_ns())
            await g._assign()
            f4_waits = g.book.get("F4")
            assert f4_waits is not None and f4_waits.state.value == "new"
            # Something blocks both rovers' ways a few cells ahead (a gap left): two replans.
            g.obstacles |= {(4, y) for y in range(20) if y != 10}
            g._world_dirty = True
            monkeypatch.setattr(gcs._app, "approach_or_reason", held_replan)
            round_ = asyncio.create_task(g._round())
            while not planning.is_set():
                await asyncio.sleep(0.005)
            # While the first replan plans, rover 3 comes free (taken off its fire: the waiting
            # fire, nearer, is now its).
            g.leave("F1", 3, reason="test")
            g._free(3, needs_home=False)
            release.set()
            await round_

            def done() -> bool:
                replanned = all(len(rovers[s].upload_started_ns) > 1 for s in (1, 2))
                return replanned and any(t.incident == "F4" for t in g.timings)

            for _ in range(20):  # the decision loop's next rounds
                if done():
                    break
                await asyncio.sleep(0.02)
                await g._round()
            (f4,) = [t for t in g.timings if t.incident == "F4"]
            assert f4.sysid == 3
            # Rover 1's replan was under way and finished; rover 2's waited for the fire's
            # decision: its upload started after the fire's.
            replanned_2 = rovers[2].upload_started_ns[1]
            assert rovers[1].upload_started_ns[1] < f4.upload_started_perf_ns < replanned_2
            for t in g.vehicles.values():
                if t.task is not None:
                    t.task.cancel()

    asyncio.run(scenario())


class HeldRefusal(FakeRover):
    """A rover that refuses its first mission upload, once ``go`` is set."""

    def __init__(self, *, go: asyncio.Event, **kw: Any) -> None:
        super().__init__(**kw)
        self.go = go
        self.refused_perf_ns = 0

    async def upload(self, items: Any, mission_type: Any) -> None:
        if not self.refused_perf_ns:
            await self.go.wait()
            self.refused_perf_ns = time.perf_counter_ns()
            self.refuse_upload = True
            try:
                await super().upload(items, mission_type)
            finally:
                self.refuse_upload = False
        await super().upload(items, mission_type)


def test_a_vehicle_that_failed_a_mission_counts_as_free_from_then() -> None:
    """The next fire it is sent to was waiting for it: its decision counts from the failure,
    not from the fire's first alert (the `wait` stage is the round's, not the vehicle's)."""

    async def scenario() -> None:
        go = asyncio.Event()
        rover = HeldRefusal(go=go, sysid=1, grid=GRID, cell=(1, 2), speed_m_s=1.0, speedup=1.0)
        async with running_gcs({"fake:1": rover}, GRID) as h:
            h.alert(15, 5)
            await h.until(lambda: (i := h.incident("F1")) and i["vehicles"])  # uploading
            h.alert(28, 9)  # a second fire waits for the only vehicle
            await h.until(lambda: h.incident("F2"))
            go.set()
            (t,) = await h.until(lambda: [t for t in h.gcs.timings if t.incident == "F2"])
            assert t.ready_perf_ns >= rover.refused_perf_ns
            assert t.stages_ms()["wait"] < 1000.0

    asyncio.run(scenario())
