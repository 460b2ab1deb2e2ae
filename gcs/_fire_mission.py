"""Fire-response missions for a planned path: the builders ground control can fly.

:class:`gcs.GroundControl` takes any :data:`MissionBuilder`. The default,
:func:`fire_response_builder`, is the ``missions`` package's fire response (speed, simplified
waypoints, pump on, the wait at the fire, pump off, the way back, RTL).
:func:`interim_fire_mission` is the bare alternative for a vehicle whose pump is not switched
by its mission: ground control runs the pump itself. Its mission:

- item 0: the vehicle's own cell (ArduPilot keeps item 0 as home and overwrites it, so it only
  has to be a valid position),
- one ``NAV_WAYPOINT`` per turning point of the path, ending on the approach cell. Only the
  cells where the path changes direction are kept: the straight legs between them are exactly
  the planned cells, so nothing is lost by dropping the cells in between,
- one ``NAV_LOITER_TIME`` on the approach cell for ``extinguish_s`` seconds: the vehicle waits
  there while ground control runs its pump (``MISSION_ITEM_REACHED`` of the last waypoint turns
  the pump on, that of the loiter turns it off and puts the incident out).

No RTL item: when a fire is out ground control sends the vehicle to the next fire, or home.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from missions import POSITIONAL, Cmd, Frame, MissionItem, cell_to_latlon, latlon_to_cell
from planners import Grid, Path

Cell = tuple[int, int]


@dataclass(frozen=True, slots=True, kw_only=True)
class PlannedMission:
    """The items to upload and how they map onto the planned path.

    ``waypoint_index[k]`` is the path index of item ``k`` for ``k <= arrive_seq``;
    ``arrive_seq`` is the last waypoint (the approach cell), ``done_seq`` the item whose
    completion means the fire is out.
    """

    items: tuple[MissionItem, ...]
    cells: tuple[Cell, ...]
    waypoint_index: tuple[int, ...]
    arrive_seq: int
    done_seq: int


MissionBuilder = Callable[[Grid, Path, Cell, float], PlannedMission]
"""``builder(grid, path, fire, extinguish_s)``: the mission that drives ``path`` (ending next
to the burning cell ``fire``) and waits ``extinguish_s`` there while the pump runs."""


def turning_points(cells: Sequence[Cell]) -> list[int]:
    """Indices of the cells where the path changes direction, with both ends.

    >>> turning_points([(0, 0), (1, 0), (2, 0), (3, 1), (4, 2)])
    [0, 2, 4]
    """
    if len(cells) <= 2:
        return list(range(len(cells)))
    keep = [0]
    for i in range(1, len(cells) - 1):
        a, b, c = cells[i - 1], cells[i], cells[i + 1]
        if (b[0] - a[0], b[1] - a[1]) != (c[0] - b[0], c[1] - b[1]):
            keep.append(i)
    keep.append(len(cells) - 1)
    return keep


def interim_fire_mission(grid: Grid, path: Path, fire: Cell, extinguish_s: float) -> PlannedMission:
    """Waypoints to the approach cell, then a loiter while the pump runs.

    ``fire`` is where the pump aims; this builder has no item for it (ground control runs the
    pump), a builder whose mission aims or checks the pump's reach uses it.

    >>> from planners import Grid, plan
    >>> g = Grid.from_ascii('''
    ... .....
    ... ''')
    >>> m = interim_fire_mission(g, plan(g, (0, 0), (3, 0)), (4, 0), 30.0)
    >>> [int(i.command) for i in m.items], m.arrive_seq, m.done_seq, m.waypoint_index
    ([16, 16, 19], 1, 2, (0, 3))
    """
    cells = path.cells
    index = turning_points(cells)
    if len(index) == 1:  # already on the approach cell: one waypoint where it stands
        index = [0, 0]

    def at(cell: Cell, command: int, param1: float = 0.0) -> MissionItem:
        lat, lon = cell_to_latlon(grid.georef, cell)
        return MissionItem(
            command=command,
            frame=Frame.GLOBAL_RELATIVE_ALT,
            param1=param1,
            lat_deg=lat,
            lon_deg=lon,
            alt_m=0.0,
        )

    items = [at(cells[i], Cmd.NAV_WAYPOINT) for i in index]
    items.append(at(cells[-1], Cmd.NAV_LOITER_TIME, extinguish_s))
    return fire_mission_from_items(grid, path, items)


def fire_mission_from_items(grid: Grid, path: Path, items: Sequence[MissionItem]) -> PlannedMission:
    """Read how an item list follows ``path``: where it arrives, where it is done.

    Any builder's list works (the ``missions`` package's puts speed and pump items in between):
    ``done_seq`` is the first ``NAV_LOITER_TIME`` (the wait at the fire), ``arrive_seq`` the
    last ``NAV_WAYPOINT`` before it, and each item up to there is placed on the path by the
    cell its position falls in (an item with no position stays where the previous one was).
    Item 0 is home, at the path's start.

    Raises
    ------
    ValueError
        When the list has no loiter at the fire, or no waypoint before it.

    >>> from planners import Grid, plan
    >>> g = Grid.from_ascii(".....")
    >>> p = plan(g, (0, 0), (3, 0))
    >>> wp = interim_fire_mission(g, p, (4, 0), 9.0).items
    >>> speed = MissionItem(command=Cmd.DO_CHANGE_SPEED, param2=2.0)
    >>> m = fire_mission_from_items(g, p, [wp[0], speed, *wp[1:]])
    >>> m.arrive_seq, m.done_seq, m.waypoint_index
    (2, 3, (0, 0, 3))
    """
    done = next((k for k, i in enumerate(items) if i.command == Cmd.NAV_LOITER_TIME), None)
    if done is None:
        raise ValueError("the mission has no NAV_LOITER_TIME to wait at the fire")
    arrive = max((k for k in range(1, done) if items[k].command == Cmd.NAV_WAYPOINT), default=0)
    if arrive == 0:
        raise ValueError("the mission has no NAV_WAYPOINT before its wait at the fire")
    where = {cell: k for k, cell in enumerate(path.cells)}
    index = [0]
    for item in items[1 : arrive + 1]:
        at = index[-1]
        if item.command in POSITIONAL:
            cell = latlon_to_cell(grid.georef, item.lat_deg, item.lon_deg)
            at = max(at, where.get(cell, at))
        index.append(at)
    return PlannedMission(
        items=tuple(items),
        cells=tuple(path.cells),
        waypoint_index=tuple(index),
        arrive_seq=arrive,
        done_seq=done,
    )


def fire_response_builder(
    grid: Grid, path: Path, fire: Cell, extinguish_s: float
) -> PlannedMission:
    """The mission ground control flies by default: the ``missions`` package's fire response.

    Speed, the waypoints of the simplified path, pump on, the wait at the fire, pump off, the
    path back and RTL at the base (ArduPilot's RTL drives straight home across anything in
    the way, so the mission retraces the planned cells first). The path ends next to the fire,
    so the pump must reach a diagonal neighbour: 1.5 cells.

    >>> from planners import Grid, plan
    >>> g = Grid.from_ascii('''
    ... .....
    ... ''')
    >>> m = fire_response_builder(g, plan(g, (0, 0), (3, 0)), (4, 0), 30.0)
    >>> Cmd(m.items[m.done_seq].command).name, Cmd(m.items[-1].command).name
    ('NAV_LOITER_TIME', 'NAV_RETURN_TO_LAUNCH')
    """
    from missions import VehicleProfile, fire_response_mission

    profile = VehicleProfile(
        extinguish_time_s=float(max(1, round(extinguish_s))),
        pump_reach_m=1.5 * grid.resolution_m,
    )
    built = fire_response_mission(grid, path, fire=fire, profile=profile)
    return fire_mission_from_items(grid, path, built.upload_items())
