"""Errors raised by the planners.

The tree::

    PlanningError
     +-- OutOfGridError          a start or goal cell is not on the grid
     +-- BlockedCellError        a start or goal cell is an obstacle
     +-- NoPathError             no path exists (the thesis's walled-in actor)
     +-- UnknownPlannerError     no planner has that name
     +-- UnsupportedGridError    the planner cannot run on this grid (JPS on weighted cells)
     +-- PlannerFailedError      the algorithm gave up or produced something that is not a path
     +-- InvalidPathError        a path broke the move rule, hit an obstacle or has wrong ends
     +-- MapFormatError          a map or scenario file cannot be read

Every error carries the values that caused it, so a caller can act on it without parsing the
message.
"""

from __future__ import annotations

from collections.abc import Sequence

Cell = tuple[int, int]


class PlanningError(Exception):
    """Root of every error the planners raise."""


class OutOfGridError(PlanningError):
    def __init__(self, *, role: str, cell: Cell, width: int, height: int) -> None:
        self.role, self.cell, self.width, self.height = role, cell, width, height
        super().__init__(
            f"{role} {cell[0]},{cell[1]} is outside the {width} x {height} grid "
            f"(x must be 0..{width - 1}, y 0..{height - 1})"
        )


class BlockedCellError(PlanningError):
    def __init__(self, *, role: str, cell: Cell) -> None:
        self.role, self.cell = role, cell
        super().__init__(f"{role} {cell[0]},{cell[1]} is on a blocked cell")


class NoPathError(PlanningError):
    def __init__(self, *, start: Cell, goal: Cell, planner: str, expanded: int = 0) -> None:
        self.start, self.goal, self.planner, self.expanded = start, goal, planner, expanded
        super().__init__(
            f"no path from {start[0]},{start[1]} to {goal[0]},{goal[1]} ({planner}, "
            f"{expanded} cells searched): the goal is walled off"
        )


class UnknownPlannerError(PlanningError):
    def __init__(self, *, name: str, known: Sequence[str]) -> None:
        self.name, self.known = name, tuple(known)
        super().__init__(f"unknown planner {name!r}; known planners: {', '.join(self.known)}")


class UnsupportedGridError(PlanningError):
    def __init__(self, *, planner: str, reason: str) -> None:
        self.planner, self.reason = planner, reason
        super().__init__(f"{planner} cannot plan on this grid: {reason}")


class PlannerFailedError(PlanningError):
    """The algorithm ran as published and did not reach the goal.

    ``kind`` names the failure so comparisons can count them: ``"loop"``, ``"obstacle"``,
    ``"left-grid"``, ``"assumption"``, ``"no-convergence"``, ``"collision"``, ...
    """

    def __init__(self, *, planner: str, kind: str, detail: str) -> None:
        self.planner, self.kind, self.detail = planner, kind, detail
        super().__init__(f"{planner} failed ({kind}): {detail}")


class InvalidPathError(PlanningError):
    def __init__(self, *, planner: str, reason: str, index: int | None = None) -> None:
        self.planner, self.reason, self.index = planner, reason, index
        where = f" at step {index}" if index is not None else ""
        super().__init__(f"{planner} produced an invalid path{where}: {reason}")


class MapFormatError(PlanningError):
    def __init__(self, *, source: str, reason: str, line: int | None = None) -> None:
        self.source, self.reason, self.line = source, reason, line
        where = f" line {line}" if line is not None else ""
        super().__init__(f"{source}{where}: {reason}")
