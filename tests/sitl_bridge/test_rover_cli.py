"""``fireline sitl`` as a separate process, and its refusals of bad options."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mav

from missions import cell_to_latlon
from planners import Georef
from sitl_bridge import RoverConfig
from tests.sitl_bridge.rover_client import Client

ROOT = Path(__file__).resolve().parents[2]
CLI = "import sys; from gcs.cli import main; sys.exit(main())"


def fireline(*args: str) -> subprocess.Popen[str]:
    env = {**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    return subprocess.Popen(
        [sys.executable, "-c", CLI, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        cwd=ROOT,
    )


@pytest.fixture
def sitl_process() -> Iterator[subprocess.Popen[str]]:
    proc = fireline("sitl", "-I", "2", "--port", "0", "--no-zenoh", "--speedup", "10")
    try:
        yield proc
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait(timeout=10)
        assert proc.stdout is not None
        assert proc.stderr is not None
        proc.stdout.close()
        proc.stderr.close()


def test_sitl_process_serves_mavlink_and_stops_on_sigint(
    sitl_process: subprocess.Popen[str],
) -> None:
    assert sitl_process.stdout is not None
    line = sitl_process.stdout.readline()
    assert line.startswith("fireline sitl: rover sysid 3 on tcp:127.0.0.1:"), line
    port = int(line.rsplit(":", 1)[1])
    with Client(port) as gcs:
        hb = gcs.recv("HEARTBEAT", timeout=10)
        assert hb.get_srcSystem() == 3
        assert hb.get_srcComponent() == 1
        assert hb.type == mav.MAV_TYPE_GROUND_ROVER
    sitl_process.send_signal(signal.SIGINT)
    assert sitl_process.wait(timeout=10) == 0


def test_instance_n_listens_on_5760_plus_10n() -> None:
    assert RoverConfig(instance=0).tcp_port == 5760
    assert RoverConfig(instance=3).tcp_port == 5790
    assert RoverConfig(instance=3).sysid == 4


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--map", "x.map"], "--map needs --origin"),
        (["--map", "/nonexistent.map", "--origin=-35,149"], "nonexistent"),
        (["--arming-delay", "-1"], "arming_delay_s"),
        (["--drop", "2"], "drop"),
        (["--attach", "tcp:127.0.0.1:5760"], "--attach needs --origin"),
        (["--attach", "tcp:127.0.0.1:5760", "--origin=-35,149", "--no-zenoh"], "drop --no-zenoh"),
    ],
)
def test_bad_options_exit_with_a_message(args: list[str], message: str) -> None:
    proc = fireline("sitl", "--port", "0", "--no-zenoh", *args)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 1, err
    assert message in err


def test_udp_out_must_be_loopback() -> None:
    proc = fireline("sitl", "--no-zenoh", "--out", "udp:10.1.2.3:14550")
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 2
    assert "udp:127.0.0.1:PORT" in err


def test_home_in_an_obstacle_is_refused(tmp_path: Path) -> None:
    grid = tmp_path / "wall.txt"
    grid.write_text("..\n#.\n")  # cell (0, 0), the south-west one, is blocked
    georef = Georef(origin_lat_deg=-35.0, origin_lon_deg=149.0, cell_size_m=5.0)
    lat, lon = cell_to_latlon(georef, (0, 0))
    proc = fireline(
        "sitl", "--port", "0", "--no-zenoh", "--map", str(grid), "--origin=-35,149",
        "--cell-size", "5", f"--home={lat},{lon},0,0",
    )  # fmt: skip
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 1
    assert "is in cell (0, 0), an obstacle or off the map" in err
