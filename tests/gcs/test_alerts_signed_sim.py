"""Signed alerts end to end over Zenoh: the simulator signs each node's alerts with the node
keys file, ground control holding the same file dispatches on them, and a forged alert (which
could send a vehicle into a trap) is refused, counted, reported and dispatches nothing."""

from __future__ import annotations

import asyncio
import json
import logging
import threading
from pathlib import Path

import numpy as np
import pytest

import logs
from gcs._signing import NodeKeys
from gcs.cli._main import main
from planners import Georef, Grid
from sitl_bridge import Ignition, SimConfig, SimProcess
from sitl_bridge._terrain import Terrain
from tests.gcs._gcscore_harness import SITE, alert_payload, running_gcs
from tests.gcs._gcscore_rover import FakeRover

FIRE = (3, 4)
TRAP = (11, 11)  # 8 cells from the fire: the fire cannot reach it during the test


def keys_file(tmp_path: Path, keys: dict[str, bytes]) -> Path:
    path = tmp_path / "nodes.json"
    path.write_text(json.dumps({k: v.hex() for k, v in keys.items()}))
    path.chmod(0o600)
    return path


def test_sim_signed_alerts_dispatch_and_a_forged_one_does_not(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    node_key, site_key = bytes(range(32)), bytes(range(100, 132))
    path = keys_file(tmp_path, {f"{FIRE[0]},{FIRE[1]}": node_key, "site": site_key})
    grid = Grid.from_occupancy(np.zeros((12, 12), dtype=bool), georef=Georef(cell_size_m=2.0))
    terrain = Terrain.from_grid(grid)
    sim_config = SimConfig(seed=1, ignitions=(Ignition(cell=FIRE, at_s=0.0),), duration_s=600.0)

    async def scenario() -> None:
        rover = FakeRover(sysid=1, grid=grid, cell=(0, 0))
        async with running_gcs({"fake:1": rover}, grid, verify=NodeKeys.from_file(str(path))) as h:
            # The forger knows the format but not the keys: the trap cell, signed with a key
            # of its own under the site key's id, and the fire cell's key id with a guess.
            trap = json.loads(alert_payload(*TRAP))
            forged = logs.sign_alert(trap, key_id="site", secret=bytes(32))
            h.put(f"wsan/alerts/{TRAP[0]}/{TRAP[1]}", json.dumps(forged).encode())
            unsigned = alert_payload(*TRAP, seq=1)
            h.put(f"wsan/alerts/{TRAP[0]}/{TRAP[1]}", unsigned)
            await h.until(lambda: h.gcs.intake.counts["forged"] == 2)
            assert len(h.gcs.book) == 0 and rover.uploads == []
            status = await h.query("status")
            assert status["result"]["alerts"]["forged"] == 2

            endpoint = h.gcs.config.zenoh.listen[0]
            sim = await asyncio.to_thread(
                SimProcess,
                terrain,
                config=sim_config,
                options=logs.ZenohOptions(site=SITE, connect=(endpoint,)),
                clock=logs.SimClock(speedup=20.0),
                sign_alert=logs.AlertSigner(logs.read_alert_keys(path)),
            )
            stop = threading.Event()
            thread = threading.Thread(target=sim.run, args=(stop,))
            thread.start()
            try:
                await h.until(lambda: rover.uploads, timeout_s=30.0)
            finally:
                stop.set()
                await asyncio.to_thread(thread.join, 30.0)
                sim.close()
            cells = {c for i in h.gcs.book.all() for c in i.cells}
            # The real fire's cells (it may have spread a little before its first alert).
            assert cells and all(max(abs(x - FIRE[0]), abs(y - FIRE[1])) <= 4 for x, y in cells)
            assert TRAP not in cells
            assert h.gcs.intake.counts["accepted"] >= 1
            assert h.gcs.intake.counts["forged"] == 2

    with caplog.at_level(logging.WARNING, logger="gcs.alerts"):
        asyncio.run(scenario())
    reported = [r.getMessage() for r in caplog.records if "(forged)" in r.getMessage()]
    assert len(reported) == 2
    assert any("bad signature" in m for m in reported)
    assert any("not signed" in m for m in reported)


def test_sim_refuses_a_bad_alert_keys_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "nodes.json"
    path.write_text(json.dumps({"site": "00" * 32}))
    path.chmod(0o644)
    map_file = tmp_path / "m.txt"
    map_file.write_text("....\n....\n")
    argv = ["sim", "--map", str(map_file), "--duration", "1", "--alert-keys", str(path)]
    assert main(argv) == 1
    assert "chmod 600" in capsys.readouterr().err
