"""Dispatch: vehicles go by planned path cost, not straight-line distance; several fires take
several vehicles; an unreachable fire is reported with its reason."""

from __future__ import annotations

import asyncio
import itertools
import logging
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs._dispatch import (
    Assignment,
    DispatchProblem,
    NoApproach,
    approach,
    approach_or_reason,
    dispatch,
    nearest_by_path_cost,
    planning_grid,
    region,
)
from missions import latlon_to_cell
from planners import Cell, Georef, Grid, Path, UnknownPlannerError
from tests.gcs._gcscore_harness import running_gcs
from tests.gcs._gcscore_rover import FakeRover

# A wall along y = 5 from x = 0 to 39, open only at x = 40: the two sides are close as the
# crow flies and far by road.
WALL = "\n".join(
    ["." * 41] * 3 + ["#" * 40 + "."] + ["." * 41] * 5  # rows y = 8, 7, 6 | 5 | 4 .. 0
)


def straight_line(a: tuple[int, int], b: tuple[int, int]) -> float:
    return math.dist(a, b)


def test_the_nearer_vehicle_by_road_goes_not_the_nearer_as_the_crow_flies() -> None:
    grid = Grid.from_ascii(WALL)
    fire = (4, 7)
    vehicles = {1: (4, 3), 2: (16, 7)}  # 1 is 4 cells away through the wall, 2 is 12 by road
    assert min(vehicles, key=lambda s: straight_line(vehicles[s], fire)) == 1
    decision = dispatch(planning_grid(grid, {fire}), vehicles, {"F1": (fire,)})
    ((assignment, path),) = decision.assignments
    assert assignment == Assignment(sysid=2, incident="F1")
    assert path.cells[0] == (16, 7)
    assert max(abs(path.goal[0] - fire[0]), abs(path.goal[1] - fire[1])) == 1
    # Eleven cells west; entering the approach cell, next to the fire, costs ten.
    assert path.length_m == 11.0
    assert path.cost == 20.0
    assert decision.unreachable == {}


def test_two_fires_two_vehicles_each_takes_the_nearer_by_road() -> None:
    grid = Grid.from_ascii(WALL)
    fires = {"F1": ((4, 7),), "F2": ((8, 2),)}
    vehicles = {1: (4, 3), 2: (8, 7)}
    by_line = sorted(
        (straight_line(vehicles[s], fires[i][0]), s, i) for s in vehicles for i in fires
    )
    assert (by_line[0][1], by_line[0][2]) == (1, "F1")  # the crow would send 1 through the wall
    decision = dispatch(planning_grid(grid, {(4, 7), (8, 2)}), vehicles, fires)
    assert sorted((a.sysid, a.incident) for a, _ in decision.assignments) == [(1, "F2"), (2, "F1")]


def test_more_fires_than_vehicles_the_older_fire_wins_a_tie() -> None:
    problem = DispatchProblem.from_costs((1,), ("F1", "F2"), {(1, "F1"): 5.0, (1, "F2"): 5.0})
    assert nearest_by_path_cost(problem) == (Assignment(sysid=1, incident="F1"),)


def test_a_walled_in_fire_is_unreachable_with_a_reason() -> None:
    grid = Grid.from_ascii(
        """
        .........
        ..#####..
        ..#...#..
        ..#...#..
        ..#####..
        .........
        """.replace(" ", "").strip()
    )
    decision = dispatch(planning_grid(grid, {(4, 3)}), {1: (0, 0), 2: (8, 5)}, {"F1": ((4, 3),)})
    assert decision.assignments == ()
    assert "vehicle 1: no path from 0,0: the fire is walled off" in decision.unreachable["F1"]
    assert "vehicle 2:" in decision.unreachable["F1"]


def test_a_fire_with_no_free_cell_around_is_unreachable() -> None:
    grid = Grid.from_ascii("....\n....\n....")
    burning = {(x, y) for x in range(4) for y in range(3) if (x, y) != (0, 0)}
    found = approach(planning_grid(grid, burning), (0, 0), sorted(burning), planner="astar")
    # The vehicle stands next to the fire already: it need not move.
    assert not isinstance(found, NoApproach)
    assert found.cells == ((0, 0),)
    burning.add((0, 0))
    found = approach(planning_grid(grid, burning), (3, 3), [(1, 1)], planner="astar")
    assert isinstance(found, NoApproach)


