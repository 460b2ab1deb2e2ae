"""``fireline sim`` as a user runs it: a real process on loopback Zenoh, pictures, bad input."""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

import logs

MAP = Path(__file__).parents[1] / "data" / "movingai" / "arena2.map"
_RUN = "import sys; from gcs.cli import main; sys.exit(main())"


def _fireline(*args: str, timeout_s: float = 60.0) -> subprocess.CompletedProcess[str]:
    root = Path(__file__).parents[2]
    return subprocess.run(
        [sys.executable, "-c", _RUN, *args],
        capture_output=True,
        text=True,
        timeout=timeout_s,
        cwd=root,
        env={"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin"},
        check=False,
    )


def test_sim_runs_burns_and_draws(tmp_path: Path) -> None:
    out = tmp_path / "plots"
    done = _fireline(
        "sim",
        "--map", str(MAP),
        "--wind", "5,270",
        "--ignite", "150,100@0", "250,50@100",
        "--speedup", "400",
        "--duration", "200",
        "--failure-rate", "500",
        "--plot", str(out),
        "--listen", logs.free_tcp_endpoint(),
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "281 x 209 cells, 58729 nodes" in done.stdout
    last = [line for line in done.stdout.splitlines() if line.strip().startswith("200 ")]
    burning, burnt = (int(v) for v in last[0].split()[1:3])
    assert burning + burnt > 20
    assert (out / "counts.png").stat().st_size > 0
    assert len(list(out.glob("fire_*.png"))) >= 8
    # Nodes failing at 500 per node-hour: about 1 in 40 in 200 s, drawn as coverage holes.
    assert (out / "nodes.png").stat().st_size > 0
    assert "nodes alive 58729/58729" not in done.stdout


def test_sim_refuses_bad_input_with_a_message(tmp_path: Path) -> None:
    missing = _fireline("sim", "--map", str(tmp_path / "nope.map"))
    assert missing.returncode == 1
    assert "no such file" in missing.stderr
    rock = _fireline("sim", "--map", str(MAP), "--ignite", "0,0")
    assert rock.returncode == 1
    assert "without fuel" in rock.stderr
    outside = _fireline("sim", "--map", str(MAP), "--ignite", "999,0@5")
    assert outside.returncode == 1
    assert "outside" in outside.stderr
    bad = _fireline("sim", "--map", str(MAP), "--ignite", "1,2@soon")
    assert bad.returncode == 2
    assert "X,Y@SECONDS" in bad.stderr


def test_sim_stops_cleanly_on_sigterm_and_reports() -> None:
    root = Path(__file__).parents[2]
    proc = subprocess.Popen(
        [sys.executable, "-c", _RUN, "sim", "--map", str(MAP), "--ignite", "150,100",
         "--speedup", "50", "--listen", logs.free_tcp_endpoint()],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=root,
        env={"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin"},
    )  # fmt: skip
    try:
        assert proc.stdout is not None
        assert "fireline sim:" in proc.stdout.readline()
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    assert "alerts sent" in out
