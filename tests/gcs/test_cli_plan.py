"""``fireline plan`` and ``fireline planners`` as a user runs them."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from gcs.cli import main

DATA = Path(__file__).resolve().parents[1] / "data"
ARENA = str(DATA / "movingai" / "arena2.map")


def test_plan_draws_the_path_and_reports(capsys):
    assert main(["plan", "--map", ARENA, "--start", "99,49", "--goal", "101,46"]) == 0
    out = capsys.readouterr().out
    assert "S" in out
    assert "G" in out
    assert "*" in out
    assert "cost 3.82843" in out
    assert "3 hops" in out


def test_plan_json_has_every_field(capsys):
    assert main(["plan", "--map", ARENA, "--start", "99,49", "--goal", "101,46", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert set(result) == {
        "planner",
        "found",
        "cost",
        "hops",
        "length_m",
        "cells",
        "expanded",
        "time_ms",
    }
    assert result["found"] is True
    assert result["cells"][0] == [99, 49]
    assert result["cells"][-1] == [101, 46]
    assert result["hops"] == len(result["cells"]) - 1


def test_no_path_exits_2(tmp_path, capsys):
    walled = tmp_path / "walled.txt"
    walled.write_text(".....\n.###.\n.#.#.\n.###.\n.....\n")
    assert main(["plan", "--map", str(walled), "--start", "2,2", "--goal", "0,0"]) == 2
    assert "no path" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("args", "named"),
    [
        (["--start", "99,49", "--goal", "9999,46"], "goal 9999,46 is outside"),
        (["--start", "99,49", "--goal", "101,46", "--planner", "nope"], "unknown planner 'nope'"),
        (["--start", "0,0", "--goal", "101,46"], "start 0,0 is on a blocked cell"),
    ],
)
def test_bad_input_exits_1_naming_the_value(capsys, args, named):
    assert main(["plan", "--map", ARENA, *args]) == 1
    assert named in capsys.readouterr().err


def test_bad_cell_syntax_and_missing_map(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["plan", "--map", ARENA, "--start", "a,b", "--goal", "1,1"])
    assert exc.value.code == 2
    assert "'a,b'" in capsys.readouterr().err
    assert (
        main(["plan", "--map", str(tmp_path / "none.map"), "--start", "0,0", "--goal", "1,1"]) == 1
    )
    assert "no such file" in capsys.readouterr().err


def test_plot_writes_a_png(tmp_path):
    out = tmp_path / "path.png"
    assert (
        main(["plan", "--map", ARENA, "--start", "99,49", "--goal", "110,40", "--plot", str(out)])
        == 0
    )
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_planners_lists_astar(capsys):
    assert main(["planners"]) == 0
    assert any(line.startswith("astar") for line in capsys.readouterr().out.splitlines())


def test_the_installed_command_answers_version_and_help():
    version = subprocess.run(
        [sys.executable, "-m", "gcs.cli", "--version"], capture_output=True, text=True, check=True
    )
    assert version.stdout.startswith("fireline ")
    helptext = subprocess.run(
        [sys.executable, "-m", "gcs.cli", "--help"], capture_output=True, text=True, check=True
    )
    assert "plan" in helptext.stdout