def test_the_approach_goes_round_when_the_nearest_side_is_closed_off() -> None:
    # The fire at 5,5 sits in a wall; its west side is a closed pocket, its east side is open
    # by a gap at the top. The nearest approach cells (west) cannot be reached.
    grid = Grid.from_ascii(
        """
        ..........
        .....#....
        ...###....
        ...#.#....
        ...#......
        ...#.#....
        ...###....
        .....#....
        .....#....
        .....#....
        """.replace(" ", "").strip()
    )
    burning = {(5, 5)}
    pg = planning_grid(grid, burning)
    assert (4, 5) not in (region(pg, (0, 5)) or ())
    found = approach(pg, (0, 5), [(5, 5)], planner="astar")
    assert not isinstance(found, NoApproach)
    assert found.goal[0] == 6
    assert (5, 9) in found.cells  # through the gap at the top


def test_burning_cells_are_blocked_and_their_neighbours_costly() -> None:
    grid = Grid.from_ascii("\n".join(["." * 9] * 5))
    pg = planning_grid(grid, {(4, 2)}, {(0, 0)}, near_fire_cost=7.0)
    assert not pg.is_free((4, 2))
    assert not pg.is_free((0, 0))
    assert pg.cell_cost((3, 3)) == 7.0
    assert pg.cell_cost((2, 2)) == 1.0
    # A path past a fire keeps a cell away from it where it can.
    found = approach(planning_grid(grid, {(4, 0), (8, 2)}), (0, 2), [(8, 2)], planner="astar")
    assert not isinstance(found, NoApproach)
    assert all(abs(c[0] - 4) > 1 or c[1] > 1 for c in found.cells[:-1])


@pytest.mark.parametrize("planner", ["astar", "dijkstra"])
def test_any_planner_by_name_gives_the_same_optimal_cost(planner: str) -> None:
    grid = Grid.from_ascii(WALL)
    decision = dispatch(
        planning_grid(grid, {(4, 7)}), {2: (16, 7)}, {"F1": ((4, 7),)}, planner=planner
    )
    ((_, path),) = decision.assignments
    assert path.planner == planner
    assert path.cost == pytest.approx(20.0)


def test_an_unknown_planner_is_an_error_not_an_unreachable_fire() -> None:
    grid = Grid.from_ascii(WALL)
    with pytest.raises(UnknownPlannerError):
        dispatch(planning_grid(grid, {(4, 7)}), {2: (16, 7)}, {"F1": ((4, 7),)}, planner="nope")


def min_total_cost(problem: DispatchProblem) -> tuple[Assignment, ...]:
    """Another rule: the assignment with the least total path cost (exhaustive)."""
    best: tuple[float, tuple[Assignment, ...]] = (math.inf, ())
    for order in itertools.permutations(problem.vehicles):
        costs = {(s, i): problem.cost(s, i) for s, i in zip(order, problem.incidents, strict=False)}
        pairs = [p for p, c in costs.items() if c is not None]
        total = sum(costs[p] or 0.0 for p in pairs)
        key = (-len(pairs), total)
        if key < (-len(best[1]), best[0]):
            best = (total, tuple(Assignment(sysid=s, incident=i) for s, i in pairs))
    return best[1]


def test_the_rule_is_replaceable() -> None:
    # Greedy takes the cheapest pair first; a min-total rule may trade it for a better sum.
    problem = DispatchProblem.from_costs(
        (1, 2), ("F1", "F2"), {(1, "F1"): 1.0, (2, "F1"): 2.0, (1, "F2"): 3.0, (2, "F2"): 10.0}
    )
    assert {(a.sysid, a.incident) for a in nearest_by_path_cost(problem)} == {(1, "F1"), (2, "F2")}
    assert {(a.sysid, a.incident) for a in min_total_cost(problem)} == {(1, "F2"), (2, "F1")}
    # Vehicle 1 stands between two fires, vehicle 2 west of both: greedy gives 1 the older
    # fire and sends 2 round it; the min-total rule sends 1 east and 2 to the near fire.
    grid = Grid.from_ascii("\n".join(["." * 12] * 3))
    args = (
        planning_grid(grid, {(4, 1), (8, 1)}),
        {1: (6, 1), 2: (0, 1)},
        {"F1": ((4, 1),), "F2": ((8, 1),)},
    )
    greedy = dispatch(*args)
    assert {(a.sysid, a.incident) for a, _ in greedy.assignments} == {(1, "F1"), (2, "F2")}
    other = dispatch(*args, rule=min_total_cost)
    assert {(a.sysid, a.incident) for a, _ in other.assignments} == {(1, "F2"), (2, "F1")}


GEO = Georef(origin_lat_deg=-35.36, origin_lon_deg=149.16, cell_size_m=4.0)


