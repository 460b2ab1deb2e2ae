"""A small ArduPilot-like vehicle for the link tests, until the simulated rover lands.

It speaks the vehicle side of the mission protocol the way ArduPilot Rover does (legacy
MISSION_REQUEST, re-requests on its own timer, INVALID_SEQUENCE for an item it did not expect,
MISSION_ACK at the end and again for a repeated last item), confirms SET_MODE by its HEARTBEAT,
and refuses to arm with a STATUSTEXT for ``arm_refusal_s`` after it starts. ``loss`` drops
frames both ways with a seeded RNG. It runs over a FakeLink end or a real TCP socket.
"""

from __future__ import annotations

import asyncio
import contextlib
import random
from collections.abc import AsyncIterator, Callable
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as m

Message = Any

ACCEPTED, NO_SPACE, INVALID_SEQUENCE, OPERATION_CANCELLED = 0, 4, 13, 15


class SimVehicle:
    def __init__(
        self,
        *,
        sysid: int = 1,
        loss: float = 0.0,
        seed: int = 0,
        legacy_requests: bool = True,
        rerequest_s: float = 1.0,
        upload_timeout_s: float = 8.0,
        capacity: int = 1000,
        arm_refusal_s: float = 0.0,
        reack_last_item: bool = False,
        drive: bool = False,
        heartbeat_s: float = 1.0,
        stop_after: int | None = None,
    ) -> None:
        self.stop_after = stop_after
        self.heartbeat_s = heartbeat_s
        self.sysid = sysid
        self.mav = m.MAVLink(None, srcSystem=sysid, srcComponent=1)
        self.rng = random.Random(seed)
        self.loss = loss
        self.legacy_requests = legacy_requests
        self.rerequest_s = rerequest_s
        self.upload_timeout_s = upload_timeout_s
        self.capacity = capacity
        self.arm_refusal_s = arm_refusal_s
        self.reack_last_item = reack_last_item
        self.drive = drive
        self.stores: dict[int, list[Message]] = {0: [], 1: [], 2: []}
        self.mode = 0
        self.armed = False
        self.current = 0
        self.relay: dict[int, int] = {}
        self.received: list[Message] = []
        self.emit: Callable[[Message], None] = lambda msg: None
        self._rx: dict[str, Any] | None = None  # the upload in progress
        self._last_done: tuple[int, int] | None = None  # (mission_type, count) last accepted
        self._started = 0.0
        self.silent = False  # a test sets this to go quiet (the vehicle is "lost")

    # -- wiring --------------------------------------------------------------------------------

    def send(self, msg: Message) -> None:
        if self.silent or self.rng.random() < self.loss:
            return
        self.emit(msg)

    def handle(self, msg: Message) -> None:
        if self.rng.random() < self.loss:
            return
        if getattr(msg, "target_system", self.sysid) not in (0, self.sysid):
            return
        self.received.append(msg)
        kind = msg.get_type()
        handler = getattr(self, f"_on_{kind.lower()}", None)
        if handler is not None:
            handler(msg)

    async def run(self) -> None:
        loop = asyncio.get_running_loop()
        self._started = loop.time()
        beat = 0.0
        while True:
            now = loop.time()
            if now - beat >= self.heartbeat_s or beat == 0.0:
                beat = now
                self.telemetry()
            rx = self._rx
            if rx is not None:
                if now - rx["last"] > self.upload_timeout_s:
                    self.send(
                        m.MAVLink_mission_ack_message(255, 190, OPERATION_CANCELLED, rx["type"])
                    )
                    self._rx = None
                elif now - rx["asked"] > self.rerequest_s:
                    self._request(rx["next"], now)
            await asyncio.sleep(0.01)

    def telemetry(self) -> None:
        self.send(self._heartbeat())
        self.send(m.MAVLink_sys_status_message(0, 0, 0, 0, 12000, 0, 87, 0, 0, 0, 0, 0, 0))
        self.send(
            m.MAVLink_global_position_int_message(0, -353632621, 1491652374, 0, 0, 100, 0, 0, 9000)
        )

    def _heartbeat(self) -> Message:
        base = 1 | (128 if self.armed else 0)
        return m.MAVLink_heartbeat_message(10, 3, base, self.mode, 4, 3)

    # -- mission protocol, vehicle side --------------------------------------------------------

    def _request(self, seq: int, now: float) -> None:
        assert self._rx is not None
        self._rx["asked"] = now
        cls = (
            m.MAVLink_mission_request_message
            if self.legacy_requests
            else (m.MAVLink_mission_request_int_message)
        )
        self.send(cls(255, 190, seq, self._rx["type"]))

    def _now(self) -> float:
        return asyncio.get_running_loop().time()

    def _on_mission_count(self, msg: Message) -> None:
        if msg.count > self.capacity:
            self.send(m.MAVLink_mission_ack_message(255, 190, NO_SPACE, msg.mission_type))
            return
        if msg.count == 0:
            self.stores[msg.mission_type] = []
            self.send(m.MAVLink_mission_ack_message(255, 190, ACCEPTED, msg.mission_type))
            return
        now = self._now()
        self._rx = {
            "type": msg.mission_type,
            "count": msg.count,
            "next": 0,
            "items": [],
            "asked": now,
            "last": now,
        }
        self._request(0, now)

    def _on_mission_item_int(self, msg: Message) -> None:
        rx = self._rx
        if rx is None or rx["type"] != msg.mission_type:
            done = self._last_done
            if self.reack_last_item and done == (msg.mission_type, msg.seq + 1):
                self.send(m.MAVLink_mission_ack_message(255, 190, ACCEPTED, msg.mission_type))
            else:  # ArduPilot: an item while not receiving is an ERROR
                self.send(m.MAVLink_mission_ack_message(255, 190, 1, msg.mission_type))
            return
        if msg.seq != rx["next"]:
            self.send(m.MAVLink_mission_ack_message(255, 190, INVALID_SEQUENCE, msg.mission_type))
            return
        now = self._now()
        rx["items"].append(msg)
        rx["next"] += 1
        rx["last"] = now
        if rx["next"] == rx["count"]:
            self.stores[rx["type"]] = rx["items"]
            self._last_done = (rx["type"], rx["count"])
            self._rx = None
            self.send(m.MAVLink_mission_ack_message(255, 190, ACCEPTED, msg.mission_type))
        else:
            self._request(rx["next"], now)

    def _on_mission_request_list(self, msg: Message) -> None:
        self.send(
            m.MAVLink_mission_count_message(
                255, 190, len(self.stores[msg.mission_type]), msg.mission_type
            )
        )

    def _on_mission_request_int(self, msg: Message) -> None:
        store = self.stores[msg.mission_type]
        if msg.seq >= len(store):
            self.send(m.MAVLink_mission_ack_message(255, 190, INVALID_SEQUENCE, msg.mission_type))
            return
        it = store[msg.seq]
        self.send(
            m.MAVLink_mission_item_int_message(
                255,
                190,
                it.seq,
                it.frame,
                it.command,
                int(it.seq == self.current),
                it.autocontinue,
                it.param1,
                it.param2,
                it.param3,
                it.param4,
                it.x,
                it.y,
                it.z,
                it.mission_type,
            )
        )

    _on_mission_request = _on_mission_request_int

    def _on_mission_clear_all(self, msg: Message) -> None:
        self.stores[msg.mission_type] = []
        self.send(m.MAVLink_mission_ack_message(255, 190, ACCEPTED, msg.mission_type))

    def _on_mission_set_current(self, msg: Message) -> None:
        if msg.seq < len(self.stores[0]):
            self.current = msg.seq
            self.send(m.MAVLink_mission_current_message(msg.seq, len(self.stores[0])))

    def _on_mission_ack(self, msg: Message) -> None:
        pass

    # -- commands ------------------------------------------------------------------------------

    def _on_set_mode(self, msg: Message) -> None:
        if msg.custom_mode in (0, 4, 10, 11, 15):
            self.mode = msg.custom_mode
            self.send(self._heartbeat())  # confirmed only by the HEARTBEAT, no COMMAND_ACK
        else:
            self.send(m.MAVLink_command_ack_message(11, 4))

    def _on_command_long(self, msg: Message) -> None:
        result = 0
        if msg.command == 400:
            if msg.param1 == 1.0 and self._now() - self._started < self.arm_refusal_s:
                self.send(m.MAVLink_statustext_message(3, b"PreArm: Need Position Estimate"))
                result = 4
            else:
                self.armed = msg.param1 == 1.0
        elif msg.command == 300:
            if not self.stores[0] or self.mode != 10 or not self.armed:
                result = 4
            elif self.drive:
                asyncio.get_running_loop().create_task(self._drive())
        elif msg.command == 181:
            self.relay[int(msg.param1)] = int(msg.param2)
        else:
            result = 3
        self.send(m.MAVLink_command_ack_message(msg.command, result))

    async def _drive(self) -> None:
        for seq in range(1, len(self.stores[0])):
            await asyncio.sleep(0.02)
            self.current = seq
            self.send(m.MAVLink_mission_current_message(seq, len(self.stores[0])))
            self.send(m.MAVLink_mission_item_reached_message(seq))
            if seq == self.stop_after:
                break  # an operator took over: HOLD before the end
        self.mode = 4
        self.send(self._heartbeat())


