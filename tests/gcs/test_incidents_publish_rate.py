"""The incident list under a fire front (issue 12): once it is large, published at most once per
``INCIDENTS_MIN_S`` however fast it changes, never later than that after the last change, and
valid against its schema though ground control no longer validates its own copy; a small one on
every change. Over real Zenoh on loopback, as the sensor network and the drill receive it."""

from __future__ import annotations

import asyncio
import json
import time
from functools import partial

import pytest

import gcs._app
from gcs._alerts import Alert
from gcs._app import INCIDENTS_MIN_S
from gcs._incidents import IncidentBook
from logs import decode
from logs._schemas import _validator
from planners import Georef, Grid
from tests.gcs._gcscore_harness import running_gcs
from tests.gcs._gcscore_rover import FakeRover


def test_a_burst_of_changes_is_published_at_a_bounded_rate_and_ends_complete(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # "Large" from 1 kB here, so that a test-sized fire is one (at forest scale: 64 kB).
    monkeypatch.setattr(gcs._app, "INCIDENTS_BIG_BYTES", 1024)
    grid = Grid.from_ascii("\n".join(["." * 80] * 80), georef=Georef(cell_size_m=2.0))

    async def scenario() -> None:
        rover = FakeRover(sysid=1, grid=grid, cell=(0, 0))
        async with running_gcs({"fake:1": rover}, grid, incidents_period_s=60.0) as h:
            assert (await h.query("hold"))["result"] == {"auto_dispatch": False}
            arrivals: list[float] = []
            seen = len(h.incidents)

            async def watch() -> None:
                nonlocal seen
                while True:
                    if len(h.incidents) > seen:
                        arrivals.extend([time.monotonic()] * (len(h.incidents) - seen))
                        seen = len(h.incidents)
                    await asyncio.sleep(0.005)

            watcher = asyncio.create_task(watch())
            began = time.monotonic()
            # A front that spreads for a second and a half: 1,500 new cells, each a change.
            cells = [(x, y) for y in range(10, 70) for x in range(10, 35)]
            for k, (x, y) in enumerate(cells):
                h.alert(x, y)
                if k % 50 == 49:
                    await asyncio.sleep(0.05)
            await h.until(lambda: h.gcs.intake.counts["accepted"] == len(cells), timeout_s=60)
            # The last change goes out within INCIDENTS_MIN_S (and the route's delay).
            await h.until(
                lambda: h.incidents and len(h.incidents[-1]["incidents"][0]["cells"]) == len(cells),
                timeout_s=INCIDENTS_MIN_S + 5.0,
            )
            watcher.cancel()
            span_s = time.monotonic() - began
            (fire,) = h.incidents[-1]["incidents"]  # decoded (validated) by the harness
            assert sorted(map(tuple, fire["cells"])) == sorted(cells)
            # Published at most once per INCIDENTS_MIN_S (two in a row may land close together
            # after a delay on the route, so count over the whole burst).
            assert len(arrivals) <= span_s / INCIDENTS_MIN_S + 3, (len(arrivals), span_s)
            assert len(arrivals) >= 2  # and during the burst, not only at its end

    asyncio.run(scenario())


def test_a_small_list_goes_out_on_every_change() -> None:
    grid = Grid.from_ascii("\n".join(["." * 20] * 20), georef=Georef(cell_size_m=2.0))

    async def scenario() -> None:
        rover = FakeRover(sysid=1, grid=grid, cell=(0, 0))
        async with running_gcs({"fake:1": rover}, grid, incidents_period_s=60.0) as h:
            assert (await h.query("hold"))["result"] == {"auto_dispatch": False}
            # Three fires far apart, faster than INCIDENTS_MIN_S: each is a list of its own.
            for x in (2, 8, 14):
                h.alert(x, 15)
                await h.until(partial(h.gcs.book.at, (x, 15)))
            await h.until(lambda: h.incidents and len(h.incidents[-1]["incidents"]) == 3)
            sizes = [len(p["incidents"]) for p in h.incidents]
            assert sizes[-3:] == [1, 2, 3], sizes

    asyncio.run(scenario())


def test_the_wire_bytes_are_the_book_and_hold_to_the_schema() -> None:
    book = IncidentBook()
    for k, cell in enumerate([(3, 3), (4, 4), (9, 9), (5, 5)]):
        book.add(Alert(cell=cell, seq=0, stamp_ns=k + 1, sim_s=0.5, temperature_c=90.0,
                       rule="threshold", via="direct", received_ns=k + 1))  # fmt: skip
    book.join("F1", 2, now_ns=7)
    book.join("F1", 3, now_ns=7)
    book.start_check("F2", now_ns=8)
    data = book.payload_bytes(123)
    assert json.loads(data) == book.payload(123)
    assert decode("gcs/incidents", data)["incidents"][0]["cells"] == [[3, 3], [4, 4], [5, 5]]
    assert json.loads(data)["incidents"][0]["vehicles"] == [2, 3]
    # python-jsonschema itself, not only jsonschema-rs.
    assert not list(_validator("fireline.gcs.Incidents").iter_errors(json.loads(data)))
