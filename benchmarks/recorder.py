"""Recorder benchmark: write and read throughput against the raw mcap writer, and recorder CPU.

Run from the worktree:

    PYTHONPATH=$PWD /work/main/.venv/bin/python benchmarks/recorder.py [--messages N] [--seconds S]

Prints a Markdown section for BENCHMARKS.md. Measured:

1. write throughput (messages/s, MB/s of payload) of 200-byte JSON payloads and 60-byte MAVLink
   frames, compression zstd / lz4 / none, for
   - ``mcap raw``: ``mcap.writer.Writer.add_message`` on one channel (the ceiling),
   - ``Recorder.write``: the typed writer (lock, split checks, 0.5 s time-based flushing),
   - ``Capture.handle``: the recorder's whole path per Zenoh sample (schema validation of the
     JSON, MAVLink decoding to a second channel, ``foxglove.Log`` where it applies);
2. read throughput of the files from (1): ``mcap`` ``make_reader().iter_messages`` vs
   Fireline's ``read_messages`` (stream reader, works on truncated files) and
   ``ordered_messages`` (index, log-time order);
3. CPU of a ``fireline record`` process at a drill's normal rate over real Zenoh on loopback,
   minus the same process idle for the same time.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _alert_payload(seq: int) -> bytes:
    # A realistic wsan alert, padded with the optional fields to ~200 bytes.
    obj = {
        "version": 1,
        "x": 123,
        "y": 456,
        "seq": seq,
        "stamp_ns": 1_700_000_000_000_000_000 + seq,
        "sim_s": round(seq * 0.01, 2),
        "temperature_c": 87.25,
        "threshold_c": 60.0,
        "rule": "threshold",
        "relay": {"via": "cluster_head", "cluster_head": 17},
    }
    return json.dumps(obj, separators=(",", ":")).encode()


def _mavlink_frames(n: int) -> list[bytes]:
    from pymavlink.dialects.v20 import ardupilotmega as mav

    link = mav.MAVLink(None, srcSystem=1, srcComponent=1)
    out = []
    for i in range(n):
        # GPS_RAW_INT with its MAVLink 2 extensions: a 59-byte frame, typical of telemetry.
        msg = link.gps_raw_int_encode(
            i * 200_000,
            3,
            455_000_000 + i,
            72_500_000 - i,
            100_000,
            120,
            150,
            150,
            9000,
            12,
            101_000,
            500,
            800,
            300,
            200,
            0,
        )
        out.append(msg.pack(link))
        link.seq = (link.seq + 1) % 256
    return out


REPEATS = 3


def _timed(fn: Callable[[], int]) -> tuple[float, int]:
    """The best of ``REPEATS`` runs (the others pay for caches, page faults, neighbours)."""
    best, count = float("inf"), 0
    for _ in range(REPEATS):
        began = time.perf_counter()
        count = fn()
        best = min(best, time.perf_counter() - began)
    return best, count


def _write_raw(path: Path, data: list[bytes], comp: str) -> int:
    from mcap.writer import CompressionType, Writer

    kinds = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}
    with open(path, "wb") as f:
        w = Writer(f, compression=kinds[comp])
        w.start()
        sid = w.register_schema("s", "jsonschema", b"{}")
        cid = w.register_channel("t", "json", sid)
        for i, d in enumerate(data):
            w.add_message(cid, log_time=i, data=d, publish_time=i)
        w.finish()  # type: ignore[no-untyped-call]
    return len(data)


def _write_typed(path: Path, data: list[bytes], comp: str, spec: object) -> int:
    from logs._recorder import ChannelSpec, Recorder

    assert isinstance(spec, ChannelSpec)
    with Recorder(path, compression=comp) as rec:  # type: ignore[arg-type]
        for i, d in enumerate(data):
            rec.write(spec, d, log_time_ns=i)
    return len(data)


def _write_capture(path: Path, data: list[bytes], comp: str, key: str) -> int:
    from logs._record_process import Capture
    from logs._recorder import Recorder

    with Recorder(path, compression=comp) as rec:  # type: ignore[arg-type]
        cap = Capture(recorder=rec, site="b")
        for i, d in enumerate(data):
            cap.handle(key, d, i)
    return len(data)


def write_benchmarks(n: int, tmp: Path) -> tuple[list[str], dict[str, Path]]:
    from logs._recorder import ChannelSpec
    from logs._schemas import schema_for

    alert_entry = schema_for("wsan/alerts/1/2")
    assert alert_entry is not None
    cases = {
        "json": (
            [_alert_payload(i) for i in range(n)],
            "fireline/b/wsan/alerts/1/2",
            ChannelSpec.json(
                "fireline/b/wsan/alerts/1/2",
                schema_name=alert_entry.name,
                schema=alert_entry.schema,
            ),
        ),
        "mavlink": (
            _mavlink_frames(n),
            "fireline/b/gcs/mavlink/1/rx",
            ChannelSpec(topic="fireline/b/gcs/mavlink/1/rx", message_encoding="raw"),
        ),
    }
    rows = []
    files: dict[str, Path] = {}
    for kind, (data, key, spec) in cases.items():
        size = sum(map(len, data)) / len(data)
        for comp in ("zstd", "lz4", "none"):
            typed_path = tmp / f"rec-{kind}-{comp}.mcap"
            runs = (
                ("mcap raw", partial(_write_raw, tmp / f"raw-{kind}-{comp}.mcap", data, comp)),
                ("Recorder.write", partial(_write_typed, typed_path, data, comp, spec)),
                (
                    "Capture.handle",
                    partial(_write_capture, tmp / f"c-{kind}-{comp}.mcap", data, comp, key),
                ),
            )
            for name, fn in runs:
                seconds, count = _timed(fn)
                rate = count / seconds
                rows.append(
                    f"| {kind} ({size:.0f} B) | {comp} | {name} | {rate:,.0f} | "
                    f"{rate * size / 1e6:.2f} |"
                )
            files[f"{kind}-{comp}"] = typed_path
    return rows, files


def _read_raw(path: Path) -> int:
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        return sum(1 for _ in make_reader(f).iter_messages(log_time_order=False))


def _read_stream(path: Path) -> int:
    from logs._read import read_messages

    return sum(1 for _ in read_messages(path))


def _read_ordered(path: Path) -> int:
    from logs._read import ordered_messages

    return sum(1 for _ in ordered_messages(path))


def read_benchmarks(files: dict[str, Path]) -> list[str]:
    rows = []
    for label, path in files.items():
        size_mb = path.stat().st_size / 1e6
        for name, fn in (
            ("mcap make_reader", _read_raw),
            ("read_messages", _read_stream),
            ("ordered_messages", _read_ordered),
        ):
            seconds, count = _timed(partial(fn, path))
            rows.append(
                f"| {label} ({size_mb:.1f} MB file) | {name} | {count / seconds:,.0f} | "
                f"{size_mb / seconds:.1f} |"
            )
    return rows


DRILL_VEHICLES = 5
# Per vehicle: gcs/vehicles 4 Hz, sim/vehicles 10 Hz, MAVLink rx 30 Hz, tx 2 Hz; plus the
# world at 2 Hz, alerts 5 Hz and incident list 1 Hz: about 238 messages/s in all.
DRILL_STREAMS = (("gcs", 4.0), ("sim", 10.0), ("rx", 30.0), ("tx", 2.0))


def _block() -> object:
    import zenoh

    return zenoh.CongestionControl.BLOCK


def _drill_publisher(session: object, site: str, seconds: float) -> int:
    from pymavlink.dialects.v20 import ardupilotmega as mav

    link = mav.MAVLink(None, srcSystem=1, srcComponent=1)
    hb = link.heartbeat_encode(10, 3, 0, 0, 0).pack(link)
    schedule: list[tuple[float, str, Callable[[int], bytes]]] = []

    def vehicle(kind: str, sysid: int) -> Callable[[int], bytes]:
        def make(i: int) -> bytes:
            now = time.time_ns()
            if kind == "gcs":
                obj = {
                    "version": 1,
                    "sysid": sysid,
                    "stamp_ns": now,
                    "link": "ok",
                    "mode": "AUTO",
                    "armed": True,
                    "lat_deg": 45.0 + i * 1e-6,
                    "lon_deg": 7.0,
                }
            else:
                obj = {
                    "version": 1,
                    "sysid": sysid,
                    "stamp_ns": now,
                    "sim_s": i * 0.1,
                    "lat_deg": 45.0,
                    "lon_deg": 7.0 + i * 1e-6,
                    "x_m": 1.0,
                    "y_m": 2.0,
                    "heading_deg": 90.0,
                    "speed_m_s": 1.5,
                    "pump_on": False,
                }
            return json.dumps(obj).encode()

        return make

    for sysid in range(1, DRILL_VEHICLES + 1):
        for kind, hz in DRILL_STREAMS:
            if kind in ("gcs", "sim"):
                schedule.append((hz, f"{kind}/vehicles/{sysid}", vehicle(kind, sysid)))
            else:
                schedule.append((hz, f"gcs/mavlink/{sysid}/{kind}", lambda i: hb))
    world = {
        "version": 1,
        "stamp_ns": 0,
        "sim_s": 0.0,
        "width": 100,
        "height": 100,
        "burning": [[x, 50] for x in range(40, 60)],
        "blocked_added": [],
    }
    schedule.append(
        (2.0, "sim/world", lambda i: json.dumps({**world, "stamp_ns": time.time_ns()}).encode())
    )
    schedule.append((5.0, "wsan/alerts/40/50", _alert_payload))
    inc = {
        "version": 1,
        "stamp_ns": 0,
        "incidents": [
            {
                "id": "i1",
                "cells": [[40, 50]],
                "state": "en_route",
                "first_seen_ns": 1,
                "reported_by": [[40, 50]],
                "vehicle": 1,
            }
        ],
    }
    schedule.append(
        (1.0, "gcs/incidents", lambda i: json.dumps({**inc, "stamp_ns": time.time_ns()}).encode())
    )
    events = sorted(
        (k / hz, suffix, make, k) for hz, suffix, make in schedule for k in range(int(seconds * hz))
    )
    began = time.monotonic()
    for at, suffix, make, k in events:
        pause = began + at - time.monotonic()
        if pause > 0:
            time.sleep(pause)
        session.put(  # type: ignore[attr-defined]
            f"fireline/{site}/{suffix}", make(k), congestion_control=_block()
        )
    return len(events)


def _recorder_cpu(seconds: float, tmp: Path, *, traffic: bool) -> tuple[float, int]:
    """CPU seconds of one ``fireline record`` child over ``seconds``, and messages sent."""
    import zenoh

    from logs import ZenohOptions, free_tcp_endpoint, open_session

    site = "bench"
    endpoint = free_tcp_endpoint()
    out = tmp / f"cpu-{traffic}.mcap"
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    sent = 0
    with open_session(ZenohOptions(site=site, listen=(endpoint,))) as session:
        proc = subprocess.Popen(
            [
                sys.executable,
                "-c",
                "import sys; from gcs.cli import main; sys.exit(main())",
                "record",
                "--site",
                site,
                "--connect",
                endpoint,
                "--out",
                str(out),
            ],
            env={**os.environ, "PYTHONPATH": str(ROOT)},
            stderr=subprocess.PIPE,
            text=True,
        )
        assert proc.stderr is not None
        assert proc.stderr.readline().startswith("recording")
        pub = session.declare_publisher(
            f"fireline/{site}/sim/world", congestion_control=zenoh.CongestionControl.BLOCK
        )
        while not pub.matching_status.matching:
            time.sleep(0.02)
        if traffic:
            sent = _drill_publisher(session, site, seconds)
        else:
            time.sleep(seconds)
        time.sleep(0.5)  # let the last messages in flight arrive
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if traffic:
        assert f"received {sent}, written {sent}" in err, (sent, err)
    return cpu, sent


def _kill_loss(tmp: Path, trial: int) -> tuple[int, int, float]:
    """SIGKILL a ``fireline record`` child after 3 s at 1,000 alerts/s.

    Returns (sent, read back, seconds between the kill and the last message read back).
    """
    import zenoh

    from logs import ZenohOptions, free_tcp_endpoint, open_session
    from logs._read import read_messages

    out = tmp / f"kill-{trial}.mcap"
    endpoint = free_tcp_endpoint()
    with open_session(ZenohOptions(site="kill", listen=(endpoint,))) as session:
        proc = subprocess.Popen(
            [
                sys.executable,
                "-c",
                "import sys; from gcs.cli import main; sys.exit(main())",
                "record",
                "--site",
                "kill",
                "--connect",
                endpoint,
                "--out",
                str(out),
            ],
            env={**os.environ, "PYTHONPATH": str(ROOT)},
            stderr=subprocess.PIPE,
            text=True,
        )
        assert proc.stderr is not None
        assert proc.stderr.readline().startswith("recording")
        pub = session.declare_publisher(
            "fireline/kill/wsan/alerts/1/2", congestion_control=zenoh.CongestionControl.BLOCK
        )
        while not pub.matching_status.matching:
            time.sleep(0.02)
        sent: list[float] = []
        began = time.monotonic()
        while time.monotonic() - began < 3.0:
            pub.put(_alert_payload(len(sent)))
            sent.append(time.monotonic())
            pause = began + len(sent) / 1000 - time.monotonic()
            if pause > 0:
                time.sleep(pause)
        proc.send_signal(signal.SIGKILL)
        killed = time.monotonic()
        proc.wait()
        proc.stderr.close()
    got = sum(1 for m in read_messages(out) if m.topic.endswith("alerts/1/2"))
    return len(sent), got, killed - sent[got - 1] if got else float("inf")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--messages", type=int, default=50_000)
    parser.add_argument("--seconds", type=float, default=20.0, help="drill CPU run length")
    parser.add_argument("--kill-trials", type=int, default=5)
    parser.add_argument("--only-kill", action="store_true", help="run only the SIGKILL trials")
    args = parser.parse_args()
    if args.only_kill:
        with tempfile.TemporaryDirectory() as tmpdir:
            print_kill(Path(tmpdir), args.kill_trials)
        return
    with tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)
        write_rows, files = write_benchmarks(args.messages, tmp)
        read_rows = read_benchmarks(
            {k: v for k, v in files.items() if k.endswith(("zstd", "none"))}
        )
        idle_cpu, _ = _recorder_cpu(args.seconds, tmp, traffic=False)
        busy_cpu, sent = _recorder_cpu(args.seconds, tmp, traffic=True)
    cpu_model = "unknown"
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            cpu_model = line.split(":", 1)[1].strip()
            break
    rate = sent / args.seconds
    print("## Recorder\n")
    print(
        f"Machine: {os.cpu_count()} cores (`nproc`), {cpu_model}; Python "
        f"{sys.version.split()[0]}, mcap and recorder in one process, files on local disk.\n"
    )
    print(
        "Command: `PYTHONPATH=$PWD /work/main/.venv/bin/python benchmarks/recorder.py "
        f"--messages {args.messages} --seconds {args.seconds:g}`\n"
    )
    print(f"### Write throughput ({args.messages:,} messages per run)\n")
    print("| payload | compression | writer | messages/s | MB/s |")
    print("|---|---|---|---:|---:|")
    print("\n".join(write_rows))
    print("\n### Read throughput\n")
    print("| file | reader | messages/s | MB/s (file) |")
    print("|---|---|---:|---:|")
    print("\n".join(read_rows))
    print("\n### Recorder CPU at a drill's normal rate\n")
    print(
        f"`fireline record` as its own process, real Zenoh on loopback, {DRILL_VEHICLES} "
        f"vehicles' traffic ({rate:.0f} messages/s: vehicle state, sim truth, MAVLink rx/tx, "
        f"world, alerts, incidents) for {args.seconds:g} s, zstd:\n"
    )
    print("| run | CPU s | CPU % of one core |")
    print("|---|---:|---:|")
    pct = 100 / args.seconds
    print(f"| idle (startup + subscriber, no traffic) | {idle_cpu:.2f} | {pct * idle_cpu:.1f} |")
    print(f"| drill traffic | {busy_cpu:.2f} | {pct * busy_cpu:.1f} |")
    extra = busy_cpu - idle_cpu
    per_msg_us = extra / max(sent, 1) * 1e6
    print(f"| traffic alone (difference) | {extra:.2f} | {pct * extra:.1f} |")
    print(f"\nThat is {per_msg_us:.0f} µs of recorder CPU per message at {rate:.0f} msg/s.")

    with tempfile.TemporaryDirectory() as tmpdir:
        print_kill(Path(tmpdir), args.kill_trials)


def print_kill(tmp: Path, trials: int) -> None:
    print("\n### What a SIGKILL loses\n")
    print(
        "`fireline record` killed with SIGKILL after 3 s of alerts at 1,000 msg/s "
        "(zstd, 0.5 s flush interval), the file read back without its summary:\n"
    )
    print("| trial | sent | read back | lost | kill - last message on disk |")
    print("|---:|---:|---:|---:|---:|")
    for trial in range(trials):
        sent, got, gap_s = _kill_loss(tmp, trial)
        print(f"| {trial + 1} | {sent} | {got} | {sent - got} | {gap_s:.3f} s |")


if __name__ == "__main__":
    threading.current_thread().name = "benchmark"
    main()
