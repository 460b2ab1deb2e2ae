"""Ground control's cost per telemetry message received, on the event loop's thread.

A streamer process (this file with ``--serve``) plays a rover: it listens on a free loopback
TCP port and, once ground control connects, sends ``--messages`` MAVLink 2 frames in writes of
``--burst`` frames at ``--rate`` frames per second. The mix is the simulated rover's default
telemetry (``sitl_bridge/_rover_mavlink.py`` ``DEFAULT_RATES_HZ``: HEARTBEAT and SYS_STATUS
1 Hz, GPS_RAW_INT 2 Hz, GLOBAL_POSITION_INT, ATTITUDE and VFR_HUD 4 Hz, MISSION_CURRENT 1 Hz,
SYSTEM_TIME 0.5 Hz), the rover moving so that every position is new. The frames are packed
before the clock starts, so the streamer's own speed does not enter.

Ground control's side runs what ``fireline gcs`` runs per vehicle: ``gcs.link.connect``
(:class:`~gcs.link.MavlinkLink` and :class:`~gcs.link.MavlinkVehicle`), every frame mirrored on
a real Zenoh session (``session.put`` on ``gcs/mavlink/<sysid>/rx``, as ``fireline gcs`` did
before it declared its publishers; ``--mirror publisher``: through publishers declared once, as
:class:`~gcs.link.ZenohMirror` and ``fireline gcs`` now do), and a task that publishes the
vehicle's state on ``gcs/vehicles/<sysid>`` (schema-checked JSON) for every ``StateChanged``
event. A second Zenoh session, as a recorder would, counts the mirrored frames: every frame
must arrive.

The figure is the loop thread's CPU time (``time.thread_time``, so Zenoh's own threads and the
streamer are not counted) from the first telemetry frame to the last, over the frames. Run::

    PYTHONPATH=$PWD python benchmarks/link_receive.py --messages 20000 --repeat 3
"""

from __future__ import annotations

import argparse
import asyncio
import math
import socket
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any, Literal

_HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(_HERE.parent))  # the checkout's packages (and tests' helpers) first

from pymavlink.dialects.v20 import ardupilotmega as mav  # noqa: E402

from gcs import StateChanged  # noqa: E402
from gcs.link import ZenohMirror, connect  # noqa: E402
from logs import ZenohOptions, free_tcp_endpoint, key, open_session  # noqa: E402

SITE = "bench"
Direction = Literal["rx", "tx"]  # gcs.link.FrameCallback's first argument
HOME = (-35.363261, 149.165230)
# One 2 s cycle of the simulated rover's default telemetry (DEFAULT_RATES_HZ), 35 frames.
CYCLE = (
    ["HEARTBEAT", "SYS_STATUS", "MISSION_CURRENT"] * 2
    + ["GPS_RAW_INT"] * 4
    + ["GLOBAL_POSITION_INT", "ATTITUDE", "VFR_HUD"] * 8
    + ["SYSTEM_TIME"]
)


def _message(kind: str, step: int) -> Any:
    lat = round((HOME[0] + step * 1e-6) * 1e7)
    lon = round(HOME[1] * 1e7)
    if kind == "HEARTBEAT":
        return mav.MAVLink_heartbeat_message(10, 3, 129, 10, 4, 3)  # rover, AUTO, armed
    if kind == "SYS_STATUS":
        return mav.MAVLink_sys_status_message(
            0, 0, 0, 500, 12000, 300, 100 - step % 50, 0, 0, 0, 0, 0, 0
        )
    if kind == "MISSION_CURRENT":
        return mav.MAVLink_mission_current_message(step % 10, 20, 3, 1)
    if kind == "GPS_RAW_INT":
        return mav.MAVLink_gps_raw_int_message(
            step * 1000, 3, lat, lon, 584000, 100, 100, 150, 9000, 10
        )
    if kind == "GLOBAL_POSITION_INT":
        return mav.MAVLink_global_position_int_message(
            step, lat, lon, 584000, 1000, 150, 10, 0, 9000
        )
    if kind == "ATTITUDE":
        return mav.MAVLink_attitude_message(step, 0.01, 0.02, step * 1e-3 % math.pi, 0.0, 0.0, 0.0)
    if kind == "VFR_HUD":
        return mav.MAVLink_vfr_hud_message(1.5, 1.5, 90, 30, 584.0, 0.0)
    return mav.MAVLink_system_time_message(step * 1000, step)


