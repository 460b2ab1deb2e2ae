"""``fireline mission build/show/convert``, run in-process through ``gcs.cli.main`` and once as
a real subprocess."""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import types
from pathlib import Path

import pytest

from gcs.cli import _mission, main
from missions import Cmd, read_mission
from tests.missions.missions_golden import DATA, assert_same_mission

MAP = """\
..........
..####....
..#.......
..#...###.
..........
"""


@pytest.fixture
def forest(tmp_path: Path) -> Path:
    p = tmp_path / "forest.txt"
    p.write_text(MAP)
    return p


def test_build_writes_a_mission_and_reports_cells_to_waypoints(
    forest: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "fire.waypoints"
    png = tmp_path / "fire.png"
    code = main(
        [
            "mission",
            "build",
            "--map",
            str(forest),
            "--start",
            "0,0",
            "--fire",
            "9,4",
            "--origin=-35.3632,149.1652",
            "--cell-size",
            "5",
            "--rotation",
            "15",
            "--out",
            str(out),
            "--plot",
            str(png),
        ]
    )
    text = capsys.readouterr().out
    assert code == 0
    assert "NAV_LOITER_TIME" in text
    assert "astar: " in text
    assert " cells -> " in text
    mission = read_mission(out)
    waypoints = [i for i in mission.items if i.command == Cmd.NAV_WAYPOINT]
    reported = int(text.split(" cells -> ")[1].split()[0])
    assert len(waypoints) == 2 * reported - 1  # out and back
    assert mission.home is not None
    assert abs(mission.home.lat_deg + 35.3632) < 1e-3
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_build_with_fence_rally_and_servo_pump_to_a_plan(
    forest: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "fire.plan"
    code = main(
        [
            "mission",
            "build",
            "--map",
            str(forest),
            "--start",
            "0,0",
            "--fire",
            "9,4",
            "--shortcut",
            "--clearance",
            "0.5",
            "--pump",
            "servo",
            "--servo",
            "11",
            "--pwm-on",
            "2000",
            "--extinguish",
            "45",
            "--autopilot",
            "px4",
            "--fence",
            "polygon",
            "--rally",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    mission = read_mission(out)
    servo = [i for i in mission.items if i.command == Cmd.DO_SET_SERVO]
    assert [(s.param1, s.param2) for s in servo] == [(11.0, 2000.0), (11.0, 1100.0)]
    assert next(i for i in mission.items if i.command == Cmd.NAV_LOITER_TIME).param1 == 45.0
    assert len(mission.fence.polygons) > 1
    assert len(mission.rally) == 1
    assert '"firmwareType": 12' in out.read_text()


def test_show_prints_the_table_length_and_bounds(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["mission", "show", str(DATA / "rover_loop.waypoints")]) == 0
    text = capsys.readouterr().out
    lines = text.splitlines()
    assert lines[0].split()[:3] == ["seq", "command", "frame"]
    assert lines[1].split()[:2] == ["0", "HOME"]
    assert "DO_SET_SERVO" in text
    assert "9 items" in text
    assert "route length" in text
    assert "bounds lat -35.3633400 .. -35.3628450" in text


def test_convert_round_trips_between_the_formats(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    plan = tmp_path / "rover.plan"
    back = tmp_path / "rover.waypoints"
    assert main(["mission", "convert", str(DATA / "qgc_rover.plan"), str(back)]) == 0
    assert main(["mission", "convert", str(back), str(plan)]) == 0
    assert "wrote" in capsys.readouterr().out
    assert_same_mission(read_mission(plan), read_mission(DATA / "qgc_rover.plan"))


@pytest.mark.parametrize(
    ("argv", "code", "message"),
    [
        (["mission", "show", "MISSING.waypoints"], 1, "no such file"),
        (["mission", "build", "--map", "WALLED", "--start", "0,0", "--fire", "5,0"], 2, "no path"),
        (["mission", "build", "--map", "FOREST", "--start", "0,0", "--fire", "99,0"], 1, "outside"),
        (
            [
                "mission",
                "build",
                "--map",
                "FOREST",
                "--start",
                "0,0",
                "--fire",
                "9,4",
                "--speed",
                "0",
            ],
            1,
            "speed_m_s",
        ),
        (
            [
                "mission",
                "build",
                "--map",
                "FOREST",
                "--start",
                "0,0",
                "--fire",
                "9,4",
                "--out",
                "x.kml",
            ],
            1,
            "unknown suffix",
        ),
        (["mission"], 1, ""),
    ],
)
def test_errors_exit_with_a_message(
    argv: list[str], code: int, message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    walled = tmp_path / "walled.txt"
    walled.write_text("...#.....\n...#.....\n...#.....\n")
    forest = tmp_path / "forest.txt"
    forest.write_text(MAP)
    maps = {"FOREST": str(forest), "WALLED": str(walled)}
    argv = [maps.get(a, a) for a in argv]
    argv = [str(tmp_path / a) if a.endswith(".kml") else a for a in argv]
    assert main(argv) == code
    assert message in capsys.readouterr().err


def test_a_bad_file_is_reported_with_its_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.waypoints"
    bad.write_text("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t1\t2\t0\t1\n1\t0\t3\t16\t0\n")
    assert main(["mission", "show", str(bad)]) == 1
    assert "line 3: expected 12" in capsys.readouterr().err


def test_the_mission_group_takes_subcommands_from_other_modules(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def add_subcommands(msub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
        ping = msub.add_parser("ping")
        ping.set_defaults(run=lambda args: print("pong") or 0)

    ext = types.ModuleType("fake_link")
    ext.add_subcommands = add_subcommands  # type: ignore[attr-defined]
    monkeypatch.setattr(_mission, "EXTENSIONS", (ext,))
    assert main(["mission", "ping"]) == 0
    assert capsys.readouterr().out == "pong\n"


def test_show_runs_as_a_real_process() -> None:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    code = "import sys; from gcs.cli import main; sys.exit(main(sys.argv[1:]))"
    done = subprocess.run(
        [sys.executable, "-c", code, "mission", "show", str(DATA / "qgc_rover.plan")],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert "fence: 1 polygons, 1 circles (1 inclusion, 1 exclusion)" in done.stdout
    assert "rally: 2 points" in done.stdout
