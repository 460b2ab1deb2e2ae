"""The operator queryables under gcs/cmd/, asked over real Zenoh: each replies with a result or
a typed error, and does what it says to the vehicles."""

from __future__ import annotations

import asyncio
import json

from logs import key
from planners import Georef, Grid
from tests.gcs._gcscore_harness import SITE, running_gcs
from tests.gcs._gcscore_rover import FakeRover

GEO = Georef(origin_lat_deg=-35.36, origin_lon_deg=149.16, cell_size_m=4.0)
# A walled-in pocket around 27,2 for the no-path case.
MAP = "\n".join(
    [
        "..............................",
        "......................#####...",
        "......................#...#...",
        "......................#...#...",
        "......................#####...",
        "..............................",
    ]
)


def test_status_incidents_vehicles_and_errors() -> None:
    grid = Grid.from_ascii(MAP, georef=GEO)

    async def scenario() -> None:
        rovers = {"fake:1": FakeRover(sysid=1, grid=grid, cell=(0, 0))}
        async with running_gcs(rovers, grid) as h:
            status = await h.query("status")
            assert status["ok"]
            r = status["result"]
            assert (r["site"], r["planner"], r["auto_dispatch"]) == (SITE, "auto", True)
            assert r["grid"] == {"width": 30, "height": 6, "cell_size_m": 4.0}
            assert r["vehicles"] == {"1": {"link": "ok", "mode": "HOLD", "incident": None}}

            vehicles = (await h.query("vehicles"))["result"]["vehicles"]
            assert [(v["sysid"], v["cell"], v["connection"]) for v in vehicles] == [
                (1, [0, 0], "fake:1")
            ]
            assert (await h.query("incidents"))["result"]["incidents"] == []

            async def error(verb: str, request: dict[str, object]) -> tuple[str, str]:
                reply = await h.query(verb, request)
                assert not reply["ok"]
                return reply["error"]["code"], reply["error"]["message"]

            assert (await error("dispatch", {"vehicle": 9, "cell": [1, 1]}))[0] == (
                "unknown_vehicle"
            )
            code, message = await error("dispatch", {"vehicle": 1, "cell": [30, 1]})
            assert code == "outside_grid"
            assert "30 x 6" in message
            assert (await error("dispatch", {"vehicle": 1}))[0] == "bad_request"
            assert (await error("dispatch", {"vehicle": 1, "incident": "F7"}))[0] == (
                "unknown_incident"
            )
            assert (await error("recall", {}))[0] == "bad_request"
            assert (await error("status", {"bogus": 1}))[0] == "bad_request"
            assert (await error("launch", {}))[0] == "bad_request"
            code, message = await error("planner", {"planner": "nope"})
            assert code == "unknown_planner"
            assert "astar" in message
            code, message = await error("dispatch", {"vehicle": 1, "cell": [24, 2]})
            assert code == "no_path"
            assert "walled off" in message

            # Not JSON at all: a typed error too.
            def raw() -> bytes:
                replies = h.client.get(key(SITE, "gcs/cmd/status"), payload=b"{", timeout=5.0)
                return next(r.ok.payload.to_bytes() for r in replies if r.ok is not None)

            reply = json.loads(await asyncio.to_thread(raw))
            assert reply["error"]["code"] == "bad_request"
            # A wildcard query cannot be answered on its own key; it must not hurt either.
            await asyncio.to_thread(lambda: list(h.client.get(key(SITE, "gcs/cmd/*"), timeout=2.0)))
            # And ground control still answers.
            assert (await h.query("status"))["ok"]

    asyncio.run(scenario())


def test_dispatch_a_cell_then_recall_and_the_other_vehicle_takes_it() -> None:
    grid = Grid.from_ascii(MAP, georef=GEO)

    async def scenario() -> None:
        near = FakeRover(sysid=1, grid=grid, cell=(10, 3), speedup=5.0)
        far = FakeRover(sysid=2, grid=grid, cell=(0, 0), speedup=5.0)
        async with running_gcs({"fake:1": near, "fake:2": far}, grid, extinguish_s=1.0) as h:
            # The operator sends the far vehicle to a cell no sensor reported.
            reply = await h.query("dispatch", {"vehicle": 2, "cell": [15, 3]})
            assert reply["ok"], reply
            assert reply["result"]["incident"] == "F1"
            assert reply["result"]["vehicle"] == 2
            await h.until(lambda: h.incident("F1") and h.incident("F1")["vehicle"] == 2)
            await h.until(lambda: far.uploads)
            # Recalled: it goes home, and the fire goes to the other vehicle.
            reply = await h.query("recall", {"vehicle": 2})
            assert reply["result"] == {"vehicle": 2, "released_incident": "F1"}
            # The last thing the recalled vehicle was told is RTL (what it does next, home and
            # HOLD, is its own business and may already have happened on a slow machine).
            assert far.commands[-1] == "rtl", far.commands
            await h.until(lambda: h.incident("F1")["vehicle"] == 1)
            await h.until(lambda: near.uploads)
            vehicles = {v["sysid"]: v for v in (await h.query("vehicles"))["result"]["vehicles"]}
            assert vehicles[2]["recalled"]
            assert vehicles[1]["incident"] == "F1"

    asyncio.run(scenario())


def test_hold_resume_and_planner() -> None:
    grid = Grid.from_ascii(MAP, georef=GEO)

    async def scenario() -> None:
        rover = FakeRover(sysid=1, grid=grid, cell=(0, 0), speedup=3.0)
        async with running_gcs({"fake:1": rover}, grid) as h:
            reply = await h.query("planner", {"planner": "dijkstra"})
            assert reply["result"]["planner"] == "dijkstra"
            assert (await h.query("status"))["result"]["planner"] == "dijkstra"
            h.alert(18, 3)
            await h.until(lambda: h.incident("F1") and h.incident("F1")["state"] == "en_route")
            assert h.gcs.vehicles[1].mission is not None
            (vehicle,) = (await h.query("vehicles"))["result"]["vehicles"]
            assert vehicle["path"][0] == [0, 0]
            end = vehicle["path"][-1]
            assert max(abs(end[0] - 18), abs(end[1] - 3)) == 1
            assert len(vehicle["path"]) <= 4  # the ends of its legs, not every cell
            reply = await h.query("hold", {"vehicle": 1})
            assert reply["result"] == {"vehicle": 1, "held": True, "incident": "F1"}
            assert rover.state.mode == "HOLD"
            here = rover.cell()
            await asyncio.sleep(0.3)
            assert rover.cell() == here  # it stopped
            reply = await h.query("resume", {"vehicle": 1})
            assert reply["result"]["held"] is False
            assert rover.state.mode == "AUTO"
            await h.until(lambda: rover.cell() != here)

    asyncio.run(scenario())
