"""A mission to and from the lists a vehicle holds, numbered the way its autopilot numbers them.

ArduPilot reserves item 0 of the mission list for home (whatever a ground station uploads there
is overwritten by the vehicle's home) and the mission proper starts at seq 1; PX4 keeps home out
of the list and starts at seq 0. QGroundControl models both the ArduPilot way and shifts on
upload to PX4 (``MissionManager``: "home is in sequence 0, remainder of items start at sequence
1", moving every ``DO_JUMP`` target down by one); so does this module. Fence and rally lists
carry no home on either autopilot.
"""

from __future__ import annotations

from collections.abc import Sequence

from missions._errors import MissionItemError
from missions._fence import fence_items, rally_items
from missions._items import Cmd, MissionItem, MissionType
from missions._mission import AUTOPILOTS, Autopilot, Home, Mission, home_item


def _shift_jumps(items: Sequence[MissionItem], by: int) -> list[MissionItem]:
    out = []
    for item in items:
        if item.command == Cmd.DO_JUMP:
            item = MissionItem(
                command=item.command,
                frame=item.frame,
                param1=item.param1 + by,
                param2=item.param2,
                param3=item.param3,
                param4=item.param4,
                lat_deg=item.lat_deg,
                lon_deg=item.lon_deg,
                alt_m=item.alt_m,
                autocontinue=item.autocontinue,
                mission_type=item.mission_type,
            )
        out.append(item)
    return out


def wire_items(
    mission: Mission, mission_type: MissionType, *, autopilot: Autopilot
) -> list[MissionItem]:
    """The list to upload for one mission type, numbered the way ``autopilot`` numbers it
    (``result[i]`` is sent as seq ``i``).

    For ArduPilot the mission list starts with home at seq 0; for PX4 it does not, and every
    ``DO_JUMP`` target moves down by one.

    >>> from missions import Frame
    >>> m = Mission(home=Home(lat_deg=1.0, lon_deg=2.0),
    ...             items=(MissionItem(command=Cmd.NAV_RETURN_TO_LAUNCH, frame=Frame.MISSION),))
    >>> [int(i.command) for i in wire_items(m, MissionType.MISSION, autopilot="ardupilot")]
    [16, 20]
    >>> [int(i.command) for i in wire_items(m, MissionType.MISSION, autopilot="px4")]
    [20]
    """
    if autopilot not in AUTOPILOTS:
        raise ValueError(f"unknown autopilot {autopilot!r}; use one of {', '.join(AUTOPILOTS)}")
    if mission_type == MissionType.FENCE:
        return fence_items(mission.fence)
    if mission_type == MissionType.RALLY:
        return rally_items(mission.rally)
    if autopilot == "px4":
        return _shift_jumps(mission.items, -1)
    if mission.home is None:
        raise MissionItemError(reason="an ArduPilot mission needs a home position for item 0")
    return [home_item(mission.home), *mission.items]


def mission_from_wire(
    items: Sequence[MissionItem], *, autopilot: Autopilot, home: Home | None = None
) -> Mission:
    """A downloaded mission list back to a :class:`Mission` (the inverse of
    :func:`wire_items`). ArduPilot's item 0 becomes ``home``; for PX4 pass the vehicle's home
    (from ``HOME_POSITION``) as ``home``."""
    if autopilot not in AUTOPILOTS:
        raise ValueError(f"unknown autopilot {autopilot!r}; use one of {', '.join(AUTOPILOTS)}")
    if autopilot == "px4":
        return Mission(home=home, items=tuple(_shift_jumps(items, +1)))
    if not items:
        return Mission(home=home)
    first = items[0]
    return Mission(
        home=Home(lat_deg=first.lat_deg, lon_deg=first.lon_deg, alt_m=first.alt_m),
        items=tuple(items[1:]),
    )
