"""Drill scenario files: the bundled one loads, bad ones are refused naming the field."""

import argparse

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs.cli._drill import _Drill
from gcs.cli._scenario import ScenarioError, load_scenario, parse_scenario

MINIMAL = """
[map]
generate = { width = 30, height = 20, seed = 3 }
[base]
cell = [2, 2]
[[vehicles]]
[[ignitions]]
cell = [25, 15]
at_s = 4
"""


def test_the_bundled_scenario_loads():
    sc = load_scenario(None)
    assert sc.name == "default" and len(sc.vehicles) == 2 and sc.ignitions
    assert sc.generate["width"] == 100 and sc.speedup > 1


def test_vehicles_default_to_the_base():
    sc = parse_scenario(MINIMAL)
    assert sc.vehicles[0].cell == (2, 2) and sc.planner == "auto"


@pytest.mark.parametrize(
    ("change", "named"),
    [
        (("at_s = 4", "at_s = -1"), "ignitions[0].at_s"),
        (("cell = [25, 15]", "cell = [25]"), "ignitions[0].cell"),
        (("[base]\ncell = [2, 2]", "[base]\ncell = [2, 2]\ncolour = 'red'"), "base"),
        (("seed = 3 }", "seed = 3 }\nfile = 'x.map'"), "map"),
        (("width = 30", "width = 2"), "map.generate.width"),
    ],
)
def test_bad_values_name_their_field(change, named):
    with pytest.raises(ScenarioError, match=named.replace("[", r"\[").replace("]", r"\]")):
        parse_scenario(MINIMAL.replace(*change))


def test_bad_toml_and_missing_file(tmp_path):
    with pytest.raises(ScenarioError, match="not valid TOML"):
        parse_scenario("[map\n")
    with pytest.raises(ScenarioError, match="cannot read"):
        load_scenario(str(tmp_path / "none.toml"))


def _args(**kw):
    base = dict(speedup=None, planner=None, vehicles=None)
    return argparse.Namespace(**{**base, **kw})


def test_cells_outside_the_map_are_refused_before_anything_starts(tmp_path):
    sc = parse_scenario(MINIMAL.replace("cell = [25, 15]", "cell = [45, 15]"))
    with pytest.raises(ScenarioError, match="ignitions: cell 45,15 is outside the 30 x 20 map"):
        _Drill.prepare(sc, _args(), tmp_path)


def test_a_map_file_is_read_relative_to_the_scenario(tmp_path):
    (tmp_path / "tiny.txt").write_text("....#\n.....\n.....\n")
    (tmp_path / "s.toml").write_text(
        MINIMAL.replace("generate = { width = 30, height = 20, seed = 3 }", 'file = "tiny.txt"')
        .replace("[25, 15]", "[4, 0]")
        .replace("[2, 2]", "[0, 0]")
    )
    drill = _Drill.prepare(
        load_scenario(str(tmp_path / "s.toml")), _args(vehicles=1), tmp_path / "run"
    )
    assert (drill.grid.width, drill.grid.height) == (5, 3)
    assert not drill.grid.is_free((4, 2))


def test_overrides_and_generated_forest_keep_the_base_clear(tmp_path):
    sc = parse_scenario(MINIMAL)
    drill = _Drill.prepare(sc, _args(speedup=50.0, vehicles=3, planner="astar"), tmp_path)
    assert drill.scenario.speedup == 50 and drill.scenario.planner == "astar"
    assert len(drill.scenario.vehicles) == 3
    assert all(drill.grid.is_free(v.cell) for v in drill.scenario.vehicles)
    assert (tmp_path / "forest.map").read_text().startswith("type octile")
    with pytest.raises(ValueError, match="--speedup"):
        _Drill.prepare(sc, _args(speedup=0.0), tmp_path)


@settings(max_examples=150, deadline=None)
@given(st.text(max_size=300))
def test_any_text_is_a_scenario_or_a_scenario_error(text):
    try:
        parse_scenario(text)
    except ScenarioError:
        pass
