"""The drill's parts as separate processes joined only through Zenoh routers.

Each part (``fireline sim``, ``sitl``, ``gcs``, ``record``, the routers and an operator's
probe) is its own process, a Zenoh client of exactly one router (``--zenoh-mode client
--connect ROUTER``: clients listen nowhere, so no peer link can form). A part's command may be
prefixed (``ip netns exec NS``) to run it in another network namespace. Every process started
here is stopped here, by PID.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from sitl_bridge._forest import generate_forest

SITE = "routers"
BASE = (3, 3)
FIRE = (14, 16)
ORIGIN = "-35.363261,149.165230"
# How long the probe waits for the ignition to become an accepted mission (wall seconds).
PROBE_TIMEOUT_S = 60.0


@dataclass
class Parts:
    """Processes of one run; ``stop_all`` ends them newest first, SIGINT then SIGKILL."""

    tmp: Path
    procs: list[tuple[str, subprocess.Popen[bytes]]] = field(default_factory=list)

    def start(self, name: str, args: Sequence[str], prefix: Sequence[str] = ()) -> None:
        log = (self.tmp / f"{name}.log").open("wb")
        proc = subprocess.Popen(
            [*prefix, sys.executable, "-m", "gcs.cli", *args],
            stdout=log,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            env={**os.environ, "PYTHONUNBUFFERED": "1"},
        )
        log.close()
        self.procs.append((name, proc))

    def wait_line(self, name: str, text: str, timeout_s: float = 20.0) -> None:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if text in self.log(name):
                return
            self.check_alive()
            time.sleep(0.05)
        raise AssertionError(f"{name} never printed {text!r}:\n{self.log(name)}")

    def log(self, name: str) -> str:
        return (self.tmp / f"{name}.log").read_text(errors="replace")

    def check_alive(self) -> None:
        for name, proc in self.procs:
            if proc.poll() is not None and name != "probe":
                raise AssertionError(f"{name} exited with {proc.returncode}:\n{self.log(name)}")

    def stop_all(self) -> None:
        for _, proc in reversed(self.procs):
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
                try:
                    proc.wait(timeout=8)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()


def write_map(tmp: Path) -> Path:
    path = tmp / "forest.map"
    path.write_text(generate_forest(30, 30, seed=5, clear=[BASE, FIRE]), encoding="ascii")
    return path


def start_drill_parts(
    parts: Parts,
    *,
    sensors_router: str,
    control_router: str,
    sensors_prefix: Sequence[str] = (),
    control_prefix: Sequence[str] = (),
    sitl_port: int,
) -> None:
    """Recorder and simulator on the sensors' router; rover and ground control on control's."""
    map_path = write_map(parts.tmp)
    epoch = ["--speedup", "10", "--epoch-ns", str(time.time_ns())]
    geo = ["--map", str(map_path), f"--origin={ORIGIN}", "--cell-size", "10"]

    def client(router: str) -> list[str]:
        return ["--site", SITE, "--zenoh-mode", "client", "--connect", router]

    parts.start(
        "record",
        ["record", *client(sensors_router), "--out", str(parts.tmp / "drill.mcap")],
        sensors_prefix,
    )
    parts.start(
        "sim",
        [
            "sim",
            *client(sensors_router),
            *epoch,
            "--map",
            str(map_path),
            "--seed",
            "3",
            "--step",
            "5",
            "--burn-time",
            "120",
        ],
        sensors_prefix,
    )
    parts.start(
        "sitl",
        [
            "sitl",
            "-I",
            "0",
            "--port",
            str(sitl_port),
            *client(control_router),
            *epoch,
            *geo,
            "--home=" + _home(),
        ],
        control_prefix,
    )
    parts.start(
        "gcs",
        [
            "gcs",
            *client(control_router),
            *geo,
            "--vehicle",
            f"tcp:127.0.0.1:{sitl_port}",
            "--state",
            str(parts.tmp / "gcs-state.json"),
        ],
        control_prefix,
    )


def _home() -> str:
    from missions import cell_to_latlon
    from planners import Georef

    lat0, lon0 = (float(v) for v in ORIGIN.split(","))
    lat, lon = cell_to_latlon(
        Georef(origin_lat_deg=lat0, origin_lon_deg=lon0, cell_size_m=10.0), BASE
    )
    return f"{lat:.7f},{lon:.7f},0,0"


def run_probe(parts: Parts, router: str, prefix: Sequence[str] = ()) -> dict[str, float]:
    """The operator's probe (its own process, on ``router``); what it saw, or a failure."""
    probe = Path(__file__).with_name("_routers_probe.py")
    log = parts.tmp / "probe.log"
    with log.open("wb") as out:
        proc = subprocess.Popen(
            [
                *prefix,
                sys.executable,
                str(probe),
                "--connect",
                router,
                "--site",
                SITE,
                "--cell",
                f"{FIRE[0]},{FIRE[1]}",
                "--timeout",
                str(PROBE_TIMEOUT_S),
            ],
            stdout=out,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)},
        )
        parts.procs.append(("probe", proc))
        deadline = time.monotonic() + PROBE_TIMEOUT_S + 20
        while proc.poll() is None and time.monotonic() < deadline:
            parts.check_alive()
            time.sleep(0.2)
    text = log.read_text(errors="replace")
    lines = [ln for ln in text.splitlines() if ln.startswith("{")]
    seen: dict[str, float] = json.loads(lines[-1]) if lines else {}
    if proc.returncode != 0:
        logs = "\n".join(f"--- {n}\n{parts.log(n)[-1500:]}" for n, _ in parts.procs if n != "probe")
        raise AssertionError(f"probe saw only {seen} (exit {proc.returncode}):\n{text}\n{logs}")
    return seen
