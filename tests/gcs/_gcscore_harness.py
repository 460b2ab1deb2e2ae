"""Ground control running in the test's event loop, and a second Zenoh session to talk to it.

Everything goes over real Zenoh on loopback: the test publishes alerts and sends operator
queries exactly as a sensor node and ``fireline status`` would.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import time
from collections.abc import AsyncIterator, Callable, Sequence
from contextlib import asynccontextmanager
from dataclasses import dataclass, field
from typing import Any

from gcs._app import GcsConfig, GroundControl, run_ground_control
from gcs._fire_mission import interim_fire_mission
from logs import ZenohOptions, decode, free_tcp_endpoint, key, open_session
from missions import Cmd, MissionItem
from tests.gcs._gcscore_rover import FakeRover, factory_for

SITE = "gcstest"


def fire_missions(rover: FakeRover) -> list[list[MissionItem]]:
    """The missions to a fire the rover was given (they end waiting there: NAV_LOITER_TIME)."""
    return [u for _, u in rover.uploads if any(i.command == Cmd.NAV_LOITER_TIME for i in u)]


def alert_payload(x: int, y: int, *, stamp_ns: int | None = None, seq: int = 0) -> bytes:
    return json.dumps(
        {
            "version": 1,
            "x": x,
            "y": y,
            "seq": seq,
            "stamp_ns": time.time_ns() if stamp_ns is None else stamp_ns,
            "sim_s": 1.0,
            "temperature_c": 95.0,
            "rule": "threshold",
        }
    ).encode()


@dataclass
class Harness:
    gcs: GroundControl
    client: Any
    incidents: list[dict[str, Any]] = field(default_factory=list)
    vehicles: list[dict[str, Any]] = field(default_factory=list)

    def put(self, suffix: str, payload: bytes) -> None:
        self.client.put(key(SITE, suffix), payload)

    def alert(self, x: int, y: int, **kw: Any) -> None:
        self.put(f"wsan/alerts/{x}/{y}", alert_payload(x, y, **kw))

    async def query(self, verb: str, request: dict[str, Any] | None = None) -> dict[str, Any]:
        body = json.dumps({"version": 1, **(request or {})}).encode()

        def ask() -> list[bytes]:
            replies = self.client.get(key(SITE, f"gcs/cmd/{verb}"), payload=body, timeout=10.0)
            return [r.ok.payload.to_bytes() for r in replies if r.ok is not None]

        got = await asyncio.to_thread(ask)
        assert len(got) == 1, f"expected one reply to {verb}, got {len(got)}"
        out: dict[str, Any] = decode(f"gcs/cmd/{verb}/reply", got[0])
        return out

    async def until(self, what: Callable[[], Any], timeout_s: float = 20.0) -> Any:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            value = what()
            if value:
                return value
            await asyncio.sleep(0.02)
        raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")

    async def file_fire(self, cells: Sequence[tuple[int, int]], incident_id: str = "F1") -> None:
        """Alert every cell of one fire with decisions held, so that one decision sees it whole."""
        await self.query("hold")
        for x, y in cells:
            self.alert(x, y)
        await self.until(
            lambda: (i := self.incident(incident_id)) and len(i["cells"]) == len(cells)
        )
        await self.query("resume")

    def incident(self, incident_id: str) -> dict[str, Any] | None:
        if not self.incidents:
            return None
        for i in self.incidents[-1]["incidents"]:
            if i["id"] == incident_id:
                return dict(i)
        return None


@asynccontextmanager
async def running_gcs(
    rovers: dict[str, FakeRover],
    grid: Any,
    *,
    own_rovers: bool = True,
    verify: Any = None,
    rule: Any = None,
    factory: Any = None,
    builder: Any = None,
    **config: Any,
) -> AsyncIterator[Harness]:
    endpoint = free_tcp_endpoint()
    cfg = GcsConfig(
        grid=grid,
        connections=tuple(rovers),
        zenoh=ZenohOptions(site=SITE, listen=(endpoint,)),
        **{"incidents_period_s": 1.0, "check_s": 0.5, **config},
    )
    started: asyncio.Future[GroundControl] = asyncio.get_running_loop().create_future()
    task = asyncio.create_task(
        run_ground_control(
            cfg,
            factory or factory_for(rovers, own=own_rovers),
            verify=verify,
            started=started.set_result,
            **({} if rule is None else {"rule": rule}),
            # The in-test rover answers the bare mission (ground control runs the pump); tests of
            # other layouts pass their builder.
            builder=interim_fire_mission if builder is None else builder,
        )
    )
    client = None
    try:
        gcs = await asyncio.wait_for(asyncio.shield(started), 15.0)
        client = await asyncio.to_thread(open_session, ZenohOptions(site=SITE, connect=(endpoint,)))
        h = Harness(gcs=gcs, client=client)
        loop = asyncio.get_running_loop()

        def on_incidents(sample: Any) -> None:
            obj = decode("gcs/incidents", sample.payload.to_bytes())
            with contextlib.suppress(RuntimeError):
                loop.call_soon_threadsafe(h.incidents.append, obj)

        def on_vehicle(sample: Any) -> None:
            obj = decode(f"gcs/vehicles/{str(sample.key_expr).rsplit('/', 1)[-1]}",
                         sample.payload.to_bytes())  # fmt: skip
            with contextlib.suppress(RuntimeError):
                loop.call_soon_threadsafe(h.vehicles.append, obj)

        subs = [
            client.declare_subscriber(key(SITE, "gcs/incidents"), on_incidents),
            client.declare_subscriber(key(SITE, "gcs/vehicles/*"), on_vehicle),
        ]
        await h.query("status")  # the route is up both ways once a query is answered
        await asyncio.sleep(0.2)  # and the subscriptions have reached ground control
        try:
            yield h
        finally:
            for s in subs:
                s.undeclare()
    finally:
        task.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await task
        if client is not None:
            await asyncio.to_thread(client.close)
