"""The single-goal JPS kernel (the default planner's first query) answers what the
many-target kernel answers, and resumes exactly when its open list or path buffer fills.

``kn.jps_kernel`` allocates nothing in compiled code (so the first call in a fresh process
compiles less); the caller grows its buffers and the search resumes. A bug there would give a
different path, or a wrong one, only on large searches, so they are forced here.
"""

from __future__ import annotations

import numpy as np
import pytest

from planners import Grid, Moves, NoPathError, _fast, astar, jps, one_to_many


def _free_pair(rng: np.random.Generator, occupied: np.ndarray) -> tuple[tuple[int, int], ...]:
    free = np.argwhere(~occupied)
    i, j = rng.choice(len(free), 2, replace=False)
    return (int(free[i][1]), int(free[i][0])), (int(free[j][1]), int(free[j][0]))


@pytest.mark.parametrize("cut", [False, True])
def test_single_goal_jps_matches_the_many_target_kernel_and_the_reference(cut: bool) -> None:
    rng = np.random.default_rng(11)
    moves = Moves(corner_cutting=cut)
    compared = 0
    for _ in range(120):
        w, h = (int(v) for v in rng.integers(2, 45, 2))
        occupied = rng.random((h, w)) < rng.uniform(0.0, 0.45)
        if np.count_nonzero(~occupied) < 2:
            continue
        grid = Grid.from_occupancy(occupied)
        start, goal = _free_pair(rng, occupied)
        many = one_to_many(grid, start, [goal], moves=moves)
        try:
            one = jps(grid, start, goal, moves=moves)
        except NoPathError:
            assert many.paths[0] is None
            continue
        ref = astar(grid, start, goal, moves=moves)
        assert many.paths[0] is not None
        assert one.cells == many.paths[0].cells
        assert one.expanded == many.expanded
        assert abs(one.cost - ref.cost) <= 1e-9
        compared += 1
    assert compared > 60


def test_a_search_that_outgrows_its_open_list_resumes_exactly(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    rng = np.random.default_rng(5)
    occupied = rng.random((220, 220)) < 0.3
    occupied[0, 0] = occupied[-1, -1] = False
    grid = Grid.from_occupancy(occupied)
    start, goal = (0, 0), (219, 219)
    # Searches this size keep under the first 1024 entries, so the open list starts small: in
    # the one scratch of an empty pool, which the next query takes again.
    monkeypatch.setattr(_fast, "_POOL", type(_fast._POOL)())
    with _fast.scratch(_fast.workspace(grid)) as sc:
        sc.heap_f = np.empty(16, dtype=np.float64)
        sc.heap_g = np.empty(16, dtype=np.float64)
        sc.heap_n = np.empty(16, dtype=np.int64)
    one = jps(grid, start, goal)
    assert sc.heap_f.shape[0] >= 128  # grown (and the search resumed) at least three times
    many = one_to_many(grid, start, [goal])
    assert many.paths[0] is not None
    assert one.cells == many.paths[0].cells and one.expanded == many.expanded
    assert abs(one.cost - astar(grid, start, goal).cost) <= 1e-9


def test_a_path_longer_than_the_path_buffer_is_returned_whole() -> None:
    # A serpentine: walls across every other row, each open at alternating ends, so the
    # path runs the full width 30 times (about 1800 cells, past the 1024-cell buffer).
    w, h = 60, 61
    occupied = np.zeros((h, w), dtype=bool)
    for r in range(1, h, 2):
        occupied[r, :] = True
        occupied[r, w - 1 if (r // 2) % 2 == 0 else 0] = False
    grid = Grid.from_occupancy(occupied)
    start, goal = (0, 0), (0, h - 1)
    one = jps(grid, start, goal)
    assert len(one.cells) > 1024
    assert one.cells[0] == start and one.cells[-1] == goal
    assert abs(one.cost - astar(grid, start, goal).cost) <= 1e-9
    again = jps(grid, start, goal)  # the grown buffer is kept and reused
    assert again.cells == one.cells
