"""The live view: a plain WebSocket client speaking the Foxglove protocol receives a fix."""

from __future__ import annotations

import asyncio
import json
import struct
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from logs._live import FoxgloveLive
from logs._record_process import Capture
from logs._recorder import Recorder
from logs._wellknown import LOCATION_FIX

SUBPROTOCOLS = ["foxglove.sdk.v1", "foxglove.websocket.v1"]
MESSAGE_DATA = 0x01  # binary opcode: subscription id u32, log time u64, payload


def _vehicle(stamp_ns: int) -> bytes:
    return json.dumps(
        {
            "version": 1,
            "sysid": 1,
            "stamp_ns": stamp_ns,
            "sim_s": 1.0,
            "lat_deg": 45.5,
            "lon_deg": 7.25,
            "x_m": 1.0,
            "y_m": 2.0,
            "heading_deg": 90.0,
            "speed_m_s": 1.0,
            "pump_on": False,
        }
    ).encode()


async def _first_message(
    port: int, topic: str, publish: Callable[[], None]
) -> tuple[dict[str, Any], bytes]:
    """Connect, subscribe to ``topic`` once advertised, return (channel, first payload).

    ``publish`` is called before every receive: channels appear on their first message.
    foxglove-sdk may advertise a new channel a moment before it accepts subscriptions to it
    (it answers ``Unknown channel ID``), so the subscription is repeated until it holds.
    """
    import websockets

    async with websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=SUBPROTOCOLS) as ws:
        channel: dict[str, Any] | None = None
        async with asyncio.timeout(15):
            while True:
                publish()
                try:
                    raw = await asyncio.wait_for(ws.recv(), 0.1)
                except TimeoutError:
                    continue
                if isinstance(raw, bytes):
                    if raw[0] == MESSAGE_DATA and channel is not None:
                        (sub_id,) = struct.unpack_from("<I", raw, 1)
                        assert sub_id == 7
                        return channel, raw[1 + 4 + 8 :]
                    continue
                msg = json.loads(raw)
                if msg.get("op") == "advertise":
                    channel = next((c for c in msg["channels"] if c["topic"] == topic), channel)
                elif msg.get("op") == "status" and "Unknown channel" in msg.get("message", ""):
                    await asyncio.sleep(0.05)
                else:
                    continue
                if channel is not None:
                    sub = {"id": 7, "channelId": channel["id"]}
                    await ws.send(json.dumps({"op": "subscribe", "subscriptions": [sub]}))


def test_websocket_client_receives_location_fix(tmp_path: Path) -> None:
    import jsonschema

    with FoxgloveLive(port=0) as live, Recorder(tmp_path / "live.mcap") as rec:
        assert live.port > 0
        capture = Capture(recorder=rec, site="drill", live=live)

        def publish() -> None:
            now = time.time_ns()
            capture.handle("fireline/drill/sim/vehicles/1", _vehicle(now), now)

        channel, payload = asyncio.run(_first_message(live.port, "/fix/sim/1", publish))
    assert channel["schemaName"] == "foxglove.LocationFix"
    assert channel["encoding"] == "json"
    assert json.loads(channel["schema"]) == LOCATION_FIX
    fix = json.loads(payload)
    jsonschema.validate(fix, LOCATION_FIX)
    assert (fix["latitude"], fix["longitude"]) == (45.5, 7.25)


def test_fireline_record_foxglove_serves_fixes_from_zenoh(tmp_path: Path) -> None:
    """End to end: Zenoh publisher -> `fireline record --foxglove 0` -> WebSocket client."""
    import os
    import re
    import signal
    import subprocess
    import sys

    from logs import ZenohOptions, free_tcp_endpoint, open_session

    root = Path(__file__).resolve().parents[2]
    endpoint = free_tcp_endpoint()
    with open_session(ZenohOptions(site="live", listen=(endpoint,))) as session:
        proc = subprocess.Popen(
            [
                sys.executable,
                "-c",
                "import sys; from gcs.cli import main; sys.exit(main())",
                "record",
                "--site",
                "live",
                "--connect",
                endpoint,
                "--out",
                str(tmp_path / "live.mcap"),
                "--foxglove",
                "0",
            ],
            env={**os.environ, "PYTHONPATH": str(root)},
            stderr=subprocess.PIPE,
            text=True,
        )
        try:
            assert proc.stderr is not None
            line = proc.stderr.readline()
            match = re.search(r"ws://127\.0\.0\.1:(\d+)", line)
            assert match, line
            port = int(match.group(1))

            def publish() -> None:
                session.put("fireline/live/sim/vehicles/3", _vehicle(time.time_ns()))

            _, payload = asyncio.run(_first_message(port, "/fix/sim/3", publish))
            fix = json.loads(payload)
            proc.send_signal(signal.SIGINT)
            proc.communicate(timeout=20)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
            if proc.stderr is not None:
                proc.stderr.close()
    assert fix["frame_id"] == "sim/vehicle/3"
    assert proc.returncode == 0
