"""Bad planning requests from outside: goals off the grid, a start on an obstacle, a fire no
vehicle can reach, a map of one cell, a 10,000 x 10,000 map. Every planner answers with a path or
a typed PlanningError; a map too big for memory is refused before its cells are allocated."""

from __future__ import annotations

import resource
from pathlib import Path

import numpy as np
import pytest

from planners import (
    MAX_CELLS,
    BlockedCellError,
    Grid,
    MapFormatError,
    NoPathError,
    OutOfGridError,
    PlannerFailedError,
    plan,
    planner_names,
    read_map,
)

WALLED = Grid.from_ascii("....\n.###\n.#..\n.#..")  # (3, 0) is walled in
ONE = Grid.from_occupancy(np.zeros((1, 1), dtype=np.bool_))
# The thesis replicas stop on an assumption of their own (a goal in no quadrant, a chromosome
# with no room for a via point) rather than search: a typed refusal, not a wrong path.
REFUSES_ZERO_LENGTH = {"trigonometry", "genetic"}
HEURISTIC = {"trigonometry", "direction", "neural", "genetic", "line", "aco"}
# Compiled planners pay a one-off JIT compile; the pure-Python reference planners show the
# same errors from the same shared checks.
FAST = [n for n in planner_names() if n not in {"auto", "astar-numba", "jps", "dstarlite"}]


@pytest.mark.parametrize("name", FAST)
@pytest.mark.parametrize(
    ("start", "goal", "role"),
    [
        ((0, 0), (4, 0), "goal"),
        ((0, 0), (0, -1), "goal"),
        ((-1, 0), (0, 0), "start"),
        ((0, 99), (0, 0), "start"),
    ],
)
def test_cells_off_the_grid_are_named(
    name: str, start: tuple[int, int], goal: tuple[int, int], role: str
) -> None:
    with pytest.raises(OutOfGridError) as exc:
        plan(WALLED, start, goal, planner=name)
    assert exc.value.role == role and (exc.value.width, exc.value.height) == (4, 4)


@pytest.mark.parametrize("name", FAST)
def test_a_start_or_goal_on_an_obstacle_is_refused(name: str) -> None:
    with pytest.raises(BlockedCellError) as exc:
        plan(WALLED, (1, 1), (0, 0), planner=name)
    assert (exc.value.role, exc.value.cell) == ("start", (1, 1))
    with pytest.raises(BlockedCellError) as exc:
        plan(WALLED, (0, 0), (2, 2), planner=name)
    assert exc.value.role == "goal"


@pytest.mark.parametrize("name", FAST)
def test_an_unreachable_fire_is_no_path_not_a_wrong_one(name: str) -> None:
    expected = PlannerFailedError if name in HEURISTIC else NoPathError
    with pytest.raises(expected):
        plan(WALLED, (0, 0), (3, 0), planner=name)


@pytest.mark.parametrize("name", FAST)
def test_a_map_of_one_cell(name: str) -> None:
    if name in REFUSES_ZERO_LENGTH:
        with pytest.raises(PlannerFailedError):
            plan(ONE, (0, 0), (0, 0), planner=name)
        return
    assert plan(ONE, (0, 0), (0, 0), planner=name).cells == ((0, 0),)
    with pytest.raises(OutOfGridError):
        plan(ONE, (0, 0), (1, 0), planner=name)


def _rss_peak_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def test_a_ten_thousand_square_map_is_refused_before_allocation(tmp_path: Path) -> None:
    side = 10_000
    assert side * side > MAX_CELLS
    before = _rss_peak_mib()
    # np.zeros is lazily mapped: nothing is touched until the Grid would copy it.
    with pytest.raises(ValueError, match="more than the 50000000"):
        Grid.from_occupancy(np.zeros((side, side), dtype=np.bool_))
    with pytest.raises(ValueError, match="more than the"):
        Grid(occupied=np.zeros((side, side), dtype=np.bool_))
    # The same map as files: a Moving AI header and a .npy header are enough to refuse.
    movingai = tmp_path / "huge.map"
    movingai.write_text(f"type octile\nheight {side}\nwidth {side}\nmap\n....\n")
    with pytest.raises(MapFormatError, match="exceeds the 50000000 limit"):
        read_map(movingai)
    npy = tmp_path / "huge.npy"
    mm = np.lib.format.open_memmap(npy, mode="w+", dtype=np.bool_, shape=(side, side))
    del mm  # a sparse file: 100 MB on paper, nothing written
    with pytest.raises(MapFormatError, match="exceeds the 50000000 limit"):
        read_map(npy)
    assert _rss_peak_mib() - before < 50  # never loaded the 100 MB of cells


def test_a_large_map_within_the_limit_plans_within_memory() -> None:
    # 2,000 x 2,000 (4 M cells) with a wall: the exact planner every drill uses by default.
    occupied = np.zeros((2000, 2000), dtype=np.bool_)
    occupied[1000, 1:] = True
    grid = Grid.from_occupancy(occupied)
    before = _rss_peak_mib()
    path = plan(grid, (1999, 0), (1999, 1999), planner="jps+")
    assert path.cells[0] == (1999, 0) and path.cells[-1] == (1999, 1999)
    assert (0, 1000) in path.cells  # through the only gap
    assert _rss_peak_mib() - before < 600  # measured about 200 MiB of jump table and search
