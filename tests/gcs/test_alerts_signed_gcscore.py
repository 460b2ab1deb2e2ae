"""Signed alerts: with node keys configured, a forged or unsigned alert moves no vehicle."""

from __future__ import annotations

import asyncio
import json
import time
from pathlib import Path

import pytest

from gcs._signing import NodeKeys, sign_alert
from planners import Georef, Grid
from tests.gcs._gcscore_harness import running_gcs
from tests.gcs._gcscore_rover import FakeRover

NODE_KEY = bytes(range(32))
SITE_KEY = bytes(range(32, 64))


def alert(x: int, y: int) -> dict[str, object]:
    return {"version": 1, "x": x, "y": y, "seq": 0, "stamp_ns": time.time_ns(), "sim_s": 1.0,
            "temperature_c": 90.0, "rule": "threshold"}  # fmt: skip


def test_keys_file_errors_are_named(tmp_path: Path) -> None:
    path = tmp_path / "keys.json"
    path.write_text(json.dumps({"3,4": "ab"}))
    with pytest.raises(ValueError, match="key '3,4' is not 64 hex"):
        NodeKeys.from_file(str(path))
    path.write_text("[")
    with pytest.raises(ValueError, match="not JSON"):
        NodeKeys.from_file(str(path))
    path.write_text(json.dumps({"site": SITE_KEY.hex()}))
    with pytest.raises(ValueError, match="chmod 600"):
        NodeKeys.from_file(str(path))  # a keys file others can read is refused
    path.chmod(0o600)
    assert NodeKeys.from_file(str(path)).keys == {"site": SITE_KEY}


def test_only_authentic_alerts_reach_dispatch() -> None:
    grid = Grid.from_ascii("\n".join(["." * 12] * 12), georef=Georef(cell_size_m=2.0))
    keys = NodeKeys({"3,4": NODE_KEY, "site": SITE_KEY})

    async def scenario() -> None:
        rover = FakeRover(sysid=1, grid=grid, cell=(0, 0))
        async with running_gcs({"fake:1": rover}, grid, verify=keys) as h:

            def put(obj: dict[str, object]) -> None:
                h.put(f"wsan/alerts/{obj['x']}/{obj['y']}", json.dumps(obj).encode())

            put(alert(9, 9))  # unsigned
            put(sign_alert(alert(9, 9), key_id="site", secret=NODE_KEY))  # wrong secret
            put(sign_alert(alert(9, 9), key_id="3,4", secret=NODE_KEY))  # another node's key
            put(sign_alert(alert(9, 9), key_id="gate", secret=SITE_KEY))  # unknown key
            tampered = sign_alert(alert(3, 4), key_id="3,4", secret=NODE_KEY)
            put({**tampered, "temperature_c": 20.0})
            await h.until(lambda: h.gcs.intake.counts["forged"] == 5)
            assert len(h.gcs.book) == 0
            assert rover.uploads == []
            put(sign_alert(alert(3, 4), key_id="3,4", secret=NODE_KEY))
            put(sign_alert(alert(9, 9), key_id="site", secret=SITE_KEY))
            await h.until(lambda: len(h.gcs.book) == 2)
            assert h.gcs.intake.counts["accepted"] == 2

    asyncio.run(scenario())