def frames(count: int) -> list[bytes]:
    """``count`` telemetry frames of system 1, component 1, the rover moving north."""
    packer = mav.MAVLink(None, srcSystem=1, srcComponent=1)
    out = []
    for step in range(count):
        out.append(bytes(_message(CYCLE[step % len(CYCLE)], step).pack(packer)))
        packer.seq = (packer.seq + 1) % 256
    return out


def serve(count: int, burst: int, rate_hz: float, endpoint: str) -> None:
    """The streamer: print the port, take one connection, send a HEARTBEAT each 0.1 s until
    ground control speaks, then the frames; once it hangs up, print how many frames the
    recorder's session (listening on ``endpoint``) got on ``gcs/mavlink/1/rx``."""
    recorder = open_session(ZenohOptions(site=SITE, listen=(endpoint,)))
    recorded = [0]
    lock = threading.Lock()

    def record(_sample: Any) -> None:
        with lock:
            recorded[0] += 1

    sub = recorder.declare_subscriber(key(SITE, "gcs/mavlink/1/rx"), record)
    data = frames(count)
    writes = [b"".join(data[i : i + burst]) for i in range(0, count, burst)]
    hello = frames(1)[0]
    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen(1)
        print(server.getsockname()[1], flush=True)
        conn, _ = server.accept()
        with conn:
            conn.settimeout(0.1)
            while True:  # until ground control's HEARTBEAT arrives and it has measured the RTT
                conn.sendall(hello)
                try:
                    if conn.recv(4096):
                        break
                except TimeoutError:
                    continue
            time.sleep(1.5)  # connect()'s TIMESYNC round trips are over
            conn.settimeout(None)
            period = burst / rate_hz
            began = time.monotonic()
            for i, chunk in enumerate(writes):
                wait = began + i * period - time.monotonic()
                if wait > 0:
                    time.sleep(wait)
                conn.sendall(chunk)
            conn.settimeout(30)
            try:
                while conn.recv(4096):
                    pass
            except OSError:
                pass
    time.sleep(1.0)  # the last samples in flight
    with lock:
        print(recorded[0], flush=True)
    sub.undeclare()
    recorder.close()


