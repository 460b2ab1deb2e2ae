"""Alerts become incidents: clusters of adjacent burning cells, merged, with a checked life
cycle, published on gcs/incidents whenever they change."""

from __future__ import annotations

import asyncio
import itertools

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs._alerts import Alert
from gcs._errors import IncidentStateError
from gcs._incidents import IncidentBook, IncidentState
from logs import encode
from planners import Georef, Grid
from tests.gcs._gcscore_harness import running_gcs
from tests.gcs._gcscore_rover import FakeRover

S = IncidentState


def alert(x: int, y: int, stamp_ns: int = 100) -> Alert:
    return Alert(cell=(x, y), seq=0, stamp_ns=stamp_ns, sim_s=stamp_ns / 1e9, temperature_c=90.0,
                 rule="threshold", via="direct", received_ns=stamp_ns)  # fmt: skip


def test_adjacent_cells_are_one_fire_and_distant_ones_two() -> None:
    book = IncidentBook()
    a = book.add(alert(5, 5, 100))
    b = book.add(alert(6, 6, 200))  # diagonal neighbour: the same fire
    c = book.add(alert(9, 5, 300))  # two cells away: another fire
    assert (a.created, b.created, c.created) == (True, False, True)
    assert b.incident.id == "F1"
    assert b.incident.cells == ((5, 5), (6, 6))
    assert b.incident.reported_by == ((5, 5), (6, 6))
    assert b.incident.first_seen_ns == 100
    assert c.incident.id == "F2"
    assert book.at((6, 6)) == b.incident
    assert book.burning() == {(5, 5), (6, 6), (9, 5)}


def test_a_cell_between_two_fires_merges_them_into_the_older() -> None:
    book = IncidentBook()
    book.add(alert(5, 5, 100))
    book.add(alert(7, 5, 50))  # older by its stamp, but filed second
    merged = book.add(alert(6, 5, 300))
    assert [i.id for i in merged.absorbed] == ["F1"]
    assert merged.incident.id == "F2"
    assert set(merged.incident.cells) == {(5, 5), (6, 5), (7, 5)}
    assert merged.incident.first_seen_ns == 50
    assert merged.incident.first_seen_sim_s == 50 / 1e9
    assert [i.id for i in book.live()] == ["F2"]


def test_a_merge_of_two_large_fires_holds_each_cell_once_in_order() -> None:
    # Two fronts of 3,000 cells each, a row apart, then the cell that joins them.
    book = IncidentBook()
    west = [(x, 0) for x in range(3000)]
    east = [(x, 2) for x in range(3000)]
    for i, (x, y) in enumerate(west):
        book.add(alert(x, y, 100 + i))
    for i, (x, y) in enumerate(east):
        book.add(alert(x, y, 10_000 + i))
    merged = book.add(alert(3000, 1, 20_000))  # next to both ends
    assert [i.id for i in merged.absorbed] == ["F2"]
    joined = merged.incident
    assert joined.cells == (*west, *east, (3000, 1))  # the keeper's, the absorbed, the new
    assert joined.reported_by == joined.cells
    assert [i.id for i in book.live()] == ["F1"]
    assert book.at((5, 2)) == joined


def test_a_pumped_fire_reported_again_moves_each_cell_back_once() -> None:
    # Checked after pumping: every cell is a suspect; those that still burn come back, in
    # another order and some twice, and each leaves the suspects for the cells once.
    book = IncidentBook()
    row = [(x, 0) for x in range(40)]
    for i, (x, y) in enumerate(row):
        book.add(alert(x, y, 100 + i))
    book.start_check("F1", now_ns=1_000)
    back = [row[i] for i in (7, 3, 30, 3, 12, 7, 39, 0)]
    for i, (x, y) in enumerate(back):
        book.add(alert(x, y, 2_000 + i))
    fire = book.get("F1")
    again = list(dict.fromkeys(back))
    assert fire.cells == fire.reported_by == tuple(again)
    assert fire.suspect == tuple(c for c in row if c not in again)
    assert book.at((3, 0)) == book.at((5, 0)) == fire


def test_a_merge_keeps_the_fire_a_vehicle_is_already_on() -> None:
    book = IncidentBook()
    book.add(alert(5, 5, 100))
    book.add(alert(7, 5, 200))
    book.move("F2", S.ASSIGNED, vehicle=3)
    merged = book.add(alert(6, 5, 300))
    assert merged.incident.id == "F2"
    assert merged.incident.vehicle == 3
    assert merged.incident.state is S.ASSIGNED


def test_the_life_cycle_refuses_illegal_moves() -> None:
    book = IncidentBook()
    book.add(alert(1, 1))
    with pytest.raises(IncidentStateError, match="cannot go from new to extinguishing"):
        book.move("F1", S.EXTINGUISHING)
    for state in (S.ASSIGNED, S.EN_ROUTE, S.EXTINGUISHING, S.NEW, S.ASSIGNED):
        book.move("F1", state, **({"vehicle": 1} if state is not S.NEW else {}))
    assert book.get("F1").vehicle == 1
    book.move("F1", S.UNREACHABLE, reason="walled off")
    assert book.get("F1").vehicle is None  # back in the pool: no vehicle committed
    for state in (S.ASSIGNED, S.EN_ROUTE, S.EXTINGUISHING, S.OUT):
        book.move("F1", state, **({"vehicle": 2} if state is S.ASSIGNED else {}))
    assert book.get("F1").vehicle == 2  # the vehicle that put it out
    with pytest.raises(IncidentStateError, match="cannot go from out to new"):
        book.move("F1", S.NEW)
    with pytest.raises(IncidentStateError, match="no such incident"):
        book.move("F9", S.ASSIGNED)


