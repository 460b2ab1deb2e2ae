"""Ground control restarted mid-mission: the state file brings back its incidents, a vehicle
still flying its mission is followed again, one that lost it gets the fire re-dispatched."""

from __future__ import annotations

import asyncio
import json
from pathlib import Path

from gcs._state import load_state
from planners import Georef, Grid
from tests.gcs._gcscore_harness import running_gcs
from tests.gcs._gcscore_rover import FakeRover

GEO = Georef(origin_lat_deg=-35.36, origin_lon_deg=149.16, cell_size_m=4.0)
GRID = Grid.from_ascii("\n".join(["." * 40] * 5), georef=GEO)


def test_a_restart_resumes_a_vehicle_still_on_its_mission(tmp_path: Path) -> None:
    state = str(tmp_path / "gcs.json")

    async def scenario() -> None:
        rover = FakeRover(sysid=1, grid=GRID, cell=(0, 2), speedup=12.0)
        rovers = {"fake:1": rover}
        try:
            async with running_gcs(rovers, GRID, own_rovers=False, state_file=state,
                                   extinguish_s=1.0) as h:  # fmt: skip
                h.alert(30, 2)
                await h.until(lambda: h.incident("F1") and h.incident("F1")["state"] == "en_route")
                h.alert(5, 4)  # a second fire, waiting for the only vehicle
                await h.until(lambda: h.incident("F2"))
            saved = json.loads(Path(state).read_text())
            assert {i["id"]: i["state"] for i in saved["incidents"]} == {
                "F1": "en_route",
                "F2": "new",
            }
            # Ground control is down; the rover drives on. Then ground control comes back.
            async with running_gcs(rovers, GRID, own_rovers=False, state_file=state,
                                   extinguish_s=1.0) as h:  # fmt: skip
                assert h.gcs.book.get("F1").vehicle == 1
                await h.until(lambda: h.gcs.vehicles[1].incident == "F1")
                assert len(rover.uploads) == 1  # not uploaded again
                # A repeat of the old alert is a duplicate, not a second fire.
                h.alert(30, 2, seq=5)
                await h.until(lambda: h.gcs.intake.counts["duplicate"] == 1)
                await h.until(lambda: h.incident("F2") and h.incident("F2")["state"] == "out", 30)
                assert h.incident("F1")["state"] == "out"
                assert len(h.gcs.book) == 2
        finally:
            await rover.stop()

    asyncio.run(scenario())


def test_a_restart_re_dispatches_a_fire_whose_vehicle_lost_its_mission(tmp_path: Path) -> None:
    state = str(tmp_path / "gcs.json")

    async def scenario() -> None:
        rover = FakeRover(sysid=1, grid=GRID, cell=(0, 2), speedup=3.0)
        rovers = {"fake:1": rover}
        try:
            async with running_gcs(rovers, GRID, own_rovers=False, state_file=state) as h:
                h.alert(30, 2)
                await h.until(lambda: h.incident("F1") and h.incident("F1")["state"] == "en_route")
            # The vehicle rebooted meanwhile: no mission, in HOLD.
            rover.mission = []
            await rover.set_mode("HOLD")
            async with running_gcs(rovers, GRID, own_rovers=False, state_file=state) as h:
                await h.until(lambda: len(rover.uploads) == 2)
                await h.until(lambda: (i := h.incident("F1")) and i["state"] == "en_route")
                assert h.gcs.vehicles[1].incident == "F1"
        finally:
            await rover.stop()

    asyncio.run(scenario())


def test_an_unreadable_state_file_is_moved_aside(tmp_path: Path) -> None:
    path = tmp_path / "gcs.json"
    path.write_text("{half a file")
    assert load_state(str(path), site="x") is None
    assert not path.exists()
    assert (tmp_path / "gcs.json.bad").read_text() == "{half a file"
    path.write_text(json.dumps({"version": 1, "site": "other"}))
    assert load_state(str(path), site="x") is None
    assert load_state(str(tmp_path / "none.json"), site="x") is None


def test_a_fire_put_out_while_ground_control_was_down_is_out_after_restart(
    tmp_path: Path,
) -> None:
    state = str(tmp_path / "gcs.json")

    async def scenario() -> None:
        rover = FakeRover(sysid=1, grid=GRID, cell=(0, 2), speedup=40.0)
        rovers = {"fake:1": rover}
        try:
            async with running_gcs(rovers, GRID, own_rovers=False, state_file=state,
                                   extinguish_s=1.0) as h:  # fmt: skip
                h.alert(12, 2)
                await h.until(lambda: h.incident("F1") and h.incident("F1")["state"] == "en_route")
            # Down while the rover arrives, waits out its loiter and stops at the end.
            while rover.state.mode == "AUTO":
                await asyncio.sleep(0.05)
            assert rover.reached == [1, 2]
            async with running_gcs(rovers, GRID, own_rovers=False, state_file=state) as h:
                await h.until(lambda: h.incident("F1") and h.incident("F1")["state"] == "out")
                # Home (item 0 of the mission it flew) by a planned path.
                await h.until(lambda: rover.cell() == (0, 2))
        finally:
            await rover.stop()

    asyncio.run(scenario())