def test_ground_control_sends_two_vehicles_to_two_fires_by_road() -> None:
    grid = Grid.from_ascii(WALL, georef=GEO)

    async def scenario() -> None:
        rovers = {
            "fake:1": FakeRover(sysid=1, grid=grid, cell=(4, 3), speedup=60.0),
            "fake:2": FakeRover(sysid=2, grid=grid, cell=(8, 7), speedup=60.0),
        }
        async with running_gcs(rovers, grid, extinguish_s=1.0) as h:
            await h.query("hold")  # both alerts first, then one decision
            h.alert(4, 7)
            h.alert(8, 2)
            await h.until(lambda: len(h.gcs.book) == 2)
            await h.query("resume")
            await h.until(
                lambda: (
                    all(i["state"] == "out" for i in h.incidents[-1]["incidents"])
                    and len(h.incidents[-1]["incidents"]) == 2
                ),
                20,
            )
            by_cell = {tuple(i["cells"][0]): i["vehicle"] for i in h.incidents[-1]["incidents"]}
            assert by_cell == {(4, 7): 2, (8, 2): 1}
            # Neither vehicle went through the wall.
            for rover in rovers.values():
                assert all(c[1] != 5 or c[0] == 40 for c in rover.driven_cells)

    asyncio.run(scenario())


def test_a_vehicle_done_with_one_fire_takes_the_next_before_going_home() -> None:
    grid = Grid.from_ascii("\n".join(["." * 30] * 6), georef=GEO)

    async def scenario() -> None:
        rover = FakeRover(sysid=1, grid=grid, cell=(0, 0), speedup=60.0)
        async with running_gcs({"fake:1": rover}, grid, extinguish_s=2.0) as h:
            h.alert(10, 3)
            await h.until(lambda: h.incident("F1") and h.incident("F1")["state"] == "en_route")
            h.alert(25, 3)
            await h.until(lambda: h.incident("F2"))
            assert h.incident("F2")["state"] == "new"  # the only vehicle is busy
            await h.until(lambda: h.incident("F2")["state"] == "out", 20)
            assert h.incident("F1")["state"] == "out"
            off = rover.commands.index("pump off")
            assert "rtl" not in rover.commands[: off + 3]
            fire = [u for _, u in rover.uploads if any(i.command == 19 for i in u)]
            assert len(fire) == 2
            assert rover.uploads[1][1] == fire[1]  # no way home in between
            # The second mission starts where the first fire was, not at home.
            start = rover.uploads[1][1][0]
            x, y = latlon_to_cell(GEO, start.lat_deg, start.lon_deg)
            assert max(abs(x - 10), abs(y - 3)) == 1
            # Home only when no fire is left, by a planned path.
            await h.until(lambda: rover.cell() == (0, 0), 20)

    asyncio.run(scenario())


@settings(max_examples=200, deadline=None)
@given(
    st.integers(1, 4).flatmap(
        lambda nv: st.integers(1, 4).flatmap(
            lambda ni: st.tuples(
                st.just(nv),
                st.just(ni),
                st.lists(st.one_of(st.none(), st.integers(1, 20).map(float)),
                         min_size=nv * ni, max_size=nv * ni),
                st.lists(st.floats(0.0, 1.0), min_size=nv * ni, max_size=nv * ni),
            )
        )
    )
)  # fmt: skip
def test_lazy_greedy_equals_greedy_over_every_pair(case: tuple) -> None:
    nv, ni, costs, shrink = case
    vehicles = tuple(range(1, nv + 1))
    incidents = tuple(f"F{i}" for i in range(1, ni + 1))
    pairs = [(s, i) for s in vehicles for i in incidents]
    known = {p: c for p, c in zip(pairs, costs, strict=True) if c is not None}

    def cost(s: int, i: str) -> float | None:
        return known.get((s, i))

    factor = dict(zip(pairs, shrink, strict=True))
    lazy = DispatchProblem(
        vehicles=vehicles,
        incidents=incidents,
        cost=cost,
        lower_bound=lambda s, i: known.get((s, i), 1.0) * factor[(s, i)],
    )
    # The reference: sort every pair by (cost, age, sysid) and take greedily.
    age = {i: n for n, i in enumerate(incidents)}
    expected, tv, ti = [], set(), set()
    for _cost, _, s, i in sorted((c, age[i], s, i) for (s, i), c in known.items()):
        if s not in tv and i not in ti:
            tv.add(s)
            ti.add(i)
            expected.append(Assignment(sysid=s, incident=i))
    assert nearest_by_path_cost(lazy) == tuple(expected)


def test_a_far_vehicle_is_not_planned_when_a_near_one_wins() -> None:
    grid = Grid.from_ascii("\n".join(["." * 60] * 5))
    decision = dispatch(planning_grid(grid, {(10, 2)}), {1: (5, 2), 2: (55, 2)},
                        {"F1": ((10, 2),)})  # fmt: skip
    ((assignment, path),) = decision.assignments
    assert assignment.sysid == 1
    assert path.cost < 40  # below vehicle 2's lower bound (44 cells): 2 was never planned