def test_an_out_fire_does_not_grow_a_neighbour_is_a_new_fire() -> None:
    book = IncidentBook()
    book.add(alert(1, 1))
    for state in (S.ASSIGNED, S.EN_ROUTE, S.EXTINGUISHING, S.OUT):
        book.move("F1", state)
    assert book.at((1, 1)) is None
    assert book.add(alert(2, 2)).incident.id == "F2"


def test_the_book_payload_matches_its_schema() -> None:
    book = IncidentBook()
    book.add(alert(1, 1))
    book.add(alert(8, 8))
    book.move("F2", S.UNREACHABLE, reason="walled off")
    data = encode("gcs/incidents", book.payload(123))  # validates
    assert b'"reason":"walled off"' in data


def test_incidents_are_published_on_change_and_a_repeat_is_acknowledged_again() -> None:
    grid = Grid.from_ascii("\n".join(["." * 10] * 10), georef=Georef(cell_size_m=2.0))

    async def scenario() -> None:
        # The vehicle is held so the incidents stay new and nothing else changes them.
        rover = FakeRover(sysid=1, grid=grid, cell=(0, 0))
        async with running_gcs({"fake:1": rover}, grid, incidents_period_s=60.0) as h:
            assert (await h.query("hold"))["result"] == {"auto_dispatch": False}
            h.alert(5, 5)
            await h.until(lambda: h.incident("F1"))
            h.alert(6, 5)
            await h.until(lambda: h.incident("F1")["cells"] == [[5, 5], [6, 5]])
            assert h.incident("F1")["reported_by"] == [[5, 5], [6, 5]]
            assert h.incident("F1")["state"] == "new"
            seen = len(h.incidents)
            await asyncio.sleep(1.5)
            h.alert(5, 5, seq=1)  # a node that missed the acknowledgement repeats
            await h.until(lambda: len(h.incidents) > seen)
            assert h.gcs.intake.counts["duplicate"] == 1
            assert len(h.gcs.book) == 1

    asyncio.run(scenario())


def test_two_fires_that_grow_together_keep_one_vehicle_the_other_is_freed() -> None:
    grid = Grid.from_ascii("\n".join(["." * 30] * 5), georef=Georef(cell_size_m=4.0))

    async def scenario() -> None:
        west = FakeRover(sysid=1, grid=grid, cell=(0, 2), speedup=2.0)
        east = FakeRover(sysid=2, grid=grid, cell=(29, 2), speedup=2.0)
        async with running_gcs({"fake:1": west, "fake:2": east}, grid) as h:
            h.alert(12, 2)
            await h.until(lambda: h.incident("F1") and h.incident("F1")["vehicle"] == 1)
            h.alert(16, 2)
            await h.until(lambda: h.incident("F2") and h.incident("F2")["vehicle"] == 2)
            h.alert(14, 2)  # not adjacent to either; then the cells between join them
            await h.until(lambda: h.incident("F3"))
            h.alert(13, 2)
            h.alert(15, 2)
            await h.until(lambda: len(h.incidents[-1]["incidents"]) == 1)
            (merged,) = h.incidents[-1]["incidents"]
            assert merged["id"] == "F1"
            assert merged["vehicle"] == 1
            assert sorted(map(tuple, merged["cells"])) == [(x, 2) for x in range(12, 17)]
            # Freed, with no other fire: home, by a planned path (a mission, not RTL).
            await h.until(lambda: east.uploads and east.cell() == (29, 2))
            assert "rtl" not in west.commands

    asyncio.run(scenario())


def _connected(cells: set[tuple[int, int]]) -> bool:
    start = next(iter(cells))
    seen, todo = {start}, [start]
    while todo:
        x, y = todo.pop()
        for n in ((x + dx, y + dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1)):
            if n in cells and n not in seen:
                seen.add(n)
                todo.append(n)
    return seen == cells


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 9), st.integers(0, 9)), max_size=40, unique=True))
def test_incidents_are_exactly_the_clusters_of_burning_cells(cells: list[tuple[int, int]]) -> None:
    book = IncidentBook()
    for n, (x, y) in enumerate(cells):
        book.add(alert(x, y, stamp_ns=100 + n))
    live = book.live()
    assert sorted(c for i in live for c in i.cells) == sorted(cells)  # each cell once
    for incident in live:
        assert _connected(set(incident.cells))
        assert set(incident.reported_by) == set(incident.cells)
    for a, b in itertools.combinations(live, 2):  # no two fires touch
        assert all(max(abs(p[0] - q[0]), abs(p[1] - q[1])) > 1 for p in a.cells for q in b.cells)
