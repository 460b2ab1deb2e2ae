"""A recorder killed with SIGKILL mid-run loses at most the last second, and recovers."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import zenoh
from mcap.reader import make_reader

from gcs.cli import main
from logs import ZenohOptions, free_tcp_endpoint, open_session
from logs._read import Scan, read_messages

SITE = "killtest"
ROOT = Path(__file__).resolve().parents[2]
RATE_HZ = 1000


def _alert(seq: int) -> bytes:
    return json.dumps(
        {
            "version": 1,
            "x": 1,
            "y": 2,
            "seq": seq,
            "stamp_ns": time.time_ns(),
            "sim_s": 0.0,
            "temperature_c": 90.0,
            "rule": "threshold",
        }
    ).encode()


def test_sigkill_loses_at_most_the_last_second(tmp_path: Path) -> None:
    out = tmp_path / "killed.mcap"
    endpoint = free_tcp_endpoint()
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    with open_session(ZenohOptions(site=SITE, listen=(endpoint,))) as session:
        proc = subprocess.Popen(
            [
                sys.executable,
                "-c",
                "import sys; from gcs.cli import main; sys.exit(main())",
                "record",
                "--site",
                SITE,
                "--connect",
                endpoint,
                "--out",
                str(out),
            ],
            env=env,
            stderr=subprocess.PIPE,
            text=True,
        )
        try:
            assert proc.stderr is not None
            assert proc.stderr.readline().startswith("recording")
            pub = session.declare_publisher(
                f"fireline/{SITE}/wsan/alerts/1/2", congestion_control=zenoh.CongestionControl.BLOCK
            )
            deadline = time.monotonic() + 10
            while not pub.matching_status.matching:
                assert time.monotonic() < deadline
                time.sleep(0.02)
            sent_at: list[float] = []
            began = time.monotonic()
            while time.monotonic() - began < 3.0:
                seq = len(sent_at)
                pub.put(_alert(seq))
                sent_at.append(time.monotonic())
                # pace at RATE_HZ without drifting
                pause = began + (seq + 1) / RATE_HZ - time.monotonic()
                if pause > 0:
                    time.sleep(pause)
            proc.send_signal(signal.SIGKILL)
            killed_at = time.monotonic()
            proc.wait(10)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
            if proc.stderr is not None:
                proc.stderr.close()
    assert proc.returncode == -signal.SIGKILL

    scan = Scan()
    seqs = [
        json.loads(m.data)["seq"]
        for m in read_messages(out, scan=scan)
        if m.topic.endswith("alerts/1/2")
    ]
    assert scan.truncated  # no summary: the recorder never finished
    assert seqs == list(range(len(seqs)))  # a prefix, nothing missing inside it
    must_have = sum(1 for t in sent_at if t < killed_at - 1.0)
    assert len(seqs) >= must_have > 1000

    fixed = tmp_path / "fixed.mcap"
    assert main(["log", "recover", str(out), str(fixed)]) == 0
    with open(fixed, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        assert summary.chunk_indexes
        got = [
            json.loads(m.data)["seq"]
            for _, c, m in reader.iter_messages()
            if c.topic.endswith("alerts/1/2")
        ]
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    assert got == seqs
    assert meta["fireline"]["site"] == SITE


def test_sigint_finishes_the_file_and_reports_counts(tmp_path: Path) -> None:
    out = tmp_path / "clean.mcap"
    endpoint = free_tcp_endpoint()
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    with open_session(ZenohOptions(site=SITE, listen=(endpoint,))) as session:
        proc = subprocess.Popen(
            [
                sys.executable,
                "-c",
                "import sys; from gcs.cli import main; sys.exit(main())",
                "record",
                "--site",
                SITE,
                "--connect",
                endpoint,
                "--out",
                str(out),
                "--compression",
                "lz4",
                "--split-duration",
                "0.3",
                "--speedup",
                "15",
            ],
            env=env,
            stderr=subprocess.PIPE,
            text=True,
        )
        try:
            assert proc.stderr is not None
            assert proc.stderr.readline().startswith("recording")
            pub = session.declare_publisher(
                f"fireline/{SITE}/wsan/alerts/1/2", congestion_control=zenoh.CongestionControl.BLOCK
            )
            deadline = time.monotonic() + 10
            while not pub.matching_status.matching:
                assert time.monotonic() < deadline
                time.sleep(0.02)
            for seq in range(100):
                pub.put(_alert(seq))
                time.sleep(0.01)
            time.sleep(0.2)
            proc.send_signal(signal.SIGINT)
            _, err = proc.communicate(timeout=20)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
            if proc.stderr is not None:
                proc.stderr.close()
    assert proc.returncode == 0, err
    assert "received 100, written 100 (0 invalid, 0 not written)" in err
    parts = [out, *sorted(tmp_path.glob("clean-*.mcap"))]
    assert len(parts) >= 3  # one second of alerts split every 0.3 s
    seqs: list[int] = []
    for part in parts:
        with open(part, "rb") as f:
            reader = make_reader(f)
            assert reader.get_summary() is not None  # every part is complete
            meta = {m.name: m.metadata for m in reader.iter_metadata()}
            assert meta["fireline"]["speedup"] == "15.0"
            seqs += [
                json.loads(m.data)["seq"]
                for _, c, m in reader.iter_messages()
                if c.topic.endswith("alerts/1/2")
            ]
    assert sorted(seqs) == list(range(100))
    assert meta["fireline.counts"]["written"] == "100"  # in the last part
