"""A small MAVLink 2 client for the rover tests: a real TCP socket and pymavlink's parser.

Not pymavlink's ``mavutil``: it picks MAVLink 1 or 2 from an environment variable, and these
tests must speak MAVLink 2 without touching global state.
"""

from __future__ import annotations

import socket
import time
from collections import deque
from collections.abc import Callable, Iterable
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mav


class _SocketFile:
    """What pymavlink's ``MAVLink.send`` writes to (it numbers the frames as it sends)."""

    def __init__(self, sock: socket.socket) -> None:
        self.sock = sock

    def write(self, data: bytes) -> None:
        self.sock.sendall(data)


class Client:
    """One ground station on the rover's TCP port."""

    def __init__(self, port: int, *, sysid: int = 255, compid: int = 190) -> None:
        self.sock = socket.create_connection(("127.0.0.1", port), timeout=5)
        self.sock.settimeout(0.01)
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.mav = mav.MAVLink(_SocketFile(self.sock), srcSystem=sysid, srcComponent=compid)
        self.mav.robust_parsing = True
        self.pending: deque[Any] = deque()
        self.raw = bytearray()  # every byte received, for byte-level checks

    def close(self) -> None:
        self.sock.close()

    def __enter__(self) -> Client:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def send(self, msg: Any) -> None:
        self.mav.send(msg)

    def _fill(self) -> None:
        try:
            data = self.sock.recv(65536)
        except TimeoutError:
            return
        if not data:
            raise ConnectionError("the rover closed the connection")
        self.raw += data
        for msg in self.mav.parse_buffer(data) or []:
            if msg.get_type() != "BAD_DATA":
                self.pending.append(msg)

    def recv(
        self,
        types: str | Iterable[str],
        *,
        timeout: float = 3.0,
        where: Callable[[Any], bool] | None = None,
    ) -> Any | None:
        """The next message of one of ``types`` (others are discarded), or None at timeout."""
        wanted = {types} if isinstance(types, str) else set(types)
        deadline = time.monotonic() + timeout
        while True:
            while self.pending:
                msg = self.pending.popleft()
                if msg.get_type() in wanted and (where is None or where(msg)):
                    return msg
            if time.monotonic() >= deadline:
                return None
            self._fill()

    def collect(self, types: str | Iterable[str], seconds: float) -> list[Any]:
        """Every message of ``types`` for ``seconds`` of wall time."""
        wanted = {types} if isinstance(types, str) else set(types)
        out: list[Any] = []
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            while self.pending:
                msg = self.pending.popleft()
                if msg.get_type() in wanted:
                    out.append(msg)
            self._fill()
        return out

    # ---- shortcuts -------------------------------------------------------------------------

    def command(self, command: int, *params: float, target: int = 1) -> Any | None:
        p = list(params) + [0.0] * (7 - len(params))
        self.send(mav.MAVLink_command_long_message(target, 1, command, 0, *p))
        return self.recv("COMMAND_ACK", where=lambda m: m.command == command)

    def wait_ready(self, *, timeout: float = 10.0) -> None:
        """Until the rover's position estimate is ready (GPS fix, home known)."""
        msg = self.recv("GPS_RAW_INT", timeout=timeout, where=lambda m: m.fix_type >= 3)
        if msg is None:
            raise TimeoutError("the rover never got a position estimate")

    def upload(
        self, items: list[Any], *, mission_type: int = 0, target: int = 1, timeout: float = 10.0
    ) -> int:
        """Upload MISSION_ITEM_INT messages the way a GCS does; the final MISSION_ACK type."""
        self.send(mav.MAVLink_mission_count_message(target, 1, len(items), mission_type))
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            msg = self.recv(["MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK"], timeout=1)
            if msg is None:
                continue
            if msg.get_type() == "MISSION_ACK":
                if msg.type == mav.MAV_MISSION_INVALID_SEQUENCE:
                    continue
                return int(msg.type)
            self.send(items[msg.seq])
        raise TimeoutError("upload did not finish")

    def download(self, *, mission_type: int = 0, target: int = 1) -> list[Any]:
        self.send(mav.MAVLink_mission_request_list_message(target, 1, mission_type))
        count = self.recv("MISSION_COUNT")
        assert count is not None, "no MISSION_COUNT"
        out = []
        for seq in range(count.count):
            self.send(mav.MAVLink_mission_request_int_message(target, 1, seq, mission_type))
            item = self.recv("MISSION_ITEM_INT", where=lambda m, s=seq: m.seq == s)
            assert item is not None, f"item {seq} never came"
            out.append(item)
        self.send(mav.MAVLink_mission_ack_message(target, 1, 0, mission_type))
        return out


def waypoint(seq: int, lat_deg: float, lon_deg: float, *, radius_m: float = 0.0) -> Any:
    """A MISSION_ITEM_INT waypoint (relative altitude 0) for sysid 1."""
    return mav.MAVLink_mission_item_int_message(
        1, 1, seq, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mav.MAV_CMD_NAV_WAYPOINT, 0, 1,
        0.0, radius_m, 0.0, 0.0, round(lat_deg * 1e7), round(lon_deg * 1e7), 0.0, 0,
    )  # fmt: skip


def item(seq: int, command: int, *params: float, x: int = 0, y: int = 0, frame: int = 2) -> Any:
    p = list(params) + [0.0] * (4 - len(params))
    return mav.MAVLink_mission_item_int_message(1, 1, seq, frame, command, 0, 1, *p, x, y, 0.0, 0)
