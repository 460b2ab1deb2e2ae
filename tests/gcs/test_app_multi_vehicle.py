"""Ground control with two vehicles on one large fire: both go, each to its own approach cell,
both pump, the fire is checked and called out only once the last has pumped; the incident list
and the state file name both, and a restart mid-fight follows both again."""

from __future__ import annotations

import asyncio
import json
from pathlib import Path

from gcs._incidents import Incident, IncidentState
from gcs._state import SavedState, load_state, save_state
from missions import Cmd, latlon_to_cell
from planners import Georef, Grid
from tests.gcs._gcscore_harness import fire_missions, running_gcs
from tests.gcs._gcscore_rover import FakeRover

GEO = Georef(origin_lat_deg=-35.36, origin_lon_deg=149.16, cell_size_m=4.0)
GRID = Grid.from_ascii("\n".join(["." * 40] * 7), georef=GEO)
# A 3 x 3 fire in the middle: with 4 cells per vehicle it takes three; two are there. Its
# alerts are its burning cells (no sensors around it), so the tests say the sensors reach no
# further than their own cell (``alert_reach_cells=0``: the size is the alert area).
FIRE = [(x, y) for x in range(19, 22) for y in range(2, 5)]


def goal_of(rover: FakeRover) -> tuple[int, int]:
    """The approach cell of the rover's last fire mission (where it waits)."""
    wait = next(i for i in fire_missions(rover)[-1] if i.command == Cmd.NAV_LOITER_TIME)
    return latlon_to_cell(GEO, wait.lat_deg, wait.lon_deg)


def test_two_vehicles_fight_one_large_fire_and_both_pump() -> None:
    async def scenario() -> None:
        west = FakeRover(sysid=1, grid=GRID, cell=(0, 3), speedup=20.0)
        east = FakeRover(sysid=2, grid=GRID, cell=(39, 3), speedup=20.0)
        rovers = {"fake:1": west, "fake:2": east}
        async with running_gcs(rovers, GRID, extinguish_s=1.0, cells_per_vehicle=4,
                               alert_reach_cells=0.0) as h:  # fmt: skip
            await h.file_fire(FIRE)
            both = await h.until(lambda: (i := h.incident("F1")) and len(i["vehicles"]) == 2 and i)
            assert sorted(both["vehicles"]) == [1, 2]
            await h.until(lambda: h.incident("F1")["state"] == "out", 30)
            out = h.incident("F1")
            assert sorted(out["fought_by"]) == [1, 2] and out["vehicles"] == []
            for rover in (west, east):
                assert "pump on" in rover.commands and "pump off" in rover.commands
            # Each from its own side, at its own cell.
            gw, ge = goal_of(west), goal_of(east)
            assert gw != ge and gw[0] < 19 and ge[0] > 21
            # The check of what still burns began only when no vehicle was left on the fire.
            for payload in h.incidents:
                for i in payload["incidents"]:
                    assert not (i.get("checking_since_ns") and i["vehicles"]), i
            # The operator's table names both.
            listed = (await h.query("incidents"))["result"]["incidents"]
            assert sorted(listed[0]["fought_by"]) == [1, 2]

    asyncio.run(scenario())


def test_a_small_fire_keeps_one_vehicle() -> None:
    async def scenario() -> None:
        west = FakeRover(sysid=1, grid=GRID, cell=(0, 3), speedup=20.0)
        east = FakeRover(sysid=2, grid=GRID, cell=(39, 3), speedup=20.0)
        rovers = {"fake:1": west, "fake:2": east}
        async with running_gcs(rovers, GRID, extinguish_s=1.0, cells_per_vehicle=20) as h:
            await h.file_fire(FIRE)
            await h.until(lambda: h.incident("F1")["state"] == "out", 30)
            assert len(h.incident("F1")["fought_by"]) == 1
            assert [len(fire_missions(r)) for r in (west, east)].count(0) == 1

    asyncio.run(scenario())