@contextlib.asynccontextmanager
async def on_fake_link(sim: SimVehicle, link: Any) -> AsyncIterator[SimVehicle]:
    """Run ``sim`` on the vehicle end of a FakeLink pair."""
    sim.emit = link.send

    async def pump() -> None:
        while True:
            sim.handle(await link.recv())

    tasks = [asyncio.create_task(pump()), asyncio.create_task(sim.run())]
    try:
        yield sim
    finally:
        for t in tasks:
            t.cancel()
        for t in tasks:
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await t


@contextlib.asynccontextmanager
async def on_tcp(sim: SimVehicle) -> AsyncIterator[int]:
    """Serve ``sim`` on TCP 127.0.0.1 (an ephemeral port, yielded), one client at a time."""
    writers: list[asyncio.StreamWriter] = []
    parser = m.MAVLink(None, srcSystem=sim.sysid, srcComponent=1)
    parser.robust_parsing = True

    def emit(msg: Message) -> None:
        buf = msg.pack(sim.mav)
        sim.mav.seq = (sim.mav.seq + 1) % 256
        for w in writers:
            w.write(buf)

    sim.emit = emit

    async def client(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        writers.append(writer)
        sim.telemetry()  # a new client hears the vehicle at once
        try:
            while data := await reader.read(65536):
                for msg in parser.parse_buffer(data) or []:
                    if msg.get_type() != "BAD_DATA":
                        sim.handle(msg)
        finally:
            writers.remove(writer)
            writer.close()

    server = await asyncio.start_server(client, "127.0.0.1", 0)
    port = server.sockets[0].getsockname()[1]
    runner = asyncio.create_task(sim.run())
    try:
        yield port
    finally:
        runner.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await runner
        server.close()
        for w in list(writers):
            w.close()
        await server.wait_closed()
