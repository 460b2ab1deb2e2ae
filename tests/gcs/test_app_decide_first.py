"""A new fire is decided before the alerts of known fires are filed, a vehicle's position alone
goes out at most every 0.2 s (its latest state last), and each dispatch is timed both from the
fire's first alert and from when ground control could first take the decision."""

from __future__ import annotations

import asyncio
import itertools

from gcs._app import VEHICLE_PUBLISH_S, DecisionTiming, GcsConfig, GroundControl
from logs import key
from planners import Georef, Grid
from tests.gcs._gcscore_harness import SITE, running_gcs
from tests.gcs._gcscore_rover import FakeRover

GEO = Georef(origin_lat_deg=-35.36, origin_lon_deg=149.16, cell_size_m=4.0)
GRID = Grid.from_ascii("\n".join(["." * 30] * 10), georef=GEO)


def test_alerts_that_may_be_a_new_fire_are_filed_before_those_of_known_fires() -> None:
    gcs = GroundControl(GcsConfig(grid=GRID, connections=("fake:1",)), session=None)
    gcs.fire_map.update({(5, 5), (6, 5)}, set())  # a fire ground control knows
    cells = [(5, 5), (7, 6), (20, 2), (6, 4), (25, 8), (4, 4)]
    payloads = [(key(SITE, f"wsan/alerts/{x}/{y}"), b"{}", i) for i, (x, y) in enumerate(cells)]
    payloads.append((key(SITE, "wsan/alerts/not/a-cell"), b"{}", 99))
    fresh, known = gcs._split(payloads)
    ordered = fresh + known
    # Far from the known fire first (and what is not an alert key, for the intake to refuse),
    # each part in the order it came.
    assert [p[2] for p in ordered] == [2, 4, 99, 0, 1, 3, 5]


def test_a_dispatch_is_timed_from_the_first_alert_and_from_when_it_could_be_taken() -> None:
    again = DecisionTiming(incident="F1", sysid=2, received_perf_ns=1_000_000_000,
                           upload_started_perf_ns=31_020_000_000, plan_s=0.01,
                           ready_perf_ns=31_000_000_000, first=False)  # fmt: skip
    assert again.latency_s == 30.02
    assert round(again.decision_s, 6) == 0.02
    # Ready before its first alert (a vehicle free from the start): from the alert.
    first = DecisionTiming(incident="F2", sysid=1, received_perf_ns=5_000_000_000,
                           upload_started_perf_ns=5_040_000_000, plan_s=0.01)  # fmt: skip
    assert first.first and round(first.decision_s, 6) == round(first.latency_s, 6) == 0.04


def matters(v: dict[str, object]) -> tuple[object, ...]:
    """What makes a vehicle's state go out at once (ground control's _publish_vehicle)."""
    fields = ("link", "mode", "armed", "mission_seq", "mission_total", "incident", "held",
              "recalled", "status_texts")  # fmt: skip
    return (*(str(v[f]) for f in fields), v["path"] is None)


def test_a_moving_vehicle_is_published_at_most_every_0_2_s_and_its_last_state_last() -> None:
    async def scenario() -> None:
        rover = FakeRover(sysid=1, grid=GRID, cell=(1, 5), speedup=20.0)
        async with running_gcs({"fake:1": rover}, GRID, extinguish_s=1.0) as h:
            h.alert(25, 5)
            await h.until(lambda: (i := h.incident("F1")) and i["state"] == "extinguishing")
            await asyncio.sleep(3 * VEHICLE_PUBLISH_S)
            mine = [v for v in h.vehicles if v["sysid"] == 1]
            assert mine[-1]["cell"] == list(rover.cell())  # the latest state went out
            moved = {tuple(v["cell"]) for v in mine}
            assert len(moved) >= 3  # it was seen driving
            same = [
                (b["stamp_ns"] - a["stamp_ns"]) / 1e9
                for a, b in itertools.pairwise(mine)
                if matters(a) == matters(b)
            ]
            assert same and min(same) >= VEHICLE_PUBLISH_S * 0.9, same

    asyncio.run(scenario())


def test_a_new_fire_alert_arriving_during_a_long_burst_is_filed_before_the_rest() -> None:
    from tests.gcs._gcscore_harness import alert_payload

    big = Grid.from_ascii("\n".join(["." * 120] * 120), georef=GEO)

    async def scenario() -> None:
        gcs = GroundControl(GcsConfig(grid=big, connections=("fake:1",)), session=None)
        front = [(x, y) for x in range(10, 110) for y in range(10, 40)]  # 3,000 cells
        gcs.fire_map.update(set(front), set())  # known to the map: a fire front
        for x, y in front:
            gcs.inbox.offer(key(gcs.site, f"wsan/alerts/{x}/{y}"), alert_payload(x, y), 0)
        task = asyncio.create_task(gcs._intake_loop())
        try:
            gcs._inbox_ready.set()
            await asyncio.sleep(0)  # the first take and slice
            gcs.inbox.offer(key(gcs.site, "wsan/alerts/60/100"), alert_payload(60, 100), 1)
            gcs._inbox_ready.set()
            async with asyncio.timeout(20):
                while gcs.book.at((60, 100)) is None:
                    await asyncio.sleep(0)
            filed = gcs.intake.counts["accepted"]
            assert filed < len(front) / 2, filed  # long before the burst was through
        finally:
            task.cancel()

    asyncio.run(scenario())