def test_the_state_file_keeps_every_vehicle_of_an_incident(tmp_path: Path) -> None:
    incident = Incident(
        id="F3", cells=((1, 2),), reported_by=((1, 2),), first_seen_ns=5, first_seen_sim_s=1.0,
        state=IncidentState.EXTINGUISHING, vehicle=2, vehicles=(2, 1), fought_by=(2,),
    )  # fmt: skip
    path = str(tmp_path / "gcs.json")
    save_state(path, SavedState(site="s", planner="astar", auto_held=False, next_number=4,
                                incidents=(incident,), obstacles=(), missions={}))  # fmt: skip
    loaded = load_state(path, site="s")
    assert loaded is not None and loaded.incidents == (incident,)
    # A file written before incidents had several vehicles: its one committed vehicle.
    old = incident.to_json()
    del old["vehicles"], old["fought_by"]
    assert Incident.from_json(old).vehicles == (2,)


def test_a_restart_mid_fight_follows_both_vehicles_again(tmp_path: Path) -> None:
    state = str(tmp_path / "gcs.json")

    async def scenario() -> None:
        west = FakeRover(sysid=1, grid=GRID, cell=(0, 3), speedup=3.0)
        east = FakeRover(sysid=2, grid=GRID, cell=(39, 3), speedup=3.0)
        rovers = {"fake:1": west, "fake:2": east}
        common = {"own_rovers": False, "state_file": state, "extinguish_s": 1.0,
                  "cells_per_vehicle": 4, "alert_reach_cells": 0.0}  # fmt: skip
        try:
            async with running_gcs(rovers, GRID, **common) as h:
                await h.file_fire(FIRE)
                await h.until(
                    lambda: (
                        (i := h.incident("F1"))
                        and len(i["vehicles"]) == 2
                        and i["state"] == "en_route"
                    )
                )
            saved = json.loads(Path(state).read_text())
            (f1,) = saved["incidents"]
            assert sorted(f1["vehicles"]) == [1, 2]
            assert sorted(saved["missions"]) == ["1", "2"]
            # Ground control is down; the rovers drive on. Then it comes back.
            async with running_gcs(rovers, GRID, **common) as h:
                assert sorted(h.gcs.book.get("F1").vehicles) == [1, 2]
                await h.until(lambda: all(h.gcs.vehicles[s].incident == "F1" for s in (1, 2)
                                          if s in h.gcs.vehicles) and len(h.gcs.vehicles) == 2)  # fmt: skip
                await h.until(lambda: (i := h.incident("F1")) and i["state"] == "out", 40)
                # Neither was sent to the fire again: each flew the mission it had.
                assert [len(fire_missions(r)) for r in (west, east)] == [1, 1]
                assert sorted(h.incident("F1")["fought_by"]) == [1, 2]
        finally:
            await west.stop()
            await east.stop()

    asyncio.run(scenario())


def test_the_operator_adds_a_vehicle_to_a_large_fire_and_replaces_it_on_a_small_one() -> None:
    async def scenario() -> None:
        west = FakeRover(sysid=1, grid=GRID, cell=(0, 3), speedup=2.0)
        east = FakeRover(sysid=2, grid=GRID, cell=(39, 3), speedup=2.0)
        rovers = {"fake:1": west, "fake:2": east}
        async with running_gcs(rovers, GRID, extinguish_s=1.0, cells_per_vehicle=4,
                               alert_reach_cells=0.0) as h:  # fmt: skip
            await h.query("hold")  # no automatic dispatch: the operator decides
            for x, y in FIRE:
                h.alert(x, y)
            await h.until(lambda: (i := h.incident("F1")) and len(i["cells"]) == len(FIRE))
            assert (await h.query("dispatch", {"vehicle": 1, "incident": "F1"}))["ok"]
            joined = await h.query("dispatch", {"vehicle": 2, "incident": "F1"})
            assert joined["ok"], joined
            assert h.gcs.book.get("F1").vehicles == (1, 2)
            cells = [h.gcs.vehicles[s].mission.cells[-1] for s in (1, 2)]
            assert max(abs(cells[0][0] - cells[1][0]), abs(cells[0][1] - cells[1][1])) >= 2
            # A one-vehicle fire changes vehicle instead.
            h.alert(2, 6)
            await h.until(lambda: h.incident("F2"))
            assert (await h.query("dispatch", {"vehicle": 1, "incident": "F2"}))["ok"]
            assert (await h.query("dispatch", {"vehicle": 2, "incident": "F2"}))["ok"]
            assert h.gcs.book.get("F2").vehicles == (2,)
            assert h.gcs.vehicles[1].incident is None

    asyncio.run(scenario())
