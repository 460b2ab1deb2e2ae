"""The comparison's scenario sets and its arithmetic."""

from __future__ import annotations

import itertools
from collections import Counter

import numpy as np
import pytest

from planners import PLANNERS, NoPathError, PlannerSpec, UnknownPlannerError, astar, plan
from planners._compare import (
    CATEGORIES,
    ch10_phase_i,
    ch10_phase_ii,
    goal_category,
    run_compare,
    scenario_queries,
    thesis_protocol,
)
from planners._grid import Grid
from planners._mapfiles import Scenario
from planners._moves import Moves


def test_protocol_sizes_runs_and_no_replicated_input() -> None:
    qs = thesis_protocol(0, tables=False)
    assert Counter(q.group for q in qs) == {"5x5": 50, "10x10": 75, "20x20": 100}
    keys = {(q.group, q.start, q.goal, q.grid.blocked.tobytes()) for q in qs}
    assert len(keys) == len(qs)


def test_protocol_is_seeded() -> None:
    a = thesis_protocol(3, ((10, 20),), tables=False)
    b = thesis_protocol(3, ((10, 20),), tables=False)
    c = thesis_protocol(4, ((10, 20),), tables=False)
    assert [(q.start, q.goal, q.grid.blocked.tobytes()) for q in a] == [
        (q.start, q.goal, q.grid.blocked.tobytes()) for q in b
    ]
    assert [q.goal for q in a] != [q.goal for q in c]


def test_protocol_covers_quadrants_axes_actors_obstacles_and_walled_actors() -> None:
    qs = thesis_protocol(0, ((20, 100),), tables=False)
    centre = [q for q in qs if q.start == (10, 10) and not q.kind.endswith("walled")]
    assert {goal_category(q.start, q.goal) for q in centre} == set(CATEGORIES)
    assert {q.start for q in qs} == {(10, 10), (0, 19), (0, 0)}
    counts = [q.obstacles for q in qs]
    assert min(counts) == 0
    assert max(counts) >= 100
    walled = [q for q in qs if q.kind.endswith("walled")]
    assert len(walled) == 10
    for q in walled:
        with pytest.raises(NoPathError):
            astar(q.grid, q.start, q.goal, moves=Moves(corner_cutting=True))
    # A third of the obstacles lie on the straight line to the goal (the path the thesis
    # obstructs), so the obstacle-free planners meet obstacles.
    from planners._thesis import line_cells

    on_line = sum(
        any(not q.grid.is_free(c) for c in line_cells(q.start, q.goal)[1:-1])
        for q in qs
        if q.obstacles >= 6 and not q.kind.endswith("walled")
    )
    assert on_line > 50


def test_ch10_obstacle_sets() -> None:
    assert ch10_phase_i() == [
        [],
        [(3, 4)],
        [(3, 4), (4, 5)],
        [(3, 4), (4, 5), (5, 6)],
        [(3, 4), (4, 5), (5, 6), (6, 7)],
    ]
    assert ch10_phase_ii()[-1] == [(3, 4), (4, 5), (5, 5), (4, 6), (6, 5)]
    assert [len(s) for s in ch10_phase_ii()] == [2, 3, 4, 5]


def ticking_clock() -> object:
    counter = itertools.count()
    return lambda: float(next(counter))


def test_report_arithmetic_with_an_injected_clock() -> None:
    qs = thesis_protocol(0, ((5, 12),), tables=True)
    report = run_compare(qs, ["astar", "direction", "line", "genetic"], clock=ticking_clock())  # type: ignore[arg-type]
    assert report.groups() == ["5x5", "table-10.4.1", "table-10.4.2"]
    by = {(s.group, s.planner): s for s in report.summaries}
    a = by[("5x5", "astar")]
    assert (a.success_rate, a.mean_hops_ratio, a.worst_hops_ratio, a.mean_octile_ratio) == (
        1.0,
        1.0,
        1.0,
        1.0,
    )
    assert a.queries == 12
    assert a.failures == {"no-path": a.queries - a.solvable}
    # Every call takes one tick of the fake clock.
    assert all(s.median_time_ms == 1000.0 and s.time_vs_astar == 1.0 for s in report.summaries)
    for s in report.summaries:
        assert s.successes + sum(s.failures.values()) == s.queries
        if s.mean_hops_ratio is not None:
            assert s.mean_hops_ratio >= 1.0
            assert s.worst_hops_ratio is not None
            assert s.worst_hops_ratio >= s.mean_hops_ratio
    assert report.fixed_ends == ("table-10.4.1", "table-10.4.2")
    t1 = [p for p in report.points if p.group == "table-10.4.1" and p.planner == "direction"]
    assert [p.mean_hops for p in t1] == [5, 6, 6, 6, 6]


def test_ratios_agree_with_plan() -> None:
    qs = thesis_protocol(2, ((10, 9),), tables=False)
    report = run_compare(qs, ["astar", "direction"])
    for r in report.runs:
        if r.planner == "direction" and r.found:
            q = qs[r.query]
            p = plan(q.grid, q.start, q.goal, planner="direction", corner_cutting=True)
            assert r.hops == p.hops


def test_every_registered_planner_is_compared(monkeypatch: pytest.MonkeyPatch) -> None:
    # Another branch adds optimal planners to PLANNERS; the comparison must just pick them up.
    spec = PLANNERS["dijkstra"]
    monkeypatch.setitem(
        PLANNERS,
        "dijkstra-twin",
        PlannerSpec(name="dijkstra-twin", summary="a test twin", optimal=True, run=spec.run),
    )
    report = run_compare(thesis_protocol(0, ((5, 3),), tables=False))
    assert "dijkstra-twin" in report.planners
    assert {s.planner for s in report.summaries} == set(PLANNERS)


def test_scenario_queries_and_bad_names() -> None:
    grid = Grid.from_occupancy(np.zeros((6, 6), dtype=bool))
    sc = [Scenario(bucket=0, map_name="m", start=(0, 0), goal=(5, 5), optimal_length=7.07)] * 3
    qs = scenario_queries(grid, sc, group="m", limit=2)
    assert len(qs) == 2
    with pytest.raises(UnknownPlannerError):
        run_compare(qs, ["nope"])
    with pytest.raises(ValueError, match="repeats"):
        run_compare(qs, ["astar"], repeats=0)


def test_in_scope_rate_leaves_out_assumption_failures() -> None:
    qs = thesis_protocol(0, ((10, 30),), tables=False)
    report = run_compare(qs, ["astar", "neural"])
    s = next(x for x in report.summaries if x.planner == "neural")
    solvable_assumption = sum(
        1 for r in report.runs if r.planner == "neural" and r.solvable and r.outcome == "assumption"
    )
    assert s.in_scope_rate == s.successes / (s.solvable - solvable_assumption)
    assert s.in_scope_rate >= s.success_rate