def test_an_unreachable_fire_is_reported_and_not_retried_until_something_changes(
    caplog: pytest.LogCaptureFixture,
) -> None:
    caplog.set_level(logging.DEBUG, logger="gcs")
    grid = Grid.from_ascii(
        """
        ..........
        ..#####...
        ..#...#...
        ..#...#...
        ..#####...
        ..........
        """.replace(" ", "").strip(),
        georef=GEO,
    )
    asked: list[tuple[str, ...]] = []

    def counting(problem: DispatchProblem) -> tuple[Assignment, ...]:
        asked.append(problem.incidents)
        return nearest_by_path_cost(problem)

    async def scenario() -> None:
        rover = FakeRover(sysid=1, grid=grid, cell=(0, 0))
        async with running_gcs({"fake:1": rover}, grid, rule=counting) as h:
            h.alert(4, 3)
            await h.until(lambda: h.incident("F1") and h.incident("F1")["state"] == "unreachable")
            assert "walled off" in h.incident("F1")["reason"]
            tries = len(asked)
            await asyncio.sleep(2.5)  # two ticks of the decision loop
            assert len(asked) == tries
            assert rover.uploads == []
            await h.query("replan")  # the operator asks again: one more try
            await h.until(lambda: len(asked) == tries + 1)
            await asyncio.sleep(1.2)
            assert len(asked) == tries + 1
            assert h.gcs.book.get("F1").state.value == "unreachable"

    asyncio.run(scenario())
    # Said once at warning level, when it became so; the second look only in the debug log.
    said = [r for r in caplog.records if "F1 unreachable" in r.getMessage()]
    assert [r.levelno for r in said] == [logging.WARNING]
    assert any("F1 still unreachable" in r.getMessage() for r in caplog.records)


def test_a_pocket_next_to_the_fire_is_skipped_on_a_large_map() -> None:
    # The fire's nearest free neighbour (west) is a one-cell pocket; the vehicle's region is
    # large, so the pocket is recognised without a failing search.
    grid = Grid.from_ascii("\n".join(["." * 300] * 300))
    pocket = (149, 150)
    walls = [(148, 149), (148, 150), (148, 151), (149, 149), (149, 151)]
    fire = (150, 150)
    pg = planning_grid(grid.with_blocked(walls), {fire, (150, 149), (150, 151)})
    assert region(pg, pocket) == {pocket}
    found = approach(pg, (100, 150), [fire], planner="astar")
    assert not isinstance(found, NoApproach)
    assert found.goal != pocket
    assert max(abs(found.goal[0] - fire[0]), abs(found.goal[1] - fire[1])) == 1


def test_a_planner_that_refuses_makes_the_fire_unreachable_with_its_words(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from planners import PLANNERS, PlannerSpec, UnsupportedGridError

    def refuse(grid: Grid, start: object, goal: object, **_: object) -> Path:
        raise UnsupportedGridError(planner="uniform-only", reason="it always refuses")

    monkeypatch.setitem(
        PLANNERS,
        "uniform-only",
        PlannerSpec(name="uniform-only", summary="test", optimal=False, run=refuse),
    )
    grid = Grid.from_ascii("\n".join(["." * 12] * 4), georef=GEO)

    async def scenario() -> None:
        rover = FakeRover(sysid=1, grid=grid, cell=(0, 0))
        async with running_gcs({"fake:1": rover}, grid, planner="uniform-only") as h:
            h.alert(8, 2)
            await h.until(lambda: h.incident("F1") and h.incident("F1")["state"] == "unreachable")
            assert "always refuses" in h.incident("F1")["reason"]
            reply = await h.query("dispatch", {"vehicle": 1, "incident": "F1"})
            assert reply["error"]["code"] == "no_path"
            assert (await h.query("status"))["ok"]

    asyncio.run(scenario())


def test_a_uniform_only_planner_gets_the_map_without_fire_costs(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from planners import PLANNERS, PlannerSpec, UnsupportedGridError, astar

    def uniform_only(grid: Grid, start: Cell, goal: Cell, *, moves: object, **_: object) -> Path:
        if not grid.uniform:
            raise UnsupportedGridError(planner="uniform-only", reason="weighted cells")
        return astar(grid, start, goal, moves=moves)  # type: ignore[arg-type]

    monkeypatch.setitem(
        PLANNERS,
        "uniform-only",
        PlannerSpec(name="uniform-only", summary="test", optimal=True, run=uniform_only),
    )
    grid = planning_grid(Grid.from_ascii("\n".join(["." * 12] * 4)), {(8, 2)})
    found = approach_or_reason(grid, (0, 2), [(8, 2)], planner="uniform-only")
    assert not isinstance(found, NoApproach)
    assert found.goal == (7, 2)
