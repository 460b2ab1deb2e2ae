"""An in-test vehicle behind ground control's ``VehicleControl`` surface.

It is honest about what ground control relies on: it stores the mission it is given and reads
it back, drives from item to item in a straight line at ``speed_m_s`` (time sped up by
``speedup``), reports ``MISSION_ITEM_REACHED`` as each navigation item completes, waits out a
``NAV_LOITER_TIME``, goes to HOLD at the end of its mission like ArduPilot Rover, drives home on
RTL, and stops with a status text in front of a cell of ``world_blocked`` (cells the test may
change while it drives). The MAVLink link itself is tested elsewhere (``gcs.link``); this lets
ground control's decisions be tested with real Zenoh and real time, without a simulator.
"""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import math
import time
from collections.abc import AsyncIterator, Callable, Sequence
from contextlib import asynccontextmanager
from typing import Any

from gcs._errors import CommandError, MissionTransferError
from gcs._vehicle import ItemReached, StateChanged, StatusText, VehicleEvent, VehicleState
from missions import Cmd, MissionItem, MissionType, cell_to_latlon, latlon_to_grid_m
from planners import Grid

NAV = {Cmd.NAV_WAYPOINT, Cmd.NAV_LOITER_TIME, Cmd.NAV_LOITER_UNLIM}
TICK_S = 0.01


def _latlon(grid: Grid, pos: tuple[float, float]) -> tuple[float, float]:
    from missions import grid_m_to_latlon

    return grid_m_to_latlon(grid.georef, pos[0], pos[1])


