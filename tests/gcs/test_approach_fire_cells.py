"""A vehicle is sent next to the fire its sensors show, not to the edge of their alert area: the
burning cells estimated from the alerts (``IncidentBook.fire``) are blocked and approached, the
rest of the alert area is costly (warm) and, on the way to that fire, passable."""

from __future__ import annotations

import asyncio
import time

import numpy as np

from gcs._alerts import Alert
from gcs._app import GcsConfig, GroundControl, _Tracked
from gcs._dispatch import FireMap, dispatch, planning_grid
from gcs._incidents import BurningArea, IncidentBook, IncidentState
from gcs._incidents import IncidentState as S
from planners import Cell, Georef, Grid, Path
from tests.gcs._gcscore_rover import FakeRover
from tests.gcs._sensor_alerts import SIZE, alert_area, block

GEO = Georef(origin_lat_deg=-35.36, origin_lon_deg=149.16, cell_size_m=10.0)


def _alert(cell: Cell, seq: int) -> Alert:
    now = time.time_ns()
    return Alert(cell=cell, seq=seq, stamp_ns=now, sim_s=0.0, temperature_c=95.0,
                 rule="threshold", via="test", received_ns=now)  # fmt: skip


def _chebyshev_to(cells: list[Cell], cell: Cell) -> int:
    return min(max(abs(cell[0] - x), abs(cell[1] - y)) for x, y in cells)


def test_the_vehicle_stops_next_to_the_burning_cells_and_aims_at_one() -> None:
    fire = block(29, 28, 3, 4)
    area = alert_area(fire)
    grid = Grid.from_ascii("\n".join(["." * SIZE] * SIZE), georef=GEO)
    config = GcsConfig(grid=grid, connections=("fake:1",))  # the default alert reach
    gcs = GroundControl(config, session=None)
    gcs.vehicles[1] = _Tracked(control=FakeRover(sysid=1, grid=grid, cell=(2, 30)),
                               connection="fake:1")  # fmt: skip
    for seq, cell in enumerate(sorted(area)):
        gcs._file(_alert(cell, seq), time.perf_counter_ns())
    (incident,) = gcs.book.live()
    estimate = gcs.book.fire(incident)
    # The estimate is the fire, give or take the cells next to it; the alert area reaches two
    # cells further out.
    assert {c for c in fire if c not in estimate} == set()
    assert max(_chebyshev_to(fire, c) for c in estimate) <= 1
    assert max(_chebyshev_to(fire, c) for c in area) == 2

    async def scenario() -> None:
        async with asyncio.TaskGroup() as tg:
            gcs._tg = tg
            await gcs._assign()
            await asyncio.sleep(0.05)
            for t in gcs.vehicles.values():
                if t.task is not None:
                    t.task.cancel()

    asyncio.run(scenario())
    mission = gcs.vehicles[1].mission
    assert mission is not None
    goal = mission.cells[-1]
    # Next to the fire, where the edge of the alert area lay three cells out (two cells of the
    # pump's reach spent on unburnt ground).
    assert goal not in fire and _chebyshev_to(fire, goal) == 1
    # The way in crossed the warm cells of the alert area; the pump aims at a burning cell.
    assert any(c in area for c in mission.cells)
    path = Path(cells=mission.cells, cost=0.0, length_m=0.0, hops=0, expanded=0, planner="test")
    assert gcs.book.burns(incident, gcs._aim(incident, path))


def test_the_way_goes_round_another_fire_s_alert_area_but_into_its_own() -> None:
    # Fire A sits between the vehicle and fire B, with room to pass it on either side. The
    # vehicle's path to B keeps out of A's alert area (warm, blocked on the uniform grid
    # unless it is the fire being approached) and ends inside B's.
    base = Grid.from_ascii("\n".join(["." * SIZE] * SIZE), georef=GEO)
    fire_a, fire_b = block(20, 28, 2, 2), block(40, 28, 2, 2)
    book = IncidentBook(size=(SIZE, SIZE))
    for seq, cell in enumerate(sorted(alert_area(fire_a)) + sorted(alert_area(fire_b))):
        book.add(_alert(cell, seq))
    a, b = sorted(book.live(), key=lambda i: i.cells[0])
    fm = FireMap(base)
    fm.update(book.burning(), set(), warm=book.alerting())
    decision = dispatch(fm.grid_later(), {1: (2, 29)}, {b.id: book.fire(b)}, planner="auto",
                        escape=fm.escape(), uniform=fm.uniform(), passable=fm.passable(),
                        warm={b.id: b.cells})  # fmt: skip
    ((_, path),) = decision.assignments
    assert not set(path.cells) & set(a.cells)
    assert path.goal in set(b.cells) and _chebyshev_to(fire_b, path.goal) <= 2


