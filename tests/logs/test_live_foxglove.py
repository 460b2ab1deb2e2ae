"""The live view: a plain WebSocket client speaking the Foxglove protocol receives a fix."""

from __future__ import annotations

import asyncio
import json
import struct
import time
from pathlib import Path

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


async def _receive_fix(port: int, capture: Capture) -> tuple[dict[str, object], bytes]:
    import websockets

    async with websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=SUBPROTOCOLS) as ws:
        # Publish until the fix channel is advertised (channels appear on first message).
        channel = None
        async with asyncio.timeout(10):
            while channel is None:
                now = time.time_ns()
                capture.handle("fireline/drill/sim/vehicles/1", _vehicle(now), now)
                try:
                    raw = await asyncio.wait_for(ws.recv(), 0.2)
                except TimeoutError:
                    continue
                if isinstance(raw, str):
                    msg = json.loads(raw)
                    if msg.get("op") == "advertise":
                        for ch in msg["channels"]:
                            if ch["topic"] == "/fix/sim/1":
                                channel = ch
            await ws.send(
                json.dumps(
                    {"op": "subscribe", "subscriptions": [{"id": 7, "channelId": channel["id"]}]}
                )
            )
            while True:
                now = time.time_ns()
                capture.handle("fireline/drill/sim/vehicles/1", _vehicle(now), now)
                try:
                    raw = await asyncio.wait_for(ws.recv(), 0.2)
                except TimeoutError:
                    continue
                if isinstance(raw, bytes) and raw[0] == MESSAGE_DATA:
                    (sub_id,) = struct.unpack_from("<I", raw, 1)
                    assert sub_id == 7
                    return channel, raw[1 + 4 + 8 :]


def test_websocket_client_receives_location_fix(tmp_path: Path) -> None:
    import jsonschema

    with FoxgloveLive(port=0) as live, Recorder(tmp_path / "live.mcap") as rec:
        assert live.port > 0
        capture = Capture(recorder=rec, site="drill", live=live)
        channel, payload = asyncio.run(_receive_fix(live.port, capture))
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

    import websockets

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

            async def client() -> dict[str, object]:
                async with websockets.connect(
                    f"ws://127.0.0.1:{port}", subprotocols=SUBPROTOCOLS
                ) as ws:
                    subscribed = False
                    async with asyncio.timeout(15):
                        while True:
                            session.put("fireline/live/sim/vehicles/3", _vehicle(time.time_ns()))
                            try:
                                raw = await asyncio.wait_for(ws.recv(), 0.1)
                            except TimeoutError:
                                continue
                            if isinstance(raw, str) and not subscribed:
                                msg = json.loads(raw)
                                for ch in (
                                    msg.get("channels", []) if msg.get("op") == "advertise" else []
                                ):
                                    if ch["topic"] == "/fix/sim/3":
                                        sub = {"id": 1, "channelId": ch["id"]}
                                        await ws.send(
                                            json.dumps({"op": "subscribe", "subscriptions": [sub]})
                                        )
                                        subscribed = True
                            elif isinstance(raw, bytes) and raw[0] == MESSAGE_DATA:
                                fix: dict[str, object] = json.loads(raw[13:])
                                return fix

            fix = asyncio.run(client())
            proc.send_signal(signal.SIGINT)
            proc.communicate(timeout=20)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    assert fix["frame_id"] == "sim/vehicle/3"
    assert proc.returncode == 0