class FakeRover:
    def __init__(
        self,
        *,
        sysid: int,
        grid: Grid,
        cell: tuple[int, int],
        speed_m_s: float = 5.0,
        speedup: float = 20.0,
        world_blocked: set[tuple[int, int]] | None = None,
        refuse_upload: bool = False,
    ) -> None:
        self.grid, self.speed_m_s, self.speedup = grid, speed_m_s, speedup
        s = grid.resolution_m
        self.home = ((cell[0] + 0.5) * s, (cell[1] + 0.5) * s)
        self.pos = self.home
        self.world_blocked = world_blocked if world_blocked is not None else set()
        self.refuse_upload = refuse_upload
        lat, lon = cell_to_latlon(grid.georef, cell)
        self._state = VehicleState(
            sysid=sysid, link="ok", mode="HOLD", armed=False, lat_deg=lat, lon_deg=lon,
            battery_pct=100.0, last_heard_s=0.0,
        )  # fmt: skip
        self.mission: list[MissionItem] = []
        self.current = 0
        self.uploads: list[tuple[int, list[MissionItem]]] = []  # (perf_counter_ns at start, items)
        self.upload_started_ns: list[int] = []
        self.commands: list[str] = []
        self.pump_on = False
        self.reached: list[int] = []
        self.driven_cells: list[tuple[int, int]] = []
        self._loiter_left_s: float | None = None
        self._stopped_for: tuple[int, int] | None = None
        self._listeners: list[asyncio.Queue[VehicleEvent | None]] = []
        self._task: asyncio.Task[None] | None = None

    def blocked_text(self, cell: tuple[int, int]) -> str:
        """What it says when stopped: the simulated rover's words, naming the cell."""
        return f"Obstacle ahead at cell {cell[0]},{cell[1]}: stopped"

    # -- VehicleControl --------------------------------------------------------------------

    @property
    def state(self) -> VehicleState:
        return self._state

    async def upload(self, items: Sequence[MissionItem], mission_type: MissionType) -> None:
        self.upload_started_ns.append(time.perf_counter_ns())
        await asyncio.sleep(0.005)  # a real upload takes round trips
        if self.refuse_upload:
            raise MissionTransferError(operation="upload", result="NO_SPACE",
                                       mission_type=mission_type.name)  # fmt: skip
        self.uploads.append((self.upload_started_ns[-1], list(items)))
        self.mission = list(items)
        self._stopped_for = None
        self._loiter_left_s = None
        self._set(mission_total=len(items))

    async def download(self, mission_type: MissionType) -> list[MissionItem]:
        return list(self.mission)

    async def clear(self, mission_type: MissionType) -> None:
        self.mission = []

    async def set_current(self, seq: int) -> None:
        self.commands.append(f"set_current {seq}")
        self.current = seq
        self._stopped_for = None
        self._loiter_left_s = None
        self._set(mission_seq=seq)

    async def set_mode(self, mode: str) -> None:
        self.commands.append(f"mode {mode}")
        self._set(mode=mode)

    async def arm(self, *, deadline_s: float = 60.0) -> None:
        self.commands.append("arm")
        self._set(armed=True)

    async def disarm(self) -> None:
        self._set(armed=False)

    async def start_mission(self) -> None:
        if not self._state.armed or self._state.mode != "AUTO":
            raise CommandError(command="MISSION_START", result="DENIED", detail="not armed/AUTO")
        self.commands.append("start")
        self.current = 1
        self._set(mission_seq=1)

    async def return_to_launch(self) -> None:
        self.commands.append("rtl")
        self._set(mode="RTL")

    async def set_pump(self, on: bool) -> None:
        self.commands.append(f"pump {'on' if on else 'off'}")
        self.pump_on = on

    async def events(self) -> AsyncIterator[VehicleEvent]:
        queue: asyncio.Queue[VehicleEvent | None] = asyncio.Queue()
        self._listeners.append(queue)
        try:
            while (event := await queue.get()) is not None:
                yield event
        finally:
            self._listeners.remove(queue)

    def hang_up(self) -> None:
        """The link drops: every event stream ends, as a closed MAVLink link's would."""
        for q in self._listeners:
            q.put_nowait(None)

    # -- the simulation --------------------------------------------------------------------

    def cell(self) -> tuple[int, int]:
        s = self.grid.resolution_m
        return (math.floor(self.pos[0] / s), math.floor(self.pos[1] / s))

    def _emit(self, event: VehicleEvent | None) -> None:
        for q in self._listeners:
            q.put_nowait(event)

    def _set(self, **fields: Any) -> None:
        self._state = dataclasses.replace(self._state, **fields)
        self._emit(StateChanged(state=self._state))

    def _do_commands(self) -> None:
        # DO items run at once when the mission reaches them, with no ITEM_REACHED (as on
        # ArduPilot); RTL ends the mission.
        while 1 <= self.current < len(self.mission):
            item = self.mission[self.current]
            if item.command in NAV:
                return
            if item.command == Cmd.DO_SET_RELAY:
                self.pump_on = item.param2 > 0
            elif item.command == Cmd.NAV_RETURN_TO_LAUNCH:
                self.current = len(self.mission)
                self._set(mode="RTL", mission_seq=self.current - 1)
                return
            self.current += 1
            self._set(mission_seq=self.current)

    def _target(self) -> tuple[float, float] | None:
        if self._state.mode == "RTL":
            return self.home
        if self._state.mode != "AUTO" or not self._state.armed:
            return None
        self._do_commands()
        if self._state.mode == "RTL":
            return self.home
        if not 1 <= self.current < len(self.mission):
            return None
        item = self.mission[self.current]
        return latlon_to_grid_m(self.grid.georef, item.lat_deg, item.lon_deg)

    def _step(self, dt_s: float) -> None:
        target = self._target()
        if target is None:
            return
        if self._loiter_left_s is not None:
            self._loiter_left_s -= dt_s
            if self._loiter_left_s <= 0:
                self._loiter_left_s = None
                self._complete()
            return
        dx, dy = target[0] - self.pos[0], target[1] - self.pos[1]
        dist = math.hypot(dx, dy)
        step = self.speed_m_s * dt_s
        if dist <= step:
            nxt = target
        else:
            nxt = (self.pos[0] + dx / dist * step, self.pos[1] + dy / dist * step)
        s = self.grid.resolution_m
        ncell = (math.floor(nxt[0] / s), math.floor(nxt[1] / s))
        if ncell != self.cell() and (ncell in self.world_blocked or not self.grid.is_free(ncell)):
            if self._stopped_for != ncell:
                self._stopped_for = ncell
                self._emit(StatusText(sysid=self._state.sysid, severity=4,
                                      text=self.blocked_text(ncell)))  # fmt: skip
            return
        self.pos = nxt
        if not self.driven_cells or self.driven_cells[-1] != self.cell():
            self.driven_cells.append(self.cell())
        lat, lon = _latlon(self.grid, self.pos)
        self._state = dataclasses.replace(self._state, lat_deg=lat, lon_deg=lon)
        if nxt == target:
            if self._state.mode == "RTL":
                self._set(mode="HOLD")
                return
            item = self.mission[self.current]
            if item.command == Cmd.NAV_LOITER_TIME:
                self._loiter_left_s = item.param1
            else:
                self._complete()

    def _complete(self) -> None:
        self.reached.append(self.current)
        self._emit(ItemReached(sysid=self._state.sysid, seq=self.current))
        self.current += 1
        if self.current >= len(self.mission):
            self._set(mode="HOLD", mission_seq=self.current - 1)
        else:
            self._set(mission_seq=self.current)

    async def _drive(self) -> None:
        last_emit = 0.0
        while True:
            await asyncio.sleep(TICK_S)
            self._step(TICK_S * self.speedup)
            now = time.monotonic()
            if now - last_emit >= 0.05:
                last_emit = now
                self._emit(StateChanged(state=self._state))

    def start(self) -> None:
        """Start driving (the vehicle's own clock); idempotent."""
        if self._task is None:
            self._task = asyncio.get_running_loop().create_task(self._drive())

    async def stop(self) -> None:
        if self._task is not None:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._task
            self._task = None


def factory_for(
    rovers: dict[str, FakeRover], *, own: bool = True
) -> Callable[[str], contextlib.AbstractAsyncContextManager[FakeRover]]:
    """A ground-control vehicle factory serving these rovers by connection string.

    With ``own`` the rover runs only while ground control holds its link; without, the test
    runs it, so it drives on while ground control restarts.
    """

    @asynccontextmanager
    async def open_rover(connection: str) -> AsyncIterator[FakeRover]:
        rover = rovers[connection]
        rover.start()
        try:
            yield rover
        finally:
            if own:
                await rover.stop()

    return open_rover
