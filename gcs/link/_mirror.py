"""Every MAVLink frame ground control sends or receives, mirrored on Zenoh for the recorder.

Keys: ``fireline/<site>/gcs/mavlink/<sysid>/rx`` and ``.../tx``; the payload is the raw frame,
exactly the bytes on the wire (a recorder decodes them with the same dialect). Vehicle state
goes on ``fireline/<site>/gcs/vehicles/<sysid>`` as the ``fireline.gcs.Vehicle`` JSON schema.
"""

from __future__ import annotations

from typing import Any

from gcs._vehicle import VehicleState
from gcs.link._vehicle_link import Direction
from logs import encode, key


class ZenohMirror:
    """A :data:`~gcs.link.FrameCallback` that puts each frame on Zenoh.

    ``session`` is an open Zenoh session (``logs.open_session``); publishers are declared once
    per key and undeclared by :meth:`close`.
    """

    def __init__(self, session: Any, *, site: str) -> None:
        self._session = session
        self._site = site
        self._publishers: dict[str, Any] = {}
        self._frame_publishers: dict[tuple[str, int], Any] = {}  # (direction, sysid)
        self.frames = 0

    def _publisher(self, suffix: str) -> Any:
        pub = self._publishers.get(suffix)
        if pub is None:
            pub = self._session.declare_publisher(key(self._site, suffix))
            self._publishers[suffix] = pub
        return pub

    def __call__(self, direction: Direction, sysid: int, data: bytes) -> None:
        # Called for every frame: ``put`` on a publisher declared once took 15 us of wall time
        # against 56 us for ``session.put`` on the key's string (cProfile of
        # benchmarks/link_receive.py, see BENCHMARKS.md "Receiving telemetry").
        pub = self._frame_publishers.get((direction, sysid))
        if pub is None:
            pub = self._frame_publishers[direction, sysid] = self._publisher(
                f"gcs/mavlink/{sysid}/{direction}"
            )
        pub.put(data)
        self.frames += 1

    def publish_state(self, state: VehicleState, *, stamp_ns: int) -> None:
        """Put ``state`` on ``gcs/vehicles/<sysid>`` (validated against its schema)."""
        suffix = f"gcs/vehicles/{state.sysid}"
        self._publisher(suffix).put(encode(suffix, vehicle_payload(state, stamp_ns=stamp_ns)))

    def close(self) -> None:
        """Undeclare the publishers (the session stays open). Safe to call twice."""
        for pub in self._publishers.values():
            pub.undeclare()
        self._publishers.clear()
        self._frame_publishers.clear()


def vehicle_payload(state: VehicleState, *, stamp_ns: int) -> dict[str, Any]:
    """``state`` as the ``fireline.gcs.Vehicle`` payload.

    >>> from gcs._vehicle import VehicleState
    >>> vehicle_payload(VehicleState(sysid=2, mode="AUTO"), stamp_ns=5)["mode"]
    'AUTO'
    """
    return {
        "version": 1,
        "sysid": state.sysid,
        "stamp_ns": stamp_ns,
        "link": state.link,
        "mode": state.mode,
        "armed": state.armed,
        "lat_deg": state.lat_deg,
        "lon_deg": state.lon_deg,
        "heading_deg": state.heading_deg,
        "speed_m_s": state.speed_m_s,
        "battery_pct": state.battery_pct,
        "mission_seq": state.mission_seq,
        "mission_total": state.mission_total,
    }
