"""When a vehicle's remaining path is cut, and where along its path the vehicle is.

A path is cut when a cell the vehicle has still to enter is blocked now (a fire spread onto
it, an obstacle was reported) or a diagonal step on it now passes a blocked corner. A fire that
only comes *near* the path makes it costlier, not impassable: the vehicle keeps its mission
rather than being stopped for a new one that may be no better. A vehicle that reports it is
blocked (a STATUSTEXT saying so) cuts its own path at the next cell ahead.

Everything here is a pure function; the ground-control process uploads the new mission over
the old one while the vehicle drives (no HOLD in between) and points it at the new first
waypoint.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

from planners import Grid, Moves, octile

Cell = tuple[int, int]

# What the simulated rover and ArduPilot's object avoidance say when they stop for an obstacle.
_BLOCKED_TEXT = re.compile(r"\b(blocked|obstacle|obstructed|stuck)\b", re.IGNORECASE)


@dataclass(frozen=True, slots=True, kw_only=True)
class Cut:
    """The first place the remaining path can no longer be driven."""

    index: int
    cell: Cell
    reason: str


def progress_index(
    cells: Sequence[Cell],
    waypoint_index: Sequence[int],
    mission_seq: int | None,
    vehicle_cell: Cell | None,
) -> int:
    """The index in ``cells`` the vehicle has reached (it has still to enter every later cell).

    ``waypoint_index[k]`` is the path index of mission item ``k`` (item 0 is the start);
    ``mission_seq`` is the item the vehicle is driving to. The vehicle is on the leg that ends
    there: its own cell on that leg, when known, places it exactly; otherwise it is at the leg's
    start, the conservative answer (the whole leg is checked).

    >>> progress_index([(0, 0), (1, 0), (2, 0), (3, 0)], [0, 3], 1, (2, 0))
    2
    >>> progress_index([(0, 0), (1, 0), (2, 0), (3, 0)], [0, 3], 1, None)
    0
    """
    if not waypoint_index:
        return 0
    seq = 1 if mission_seq is None else max(1, min(mission_seq, len(waypoint_index) - 1))
    lo = waypoint_index[seq - 1] if len(waypoint_index) > 1 else 0
    hi = waypoint_index[min(seq, len(waypoint_index) - 1)]
    if vehicle_cell is not None:
        leg = range(lo, hi + 1)
        best = min(leg, key=lambda i: (octile(cells[i], vehicle_cell), -i))
        if octile(cells[best], vehicle_cell) <= 1.5:
            return best
    return lo


def path_cut(
    grid: Grid,
    cells: Sequence[Cell],
    from_index: int,
    *,
    burning: set[Cell] | frozenset[Cell] = frozenset(),
    moves: Moves | None = None,
) -> Cut | None:
    """The first step after ``from_index`` that ``grid`` no longer allows, or None.

    ``grid`` is the current planning grid; ``burning`` only names the reason.

    >>> g = Grid.from_ascii('''
    ... ..#.
    ... ''')
    >>> path_cut(g, [(0, 0), (1, 0), (2, 0), (3, 0)], 0)
    Cut(index=2, cell=(2, 0), reason='cell 2,0 on the remaining path is blocked')
    >>> path_cut(g, [(0, 0), (1, 0), (2, 0), (3, 0)], 2) is None
    True
    """
    moves = moves or Moves()
    for i in range(max(0, from_index), len(cells) - 1):
        a, b = cells[i], cells[i + 1]
        if not grid.is_free(b):
            what = "burning" if b in burning else "blocked"
            return Cut(
                index=i + 1, cell=b, reason=f"cell {b[0]},{b[1]} on the remaining path is {what}"
            )
        if not moves.allowed(grid, a, b):
            return Cut(
                index=i + 1,
                cell=b,
                reason=f"the step {a[0]},{a[1]} -> {b[0]},{b[1]} now cuts a blocked corner",
            )
    return None


def reports_blocked(text: str) -> bool:
    """True when a vehicle's status text says it is stopped by an obstacle.

    >>> reports_blocked("Obstacle ahead, stopping"), reports_blocked("Mission: 3 WP")
    (True, False)
    """
    return _BLOCKED_TEXT.search(text) is not None


_BLOCKED_CELL = re.compile(r"\bat cell (\d+),(\d+)")


def reported_cell(text: str) -> Cell | None:
    """The cell a blocked vehicle names ("Obstacle ahead at cell 50,34: stopped"), if any.

    The simulated rover names the cell its range check found blocked; a vehicle that does not
    (ArduPilot's own texts) leaves ground control to take the next cell on its path.

    >>> reported_cell("Obstacle ahead at cell 50,34: stopped"), reported_cell("Obstacle ahead")
    ((50, 34), None)
    """
    found = _BLOCKED_CELL.search(text)
    return None if found is None else (int(found[1]), int(found[2]))


def cell_ahead(cells: Sequence[Cell], index: int) -> Cell | None:
    """The next cell the vehicle was to enter after ``index`` (None at the end of its path)."""
    return cells[index + 1] if index + 1 < len(cells) else None
