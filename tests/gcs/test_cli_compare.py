"""``fireline compare`` end to end, in process."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from gcs.cli import main
from planners import Grid, write_map

SMALL = ["compare", "--sizes", "5", "--runs", "6", "--no-tables"]


def test_prints_a_table_per_grid_with_every_planner(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(SMALL) == 0
    out = capsys.readouterr().out
    assert "== 5x5: 6 queries" in out
    for name in ("astar*", "trigonometry", "direction", "neural", "genetic", "line", "aco"):
        assert f"\n{name} " in out


def test_json_and_plots(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["compare", "--sizes", "5", "--runs", "6", "--json", "--plot", str(tmp_path)]
    assert main([*argv, "--planners", "direction,line"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["planners"] == ["astar", "direction", "line"]
    assert {s["planner"] for s in doc["summaries"]} == {"astar", "direction", "line"}
    assert len(doc["runs"]) == 3 * (6 + 5 + 4)  # the protocol's queries and ch. 10's tables
    table = [s for s in doc["summaries"] if s["group"] == "table-10.4.1" and s["planner"] == "line"]
    assert table[0]["failures"] == {"obstacle": 4}
    pngs = sorted(p.name for p in tmp_path.iterdir())
    assert pngs == [
        "5x5-cost.png",
        "5x5-time.png",
        "table-10.4.1-cost.png",
        "table-10.4.1-no-obstacles.png",
        "table-10.4.1-time.png",
        "table-10.4.2-cost.png",  # phase II starts at two obstacles: no obstacle-free picture
        "table-10.4.2-time.png",
    ]
    assert all((tmp_path / p).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in pngs)


def test_map_and_scenarios(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    grid = Grid.from_occupancy(np.zeros((8, 8), dtype=bool)).with_blocked([(3, 3), (4, 4)])
    write_map(grid, tmp_path / "m.map")
    # Moving AI rows count from the top: y = 7 is the southern row.
    (tmp_path / "m.map.scen").write_text(
        "version 1\n0\tm.map\t8\t8\t0\t7\t7\t0\t9.9\n0\tm.map\t8\t8\t1\t6\t5\t2\t5.6\n"
    )
    assert (
        main(["compare", "--map", str(tmp_path / "m.map"), "--scen", str(tmp_path / "m.map.scen")])
        == 0
    )
    out = capsys.readouterr().out
    assert "== m: 2 queries, 2 solvable, corner cutting off ==" in out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["compare", "--map", "x.map"], "--map and --scen go together"),
        (["compare", "--planners", "nope"], "unknown planner"),
        (["compare", "--sizes", "5,10", "--runs", "6"], "--sizes has 2 values"),
        (["compare", "--map", "missing.map", "--scen", "missing.scen"], "no such file"),
    ],
)
def test_bad_input_is_a_clear_error(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(argv) == 1
    assert message in capsys.readouterr().err
