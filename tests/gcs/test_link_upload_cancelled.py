"""An upload the vehicle cancelled is started over, and the ERROR the vehicle then sends for the
item it had given up waiting for does not fail the new upload.

Seen at forest scale (10x, a loaded machine): a starved rover timed out on an item that was on
its way, sent OPERATION_CANCELLED, then answered that item with ERROR ("not receiving"); the
ERROR reached the upload the link had just started over, which failed "after 0 items", three
times running, and the vehicle lost its fire.
"""

from __future__ import annotations

import asyncio
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as m

from gcs.link import FakeLink, MavlinkVehicle
from missions import Cmd, MissionItem
from tests.gcs._link_vehicle import SimVehicle, on_fake_link

OPERATION_CANCELLED, ERROR = 15, 1


class GivesUpOnce(SimVehicle):
    """Cancels its first upload as item ``at`` arrives (it had just timed out), and answers
    that item with ERROR once the ground station has already started over."""

    def __init__(self, at: int) -> None:
        super().__init__()
        self.at = at
        self.gave_up = False
        self.stale_error_pending = False

    def _on_mission_item_int(self, msg: Any) -> None:
        if not self.gave_up and self._rx is not None and msg.seq == self.at:
            self.gave_up = True
            self.send(
                m.MAVLink_mission_ack_message(255, 190, OPERATION_CANCELLED, msg.mission_type)
            )
            self._rx = None
            self.stale_error_pending = True
            return
        super()._on_mission_item_int(msg)

    def _on_mission_count(self, msg: Any) -> None:
        if self.stale_error_pending:
            self.stale_error_pending = False
            # The stale item, read just before the new count: not receiving, so ERROR.
            self.send(m.MAVLink_mission_ack_message(255, 190, ERROR, msg.mission_type))
        super()._on_mission_count(msg)


def waypoints(n: int) -> list[MissionItem]:
    return [
        MissionItem(command=Cmd.NAV_WAYPOINT, lat_deg=-35.36 + i * 1e-5, lon_deg=149.16, alt_m=5.0)
        for i in range(n)
    ]


def test_the_stale_error_after_a_cancel_does_not_fail_the_upload_started_over() -> None:
    async def main() -> None:
        sim = GivesUpOnce(at=3)
        ground, end = FakeLink.pair()
        async with on_fake_link(sim, end), MavlinkVehicle(ground) as vehicle:
            await vehicle.wait_heartbeat(5.0)
            await vehicle.upload(waypoints(8))
        assert sim.gave_up and not sim.stale_error_pending  # the race happened
        assert [i.seq for i in sim.stores[0]] == list(range(8))

    asyncio.run(asyncio.wait_for(main(), 30))
