"""The result every planner returns, and the check it passes before it is returned."""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

from planners._errors import InvalidPathError
from planners._grid import Cell, Grid
from planners._moves import Metric, Moves, step_cost


@dataclass(frozen=True, slots=True, kw_only=True)
class Path:
    """A planned path from ``cells[0]`` (the start) to ``cells[-1]`` (the goal).

    ``cost`` is in the planner's metric; ``length_m`` is the Euclidean length driven through
    the cell centres, in metres; ``expanded`` counts the cells the search took off its open
    list (a planner that does not search reports the cells it examined).
    """

    cells: tuple[Cell, ...]
    cost: float
    length_m: float
    hops: int
    expanded: int
    planner: str
    metric: Metric = "octile"

    @property
    def start(self) -> Cell:
        return self.cells[0]

    @property
    def goal(self) -> Cell:
        return self.cells[-1]


def path_cost(grid: Grid, cells: Sequence[Cell], metric: Metric) -> float:
    return math.fsum(step_cost(grid, a, b, metric) for a, b in itertools.pairwise(cells))


def polyline_length_m(grid: Grid, cells: Sequence[Cell]) -> float:
    total = math.fsum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in itertools.pairwise(cells))
    return total * grid.resolution_m


def validate_cells(
    grid: Grid, cells: Sequence[Cell], start: Cell, goal: Cell, moves: Moves, planner: str
) -> None:
    """Raise :class:`InvalidPathError` unless ``cells`` is a legal move-by-move path."""
    if not cells:
        raise InvalidPathError(planner=planner, reason="the path is empty")
    if tuple(cells[0]) != tuple(start):
        raise InvalidPathError(
            planner=planner, reason=f"starts at {cells[0]}, not {start}", index=0
        )
    if tuple(cells[-1]) != tuple(goal):
        raise InvalidPathError(
            planner=planner, reason=f"ends at {cells[-1]}, not {goal}", index=len(cells) - 1
        )
    if not grid.is_free(cells[0]):
        raise InvalidPathError(planner=planner, reason=f"{cells[0]} is blocked", index=0)
    for i, (a, b) in enumerate(itertools.pairwise(cells), start=1):
        if not moves.allowed(grid, a, b):
            why = "is blocked or off the grid" if not grid.is_free(b) else "is not one legal move"
            raise InvalidPathError(planner=planner, reason=f"{a} -> {b} {why}", index=i)


def make_path(
    grid: Grid,
    cells: Sequence[Cell],
    *,
    start: Cell,
    goal: Cell,
    moves: Moves,
    metric: Metric,
    planner: str,
    expanded: int,
) -> Path:
    """Validate ``cells`` and wrap them in a :class:`Path` with its cost and length."""
    cells = tuple((int(x), int(y)) for x, y in cells)
    validate_cells(grid, cells, start, goal, moves, planner)
    return Path(
        cells=cells,
        cost=path_cost(grid, cells, metric),
        length_m=polyline_length_m(grid, cells),
        hops=len(cells) - 1,
        expanded=expanded,
        planner=planner,
        metric=metric,
    )