async def _run(
    count: int, burst: int, rate_hz: float, publish_state: bool, mode: str
) -> dict[str, float]:
    endpoint = free_tcp_endpoint()
    proc = subprocess.Popen(
        [
            sys.executable,
            __file__,
            "--serve",
            "--messages",
            str(count),
            "--burst",
            str(burst),
            "--rate",
            str(rate_hz),
            "--endpoint",
            endpoint,
        ],
        stdout=subprocess.PIPE,
    )
    try:
        assert proc.stdout is not None
        port = int(proc.stdout.readline())
        session = open_session(ZenohOptions(site=SITE, connect=(endpoint,)))
        mirror = ZenohMirror(session, site=SITE)
        got = [0]
        marks: dict[str, float] = {}
        done = asyncio.Event()
        loop = asyncio.get_running_loop()
        # The loop's busy time is its wall time less the time it waits in select(): wrap the
        # selector's select to add that up (the drill's profile counted loop time the same way).
        selector: Any = loop._selector  # type: ignore[attr-defined]
        waited = [0.0]
        select = selector.select

        def timed_select(timeout: float | None = None) -> Any:
            began = time.perf_counter()
            try:
                return select(timeout)
            finally:
                waited[0] += time.perf_counter() - began

        selector.select = timed_select

        def on_frame(direction: Direction, sysid: int, frame: bytes) -> None:
            if mode == "none":
                pass
            elif mode == "publisher":
                mirror(direction, sysid, frame)  # declared publishers (gcs.link.ZenohMirror)
            else:  # as fireline gcs mirrored before it declared its publishers
                session.put(key(SITE, f"gcs/mavlink/{sysid}/{direction}"), frame)
            if direction == "rx":
                got[0] += 1
                if got[0] == 1 + extra[0]:
                    marks["cpu0"], marks["wall0"] = time.thread_time(), time.perf_counter()
                    marks["idle0"] = waited[0]
                elif got[0] == count + extra[0]:
                    marks["cpu1"], marks["wall1"] = time.thread_time(), time.perf_counter()
                    marks["idle1"] = waited[0]
                    done.set()

        extra = [10**9]  # frames before the stream (hellos and TIMESYNC replies): set below
        async with connect(f"tcp:127.0.0.1:{port}", on_frame=on_frame, timeout_s=10) as vehicle:
            extra[0] = got[0]  # everything so far was the streamer's hello
            states = 0

            async def publish() -> None:
                nonlocal states
                async for event in vehicle.events():
                    if isinstance(event, StateChanged) and publish_state:
                        mirror.publish_state(event.state, stamp_ns=time.monotonic_ns())
                        states += 1

            task = asyncio.create_task(publish())
            await asyncio.wait_for(done.wait(), count / rate_hz + 60)
            await asyncio.sleep(0.5)  # the loop's last state publications
            task.cancel()
            state = vehicle.state
        mirror.close()
        session.close()
        recorded = int(proc.stdout.readline())
        frames_stream = count - 1
        return {
            "us_per_msg": (marks["cpu1"] - marks["cpu0"]) / frames_stream * 1e6,
            "busy_us_per_msg": (
                (marks["wall1"] - marks["wall0"]) - (marks["idle1"] - marks["idle0"])
            )
            / frames_stream
            * 1e6,
            "wall_s": marks["wall1"] - marks["wall0"],
            "states": states,
            "recorded": recorded,
            "mirrored": got[0],
            "lat_deg": state.lat_deg if state.lat_deg is not None else math.nan,
        }
    finally:
        proc.terminate()
        proc.wait(timeout=10)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--messages", type=int, default=20000)
    parser.add_argument("--burst", type=int, default=4, help="frames per write")
    parser.add_argument("--rate", type=float, default=4000.0, help="frames per second")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--no-state", action="store_true", help="do not publish vehicle state")
    parser.add_argument(
        "--mirror",
        choices=("session", "publisher", "none"),
        default="session",
        help="mirror each frame with session.put on its key, as fireline gcs did (session), "
        "or with a publisher declared once per key, as gcs.link.ZenohMirror and fireline gcs "
        "do (publisher), "
        "or not at all (none)",
    )
    parser.add_argument("--serve", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--endpoint", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.serve:
        serve(args.messages, args.burst, args.rate, args.endpoint)
        return 0
    runs = []
    for _ in range(args.repeat):
        r = asyncio.run(_run(args.messages, args.burst, args.rate, not args.no_state, args.mirror))
        runs.append(r)
        print(
            f"loop thread CPU {r['us_per_msg']:.1f} us/msg, loop busy "
            f"{r['busy_us_per_msg']:.1f} us/msg, {r['wall_s']:.2f} s, "
            f"{r['states']} state publications, {r['mirrored']} frames mirrored, "
            f"{r['recorded']} recorded",
            flush=True,
        )
    cpu = statistics.median(r["us_per_msg"] for r in runs)
    busy = statistics.median(r["busy_us_per_msg"] for r in runs)
    print(f"median: loop thread CPU {cpu:.1f} us per message, loop busy {busy:.1f} us")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
