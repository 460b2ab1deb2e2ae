"""How a vehicle may move between cells, and what a move costs.

Two diagonal rules exist side by side: the thesis lets a diagonal move pass between two blocked
orthogonal neighbours (``corner_cutting=True``); the Moving AI benchmarks, and a real vehicle
with a body, need both orthogonal neighbours free (``corner_cutting=False``, the default).

Metrics: ``"octile"`` charges 1 per straight move and sqrt 2 per diagonal, each times the cost
of the cell entered; ``"hops"`` counts moves (the thesis's path cost) and ignores cell costs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from planners._grid import Cell, Grid

Metric = Literal["octile", "hops"]
METRICS: tuple[Metric, ...] = ("octile", "hops")
SQRT2 = math.sqrt(2.0)

# Orthogonal moves first, then diagonals, anticlockwise from east: the order in which every
# search meets neighbours, so equal-cost ties resolve the same way in every planner.
ORTHOGONAL: tuple[Cell, ...] = ((1, 0), (0, 1), (-1, 0), (0, -1))
DIAGONAL: tuple[Cell, ...] = ((1, 1), (-1, 1), (-1, -1), (1, -1))


@dataclass(frozen=True, slots=True, kw_only=True)
class Moves:
    """The move rule: 4 or 8 neighbours, and whether a diagonal may cut a corner."""

    connectivity: Literal[4, 8] = 8
    corner_cutting: bool = False

    def __post_init__(self) -> None:
        if self.connectivity not in (4, 8):
            raise ValueError(f"connectivity must be 4 or 8, got {self.connectivity}")

    @property
    def offsets(self) -> tuple[Cell, ...]:
        return ORTHOGONAL if self.connectivity == 4 else ORTHOGONAL + DIAGONAL

    def allowed(self, grid: Grid, a: Cell, b: Cell) -> bool:
        """True when one move takes a vehicle from free cell ``a`` to ``b``."""
        dx, dy = b[0] - a[0], b[1] - a[1]
        if max(abs(dx), abs(dy)) != 1 or not grid.is_free(b):
            return False
        if dx == 0 or dy == 0:
            return True
        if self.connectivity == 4:
            return False
        if self.corner_cutting:
            return True
        return grid.is_free((a[0] + dx, a[1])) and grid.is_free((a[0], a[1] + dy))


def check_metric(metric: str) -> Metric:
    if metric not in METRICS:
        raise ValueError(f"unknown metric {metric!r}; use one of {', '.join(METRICS)}")
    return metric


def step_cost(grid: Grid, a: Cell, b: Cell, metric: Metric) -> float:
    """The cost of the single move ``a -> b`` under ``metric``."""
    if metric == "hops":
        return 1.0
    base = SQRT2 if a[0] != b[0] and a[1] != b[1] else 1.0
    return base * grid.cell_cost(b)


def octile(a: Cell, b: Cell) -> float:
    """The octile distance in cells: the shortest 8-connected length on an empty grid."""
    dx, dy = abs(a[0] - b[0]), abs(a[1] - b[1])
    return max(dx, dy) + (SQRT2 - 1.0) * min(dx, dy)