def test_a_fire_at_the_map_s_edge_is_estimated_up_to_the_edge() -> None:
    # No node stands off the map to alert: without the map's size the erosion ate the fire's
    # cells along the edge, and the vehicle was sent to stand on them.
    fire = block(0, 20, 3, 4)
    area = alert_area(fire)
    with_edge, without = BurningArea(size=(SIZE, SIZE)), BurningArea()
    with_edge.add(sorted(area))
    without.add(sorted(area))
    assert set(fire) <= set(with_edge.fire)
    assert max(_chebyshev_to(fire, c) for c in with_edge.fire) <= 1
    assert all(x >= 0 for x, _ in with_edge.fire)
    assert not {c for c in fire if c[0] == 0} & set(without.fire)


def test_a_young_fire_is_approached_by_its_alerts_until_a_cell_is_estimated() -> None:
    book = IncidentBook(size=(SIZE, SIZE))
    added = book.add(_alert((30, 30), 0))
    assert book.fire(added.incident) == ((30, 30),)
    assert book.burns(added.incident, (30, 30)) and not book.burns(added.incident, (31, 30))
    for seq, cell in enumerate(sorted(alert_area([(30, 30)])), start=1):
        added = book.add(_alert(cell, seq))
    assert book.fire(added.incident) == ((30, 30),)
    assert book.burns(added.incident, (30, 30)) and not book.burns(added.incident, (31, 30))


def test_the_map_kept_by_growth_is_the_map_taken_whole() -> None:
    # Ground control syncs its fire map from the book's growth while fires only spread, and
    # whole otherwise: the map must hold exactly the book's burning and alerting cells. Seeded
    # walks, most alerts in one corner so that whole reaches alert and a young fire gets its
    # first estimated cells (hypothesis's own lists rarely reached that).
    rng = np.random.default_rng(2026)
    grid = Grid.from_ascii("\n".join(["." * 20] * 15), georef=GEO)
    for _ in range(150):
        gcs = GroundControl(GcsConfig(grid=grid, connections=("fake:1",), alert_reach_cells=1.5),
                            session=None)  # fmt: skip
        for seq in range(int(rng.integers(10, 60))):
            live, r = gcs.book.live(), rng.random()
            if r < 0.5:
                gcs._file(_alert((int(rng.integers(0, 3)), int(rng.integers(0, 3))), seq), 0)
            elif r < 0.8:
                gcs._file(_alert((int(rng.integers(0, 20)), int(rng.integers(0, 15))), seq), 0)
            elif r < 0.9 and live and live[0].cells:
                gcs.book.start_check(live[0].id, now_ns=seq)
            elif live and live[-1].state is IncidentState.NEW:
                gcs.book.join(live[-1].id, 1, now_ns=seq)
                for state in (S.EN_ROUTE, S.EXTINGUISHING, S.OUT):
                    gcs.book.move(live[-1].id, state)
            gcs._sync_fire_map()
            assert gcs.fire_map.burning == gcs.book.burning()
            expected = planning_grid(grid, gcs.book.burning(), warm=gcs.book.alerting())
            got = gcs.fire_map.grid()
            assert np.array_equal(got.blocked, expected.blocked)
            assert got.cost is not None and expected.cost is not None
            assert np.array_equal(got.cost, expected.cost)


def test_the_pump_aims_next_to_its_approach_cell_when_the_fire_was_estimated_meanwhile() -> None:
    # A vehicle planned next to a young fire (its alert area: one cell) while the rest of the
    # alerts came in; by the time its mission is built the estimate has found the burning
    # cell two cells further on. The pump must still aim at a cell next to where it stands
    # (the mission builder refuses a fire out of reach, and the vehicle then never goes):
    # the alerting neighbour, not the estimated cell out of reach. Seen in the outcome
    # benchmark (s09, s18): a fire left to burn to the horizon.
    grid = Grid.from_ascii("\n".join(["." * 20] * 20), georef=GEO)
    gcs = GroundControl(GcsConfig(grid=grid, connections=("fake:1",), alert_reach_cells=1.5),
                        session=None)  # fmt: skip
    gcs._file(_alert((10, 10), 0), 0)
    (young,) = gcs.book.live()
    planned = gcs.book.fire(young)
    assert planned == ((10, 10),)
    path = Path(cells=((8, 10), (9, 10)), cost=1.0, length_m=10.0, hops=1, expanded=0,
                planner="test")  # fmt: skip
    for seq, cell in enumerate(block(11, 9, 3, 3), start=1):
        gcs._file(_alert(cell, seq), 0)
    (grown,) = gcs.book.live()
    assert gcs.book.fire(grown) == ((12, 10),)
    aim = gcs._aim(grown, path)
    assert max(abs(aim[0] - 9), abs(aim[1] - 10)) == 1 and aim in grown.cells
    mission = gcs._build(1, grown, path)
    assert mission is not None and 1 not in gcs._refused.get(grown.id, set())
