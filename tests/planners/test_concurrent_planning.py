"""Planning from two threads at once: the same answers as one thread, and the GIL let go.

Ground control plans on a worker thread while its event loop serves the links, and a second
planning call (a vehicle's way home, an operator's replan) can run meanwhile on the same
frozen Grid. The compiled searches release the GIL, so two of them really run at the same
time; each takes its own search arrays from the pool (``planners._fast.scratch``), and a race
on shared ones would show here as a different path, cost or expansion count.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np
import pytest

from planners import (
    Grid,
    Moves,
    NoPathError,
    _fast,
    fast_astar,
    jps,
    jps_plus,
    one_to_many,
    plan,
    thetastar,
)

Cell = tuple[int, int]


def _grid(n: int, seed: int, density: float = 0.25) -> Grid:
    occupied = np.random.default_rng(seed).random((n, n)) < density
    return Grid.from_occupancy(occupied)


def _free_cells(grid: Grid, rng: np.random.Generator, k: int) -> list[Cell]:
    free = np.argwhere(~grid.blocked)
    picks = free[rng.choice(len(free), k, replace=False)]
    return [(int(x), int(y)) for y, x in picks]


def _answer(fn: Callable[[], Any]) -> Any:
    """What a query answers, as comparable values (a missing path is an answer too)."""
    try:
        r = fn()
    except NoPathError as exc:
        return ("no path", exc.expanded)
    if isinstance(r, _fast.ManyPaths):
        return (r.costs, tuple(None if p is None else p.cells for p in r.paths), r.expanded)
    return (r.cells, r.cost, r.expanded, r.planner)


def _queries(grid: Grid, weighted: Grid, rng: np.random.Generator) -> list[Callable[[], Any]]:
    """Every compiled planner that takes a scratch, both diagonal rules, random endpoints."""
    qs: list[Callable[[], Any]] = []
    cut, no_cut = Moves(corner_cutting=True), Moves(corner_cutting=False)
    cells = _free_cells(grid, rng, 200)
    wcells = _free_cells(weighted, rng, 60)
    for i in range(0, 160, 2):
        a, b = cells[i], cells[i + 1]
        moves = cut if i % 4 else no_cut
        qs.append(partial(jps, grid, a, b, moves=moves))
        qs.append(partial(fast_astar, grid, a, b, moves=moves))
        qs.append(partial(jps_plus, grid, a, b))
        qs.append(partial(plan, grid, a, b, corner_cutting=moves.corner_cutting))
    for i in range(0, 40, 4):
        src, targets = cells[160 + i], cells[161 + i : 164 + i]
        moves = cut if i % 8 else no_cut
        qs.append(partial(one_to_many, grid, src, targets, moves=moves))
        qs.append(partial(thetastar, grid, src, targets[0], moves=moves))
    for i in range(0, 60, 4):
        src, targets = wcells[i], wcells[i + 1 : i + 4]
        qs.append(partial(fast_astar, weighted, src, targets[0]))
        qs.append(partial(one_to_many, weighted, src, targets, toward_source=True))
    return qs


def test_two_threads_on_one_grid_get_exactly_what_one_thread_gets() -> None:
    grid = _grid(160, seed=7)
    costs = 1.0 + np.random.default_rng(8).integers(0, 4, size=(160, 160)).astype(float)
    weighted = grid.with_cost(costs)
    queries = _queries(grid, weighted, np.random.default_rng(9))
    alone = [_answer(q) for q in queries]
    assert sum(a[0] != "no path" for a in alone) > len(alone) // 2  # most queries find a path

    start = threading.Barrier(2)
    results: dict[str, list[Any]] = {}
    errors: list[BaseException] = []

    def worker(name: str, order: list[int]) -> None:
        try:
            start.wait(timeout=30)
            results[name] = [(i, _answer(queries[i])) for i in order]
        except BaseException as exc:  # handed to the test's thread below
            errors.append(exc)

    forward = list(range(len(queries)))
    # Each thread runs every query, in opposite orders, so the two overlap on every planner.
    # Daemons, so that a race that sends a search round a cycle of parents fails the test
    # instead of hanging it.
    threads = [
        threading.Thread(target=worker, args=("forward", forward), daemon=True),
        threading.Thread(target=worker, args=("backward", forward[::-1]), daemon=True),
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=60)
    assert not any(t.is_alive() for t in threads), "a planning thread never finished"
    assert not errors, errors
    for name in ("forward", "backward"):
        for i, answer in results[name]:
            assert answer == alone[i], (name, i)


def _watch(grid: Grid, plan_it: Callable[[], Any], marks: str, s: Cell, t: Cell) -> int:
    """How often another Python thread saw the search between its start and its goal.

    The thread reads the search's own arrays: the start closed in this generation and the
    goal not yet closed means the kernel is running. The search closes the start on its first
    expansion and the goal on its last, and it runs in one kernel call, so a thread held off
    by the GIL for the whole call could never see that state.
    """
    ws = _fast.workspace(grid)
    sc = _fast.Scratch(ws.blocked.shape[0])
    # Room for the JPS open list and path up front: the kernel is then called once, with no
    # return to Python to resume it.
    sc.heap_f = np.empty(1 << 20, dtype=np.float64)
    sc.heap_g = np.empty(1 << 20, dtype=np.float64)
    sc.heap_n = np.empty(1 << 20, dtype=np.int64)
    sc.path_buf = np.empty(1 << 16, dtype=np.int64)
    pool: OrderedDict[int, list[_fast.Scratch]] = OrderedDict({sc.n: [sc]})
    mp = pytest.MonkeyPatch()
    mp.setattr(_fast, "_POOL", pool)
    si, ti = ws.index(s), ws.index(t)
    marks_arr = getattr(sc, marks)
    jps_marks = marks == "stamp"  # open 2 gen, closed 2 gen + 1; else closed[v] == gen

    def closed_mark(gen: int) -> int:
        return 2 * gen + 1 if jps_marks else gen

    done = threading.Event()
    seen_running = [0]

    def watcher() -> None:
        while not done.is_set():
            gen = sc.gen
            shut = closed_mark(gen)
            if gen > 0 and marks_arr[si] == shut and marks_arr[ti] != shut:
                seen_running[0] += 1

    thread = threading.Thread(target=watcher)
    thread.start()
    try:
        path = plan_it()
    finally:
        done.set()
        thread.join(timeout=30)
        mp.undo()
    assert path.cells[0] == s and path.cells[-1] == t
    assert marks_arr[ti] == closed_mark(sc.gen)  # the watched arrays were the search's
    return seen_running[0]


@pytest.mark.parametrize("planner", ["jps", "astar-numba"])
def test_another_thread_runs_while_a_kernel_plans(planner: str) -> None:
    n = 1024
    occupied = np.random.default_rng(2026).random((n, n)) < 0.2
    occupied[0, 0] = occupied[-1, -1] = False
    grid = Grid.from_occupancy(occupied)
    s, t = (0, 0), (n - 1, n - 1)
    if planner == "jps":
        progress = _watch(grid, lambda: jps(grid, s, t), "stamp", s, t)
    else:
        weighted = grid.with_cost(np.full((n, n), 2.0))
        progress = _watch(weighted, lambda: fast_astar(weighted, s, t), "closed", s, t)
    assert progress > 0
