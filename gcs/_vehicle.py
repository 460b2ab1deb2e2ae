"""What ground control needs from a vehicle, whatever link carries it.

The MAVLink link (``gcs.link``) implements :class:`VehicleControl`; the dispatcher and the
operator commands use only this surface, so they can be tested against any implementation and
never touch MAVLink themselves.
"""

from __future__ import annotations

from collections.abc import AsyncIterator, Sequence
from dataclasses import dataclass
from typing import Literal, Protocol

from missions import MissionItem, MissionType

LinkState = Literal["connecting", "ok", "lost"]


@dataclass(frozen=True, slots=True, kw_only=True)
class VehicleState:
    """A vehicle as ground control last heard it. ``None`` means not reported yet."""

    sysid: int
    link: LinkState = "connecting"
    mode: str = "UNKNOWN"
    armed: bool = False
    lat_deg: float | None = None
    lon_deg: float | None = None
    heading_deg: float | None = None
    speed_m_s: float | None = None
    battery_pct: float | None = None
    mission_seq: int | None = None
    mission_total: int | None = None
    last_heard_s: float | None = None  # the loop's monotonic clock


@dataclass(frozen=True, slots=True, kw_only=True)
class StatusText:
    sysid: int
    severity: int
    text: str


@dataclass(frozen=True, slots=True, kw_only=True)
class ItemReached:
    sysid: int
    seq: int


@dataclass(frozen=True, slots=True, kw_only=True)
class StateChanged:
    state: VehicleState


VehicleEvent = StatusText | ItemReached | StateChanged


class VehicleControl(Protocol):
    """An open link to one vehicle. Every method raises a :class:`gcs.GcsError` leaf on failure
    (``MissionTransferError`` with the MISSION_ACK result, ``CommandError`` with the
    MAV_RESULT), never returns a half-done result."""

    @property
    def state(self) -> VehicleState: ...

    async def upload(self, items: Sequence[MissionItem], mission_type: MissionType) -> None:
        """Upload and verify by reading back; done only when the vehicle's ACK arrived."""

    async def download(self, mission_type: MissionType) -> list[MissionItem]: ...

    async def clear(self, mission_type: MissionType) -> None: ...

    async def set_current(self, seq: int) -> None: ...

    async def set_mode(self, mode: str) -> None:
        """ArduPilot Rover mode name (``"AUTO"``, ``"HOLD"``, ``"RTL"``, ``"GUIDED"``...);
        confirmed by the next HEARTBEAT, as on the real autopilot."""

    async def arm(self, *, deadline_s: float = 60.0) -> None:
        """Arm, retrying while the vehicle refuses for a transient reason (position estimate
        not ready) until ``deadline_s``."""

    async def disarm(self) -> None: ...

    async def start_mission(self) -> None: ...

    async def return_to_launch(self) -> None: ...

    async def set_pump(self, on: bool) -> None: ...

    def events(self) -> AsyncIterator[VehicleEvent]:
        """Status texts, items reached and state changes, as they arrive; the iterator cleans
        up when the caller stops."""
        ...
