"""Initial attack in the assignment rule: a fire with no vehicle, when no idle vehicle can take
it, takes a busy vehicle from a fire that keeps another -- the one cheapest by road, never the
last one on a fire, never one re-pointed since it last pumped -- and no vehicle is ever moved
back and forth."""

from __future__ import annotations

import math

from gcs._dispatch import (
    Busy,
    DispatchProblem,
    dispatch,
    nearest_by_path_cost,
    planning_grid,
)
from planners import Grid

# A wall along y = 5 from x = 0 to 39, open only at x = 40; seven free rows above it.
WALL = "\n".join(["." * 41] * 7 + ["#" * 40 + "."] + ["." * 41] * 5)  # y = 12 .. 6 | 5 | 4 .. 0
OLD = tuple((x, y) for x in range(30, 33) for y in range(8, 11))  # the fire being fought
NEW = ((5, 8),)  # a new fire above the wall, at its west end


def picks(problem: DispatchProblem) -> list[tuple[int, str, str | None]]:
    return [(a.sysid, a.incident, a.repointed_from) for a in nearest_by_path_cost(problem)]


def test_never_the_last_vehicle_on_a_fire() -> None:
    costs = {(1, "F2"): 1.0, (2, "F2"): 5.0, (3, "F2"): 2.0}
    busy = {1: Busy(incident="F1", cell=(0, 0)), 2: Busy(incident="F1", cell=(0, 0)),
            3: Busy(incident="F3", cell=(0, 0))}  # fmt: skip
    # F1 has two vehicles, F3 one: F3's is never taken, however cheap.
    p = DispatchProblem.from_costs((), ("F1", "F2", "F3"), costs, busy=busy,
                                   crews={"F1": 2, "F3": 1})  # fmt: skip
    assert picks(p) == [(1, "F2", "F1")]
    # One vehicle on each fire: the new one waits.
    p = DispatchProblem.from_costs((), ("F1", "F2", "F3"), costs, busy={1: busy[1], 3: busy[3]},
                                   crews={"F1": 1, "F3": 1})  # fmt: skip
    assert picks(p) == []
    # A vehicle pumping (not offered) still counts on its fire: the other one may go.
    p = DispatchProblem.from_costs((), ("F1", "F2"), costs, busy={2: busy[2]},
                                   crews={"F1": 2})  # fmt: skip
    assert picks(p) == [(2, "F2", "F1")]


def test_two_new_fires_take_two_from_a_fire_of_three_but_one_from_a_fire_of_two() -> None:
    costs = {(s, i): float(s + (i == "F3")) for s in (1, 2, 3) for i in ("F2", "F3")}
    busy = {s: Busy(incident="F1", cell=(0, 0)) for s in (1, 2, 3)}
    three = DispatchProblem.from_costs((), ("F1", "F2", "F3"), costs, busy=busy,
                                       crews={"F1": 3})  # fmt: skip
    assert picks(three) == [(1, "F2", "F1"), (2, "F3", "F1")]
    two = DispatchProblem.from_costs((), ("F1", "F2", "F3"), costs, busy=busy,
                                     crews={"F1": 2})  # fmt: skip
    assert picks(two) == [(1, "F2", "F1")]  # the older fire first, at equal cost


def test_an_idle_vehicle_goes_first_and_a_busy_one_only_where_no_idle_one_reaches() -> None:
    busy = {1: Busy(incident="F1", cell=(0, 0)), 2: Busy(incident="F1", cell=(0, 0))}
    crews = {"F1": 2}
    # The idle vehicle 9 is dearer than the busy ones, and goes all the same.
    costs = {(9, "F2"): 50.0, (1, "F2"): 1.0, (2, "F2"): 2.0}
    p = DispatchProblem.from_costs((9,), ("F1", "F2"), costs, busy=busy, crews=crews)
    assert picks(p) == [(9, "F2", None)]
    # Vehicle 9 cannot reach F3 (walled off): a busy one goes there.
    costs |= {(1, "F3"): 3.0, (2, "F3"): 4.0}
    p = DispatchProblem.from_costs((9,), ("F1", "F2", "F3"), costs, busy=busy, crews=crews)
    assert picks(p) == [(9, "F2", None), (1, "F3", "F1")]


def test_the_busy_vehicle_nearest_by_road_goes_not_the_one_nearest_as_the_crow_flies() -> None:
    grid = planning_grid(Grid.from_ascii(WALL), {*OLD, *NEW})
    # Both drive to the old fire. Vehicle 1, below the wall, is 4 cells from the new fire as
    # the crow flies and about 75 by road (round the wall's east end); vehicle 2, above it, 15.
    busy = {1: Busy(incident="F1", cell=(5, 4)), 2: Busy(incident="F1", cell=(20, 9))}

    def crow(s: int) -> float:
        return min(math.dist(busy[s].cell, c) for c in NEW)

    assert min(busy, key=crow) == 1
    decision = dispatch(grid, {}, {"F1": OLD, "F2": NEW}, held={"F1": ((29, 9), (33, 9))},
                        slots={"F1": 0}, busy=busy, crews={"F1": 2})  # fmt: skip
    ((a, path),) = decision.assignments
    assert (a.sysid, a.incident, a.repointed_from) == (2, "F2", "F1")
    assert path.cells[0] == (20, 9) and max(abs(path.goal[0] - 5), abs(path.goal[1] - 8)) == 1
    assert not any(c[1] == 5 and c[0] != 40 for c in path.cells)  # not through the wall
    assert decision.unreachable == {}  # with no idle vehicle nothing is called unreachable


def test_no_vehicle_goes_back_and_forth() -> None:
    grid = planning_grid(Grid.from_ascii(WALL), {*OLD, *NEW})
    fires = {"F1": OLD, "F2": NEW}
    # The round after the re-pointing: vehicle 2 drives to F2, vehicle 1 is alone on F1, and F1
    # takes another vehicle again. Neither moves: each is the last on its fire.
    busy = {1: Busy(incident="F1", cell=(25, 9)),
            2: Busy(incident="F2", cell=(12, 9), repointed=True)}  # fmt: skip
    after = dispatch(grid, {}, fires, held={"F1": ((29, 9),)}, slots={"F1": 1}, busy=busy,
                     crews={"F1": 1, "F2": 1})  # fmt: skip
    assert after.assignments == ()
    # A third fire, and F2 now has a second vehicle (3, idle when it joined): the re-pointed
    # vehicle 2 stays on F2 although it is the nearer; 3 goes.
    third = ((8, 11),)
    grid = planning_grid(Grid.from_ascii(WALL), {*OLD, *NEW, *third})
    busy[3] = Busy(incident="F2", cell=(20, 11))
    later = dispatch(grid, {}, {**fires, "F3": third}, held={"F1": ((29, 9),), "F2": ((6, 9),)},
                     slots={"F1": 1, "F2": 0}, busy=busy,
                     crews={"F1": 1, "F2": 2})  # fmt: skip
    assert [(a.sysid, a.incident, a.repointed_from) for a, _ in later.assignments] == [
        (3, "F3", "F2")
    ]
    # Once vehicle 2 has pumped it may be re-pointed again, and, nearer, it is the one.
    busy[2] = Busy(incident="F2", cell=(12, 9))
    again = dispatch(grid, {}, {**fires, "F3": third}, held={"F1": ((29, 9),), "F2": ((6, 9),)},
                     slots={"F1": 1, "F2": 0}, busy=busy,
                     crews={"F1": 1, "F2": 2})  # fmt: skip
    assert [a.sysid for a, _ in again.assignments] == [2]
