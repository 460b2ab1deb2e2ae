"""The fire-response sequence: upload, verify, AUTO, arm, start, follow, return, report.

It runs against any :class:`gcs.VehicleControl`, so ground control's dispatcher and the
``fireline mission upload --start`` command share it. The pump is switched by the mission
itself (the ``DO_SET_RELAY``/``DO_SET_SERVO`` items ``missions.fire_response_mission`` puts at
the fire), so the vehicle runs it on time even if the link drops; the sequence reports what it
saw.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from gcs._vehicle import ItemReached, StateChanged, StatusText, VehicleControl
from missions import DRIVEN, Cmd, MissionItem, MissionType

ProgressCallback = Callable[[int, int], None]
"""Called with (the last item reached, the index of the mission's last item)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class ResponseReport:
    """What happened. ``completed`` means the last driven item was reached (or the vehicle
    ended the mission by leaving AUTO after reaching it)."""

    sysid: int
    items: int
    reached: tuple[int, ...]
    completed: bool
    returned: bool
    upload_s: float
    drive_s: float
    statustexts: tuple[str, ...]
    end_reason: str


def last_driven(items: Sequence[MissionItem]) -> int:
    """The seq of the last item the vehicle drives to (MISSION_ITEM_REACHED comes only for
    those), or 0 when the mission drives nowhere.

    >>> from missions import MissionItem, Cmd
    >>> last_driven([MissionItem(command=Cmd.NAV_WAYPOINT)] * 3
    ...             + [MissionItem(command=Cmd.DO_SET_RELAY)])
    2
    """
    seqs = [seq for seq, item in enumerate(items) if item.command in DRIVEN]
    return max(seqs, default=0)


async def respond_to_fire(
    vehicle: VehicleControl,
    items: Sequence[MissionItem],
    *,
    fence: Sequence[MissionItem] = (),
    rally: Sequence[MissionItem] = (),
    arm_deadline_s: float = 60.0,
    drive_timeout_s: float | None = None,
    return_home: bool = True,
    on_progress: ProgressCallback | None = None,
    on_statustext: Callable[[str], None] | None = None,
) -> ResponseReport:
    """Run one fire response on ``vehicle`` and report it.

    ``items`` is the whole mission list as sent (for ArduPilot, item 0 is home). ``fence`` and
    ``rally``, when given, are uploaded first. Every upload is verified by reading it back.
    Then AUTO, arm (retried while the vehicle says its position estimate is not ready, up to
    ``arm_deadline_s``), start, and follow MISSION_ITEM_REACHED until the last driven item;
    then, with ``return_home``, RTL unless the mission ends in RTL itself.

    Raises
    ------
    MissionTransferError, CommandError, LinkError
        The step that failed, with what the vehicle answered; ``TimeoutError`` if the mission
        does not finish within ``drive_timeout_s``.
    """
    loop = asyncio.get_running_loop()
    texts: list[str] = []
    began = loop.time()
    for kind, part in ((MissionType.FENCE, fence), (MissionType.RALLY, rally)):
        if part:
            await vehicle.upload(part, kind)
    await vehicle.upload(items, MissionType.MISSION)
    uploaded = loop.time()
    last = last_driven(items)
    reached: list[int] = []
    end_reason = "the last item was reached"
    await vehicle.set_mode("AUTO")
    # Subscribed once in AUTO: every later mode change is the vehicle leaving it, and the
    # STATUSTEXTs of arming are still seen.
    events = vehicle.events()
    try:
        await vehicle.arm(deadline_s=arm_deadline_s)
        await vehicle.start_mission()
        started = loop.time()
        left_auto = False
        async with asyncio.timeout(drive_timeout_s):
            async for event in events:
                if isinstance(event, StatusText):
                    texts.append(event.text)
                    if on_statustext is not None:
                        on_statustext(event.text)
                elif isinstance(event, ItemReached):
                    reached.append(event.seq)
                    if on_progress is not None:
                        on_progress(event.seq, last)
                    if event.seq >= last:
                        break
                elif isinstance(event, StateChanged) and event.state.mode != "AUTO":
                    # Rover holds at the end of a mission (or an operator took over).
                    left_auto = True
                    end_reason = f"the vehicle left AUTO for {event.state.mode}"
                    break
    finally:
        if hasattr(events, "aclose"):
            await events.aclose()
    completed = bool(reached) and max(reached) >= last
    if left_auto and completed:
        end_reason = "the last item was reached"
    returned = False
    ends_home = bool(items) and items[-1].command == Cmd.NAV_RETURN_TO_LAUNCH
    if return_home and completed and not ends_home:
        await vehicle.return_to_launch()
        returned = True
    return ResponseReport(
        sysid=vehicle.state.sysid,
        items=len(items),
        reached=tuple(reached),
        completed=completed,
        returned=returned or (completed and ends_home),
        upload_s=uploaded - began,
        drive_s=loop.time() - started,
        statustexts=tuple(texts),
        end_reason=end_reason,
    )
