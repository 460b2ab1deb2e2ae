"""The thesis planners and the comparison are on the package's public surface."""

from __future__ import annotations

import planners

MINE = {
    "CurvePoint",
    "GeneticPath",
    "LinePath",
    "Query",
    "Report",
    "Run",
    "Summary",
    "TrigonometryPath",
    "aco",
    "direction_planner",
    "from_transposed_quadrant",
    "genetic",
    "line",
    "neural",
    "parse_obstacle_string",
    "run_compare",
    "scenario_queries",
    "thesis_protocol",
    "to_transposed_quadrant",
    "trigonometry",
}


def test_exported_and_importable() -> None:
    assert set(planners.__all__) >= MINE
    assert len(planners.__all__) == len(set(planners.__all__))
    for name in planners.__all__:
        assert getattr(planners, name) is not None


def test_planner_results_are_frozen_path_subclasses() -> None:
    import dataclasses

    for cls in (planners.TrigonometryPath, planners.LinePath, planners.GeneticPath):
        assert issubclass(cls, planners.Path)
        assert dataclasses.fields(cls)
        assert cls.__dataclass_params__.frozen  # type: ignore[attr-defined]
        assert "__slots__" in cls.__dict__
