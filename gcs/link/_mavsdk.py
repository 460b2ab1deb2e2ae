"""Mission transfers through MAVSDK's ``mission_raw`` plugin: the reference implementation
(``fireline mission upload --via mavsdk``) and the benchmark's baseline.

MAVSDK 4 is a ctypes binding to the C++ library; its blocking calls already run in the default
executor (``run_in_executor``), so this module only translates connection strings, items and
errors. Items go out exactly as Fireline would send them (:class:`missions.ItemInt`), with
``current`` set on item 0, which MAVSDK insists on (``CURRENT_INVALID`` otherwise).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from types import TracebackType
from typing import Any, Self

from gcs._errors import LinkError, MissionTransferError
from gcs.link._connection import parse_connection
from missions import ItemInt, MissionType


def mavsdk_url(connection: str) -> str:
    """A Fireline connection string in MAVSDK's spelling.

    >>> mavsdk_url("tcp:127.0.0.1:5760"), mavsdk_url("udpin:127.0.0.1:14550")
    ('tcpout://127.0.0.1:5760', 'udpin://127.0.0.1:14550')
    """
    c = parse_connection(connection)
    if c.kind == "serial":
        return f"serial://{c.device}:{c.baud}"
    scheme = {"tcp": "tcpout", "udpin": "udpin", "udpout": "udpout"}[c.kind]
    return f"{scheme}://{c.host}:{c.port}"


def _quiet(level: Any, message: str, file: str | None, line: int) -> bool:
    return True  # MAVSDK prints every debug line to stdout otherwise; its errors raise anyway


class MavsdkMissionRaw:
    """``async with MavsdkMissionRaw("tcp:127.0.0.1:5760") as m: await m.upload(items, kind)``."""

    def __init__(self, connection: str, *, timeout_s: float = 10.0) -> None:
        self.connection = connection
        self._url = mavsdk_url(connection)
        self._timeout_s = timeout_s
        self._mavsdk: Any = None
        self._plugin: Any = None

    async def __aenter__(self) -> Self:
        from mavsdk import log_subscribe
        from mavsdk.asyncio import ComponentType, Configuration, Mavsdk, MavsdkConnectionError
        from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync

        log_subscribe(_quiet)
        config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
        self._mavsdk = Mavsdk(config)
        try:
            await self._mavsdk.add_any_connection(self._url)
        except MavsdkConnectionError as exc:
            await self._close()
            raise LinkError(connection=self.connection, reason=f"MAVSDK: {exc}") from None
        system = await self._mavsdk.first_autopilot(timeout_s=self._timeout_s)
        if system is None:
            await self._close()
            raise LinkError(
                connection=self.connection,
                reason=f"MAVSDK found no autopilot within {self._timeout_s:g} s",
            )
        self._plugin = MissionRawAsync(system)
        return self

    async def __aexit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        await self._close()

    async def _close(self) -> None:
        if self._plugin is not None:
            self._plugin.destroy()
            self._plugin = None
        if self._mavsdk is not None:
            mavsdk, self._mavsdk = self._mavsdk, None
            await mavsdk.__aexit__(None, None, None)

    def _error(self, exc: Any, operation: str, kind: MissionType) -> MissionTransferError:
        return MissionTransferError(
            operation=operation,
            result=exc.result.name,
            mission_type=kind.name.lower(),
            detail="via MAVSDK mission_raw",
        )

    async def upload(self, items: Sequence[ItemInt], kind: MissionType) -> None:
        from mavsdk.asyncio.plugins.mission_raw import MissionItem, MissionRawError

        raw = [
            MissionItem(**{**dataclasses.asdict(it), "current": int(it.seq == 0)}) for it in items
        ]
        call = {
            MissionType.MISSION: self._plugin.upload_mission,
            MissionType.FENCE: self._plugin.upload_geofence,
            MissionType.RALLY: self._plugin.upload_rally_points,
        }[kind]
        try:
            await call(raw)
        except MissionRawError as exc:
            raise self._error(exc, "upload", kind) from None

    async def download(self, kind: MissionType) -> list[ItemInt]:
        from mavsdk.asyncio.plugins.mission_raw import MissionRawError

        call = {
            MissionType.MISSION: self._plugin.download_mission,
            MissionType.FENCE: self._plugin.download_geofence,
            MissionType.RALLY: self._plugin.download_rallypoints,
        }[kind]
        try:
            got = await call()
        except MissionRawError as exc:
            raise self._error(exc, "download", kind) from None
        fields = [f.name for f in dataclasses.fields(ItemInt)]
        return [ItemInt(**{name: getattr(it, name) for name in fields}) for it in got]

    async def clear(self) -> None:
        """MAVSDK clears the mission, fence and rally together (MAV_MISSION_TYPE_ALL)."""
        from mavsdk.asyncio.plugins.mission_raw import MissionRawError

        try:
            await self._plugin.clear_mission()
        except MissionRawError as exc:
            raise self._error(exc, "clear", MissionType.MISSION) from None
