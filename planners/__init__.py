"""Grid path planning: the Grid, its cell conventions, every planner and path metrics.

No I/O beyond reading and writing map files, nothing of MAVLink or Zenoh.
"""

from planners._aco import aco
from planners._anyangle import line_of_sight, thetastar, validate_any_angle
from planners._astar import astar, dijkstra
from planners._compare import (
    CurvePoint,
    Query,
    Report,
    Run,
    Summary,
    run_compare,
    scenario_queries,
    thesis_protocol,
)
from planners._conventions import (
    from_first_quadrant,
    from_matrix,
    from_number,
    from_quadrant,
    from_transposed_quadrant,
    quadrant_number,
    to_first_quadrant,
    to_matrix,
    to_number,
    to_quadrant,
    to_transposed_quadrant,
)
from planners._direction import direction_planner
from planners._dstarlite import DStarLite, dstarlite
from planners._errors import (
    BlockedCellError,
    Cell,
    InvalidPathError,
    MapFormatError,
    NoPathError,
    OutOfGridError,
    PlannerFailedError,
    PlanningError,
    UnknownPlannerError,
    UnsupportedGridError,
)
from planners._fast import (
    JPS_PLUS_MAX_CELLS,
    ManyPaths,
    auto,
    fast_astar,
    jps,
    jps_plus,
    one_to_many,
)
from planners._genetic import GeneticPath, genetic, parse_obstacle_string
from planners._grid import MAX_CELLS, Georef, Grid
from planners._line import LinePath, line
from planners._mapfiles import (
    Scenario,
    parse_scenarios,
    read_map,
    read_scenarios,
    write_map,
)
from planners._moves import METRICS, Metric, Moves, octile, step_cost
from planners._neural import neural
from planners._path import Path, make_path, path_cost, polyline_length_m, validate_cells
from planners._plan import PLANNERS, PlannerSpec, plan, planner_names
from planners._trigonometry import TrigonometryPath, trigonometry

__all__ = [
    "JPS_PLUS_MAX_CELLS",
    "MAX_CELLS",
    "METRICS",
    "PLANNERS",
    "BlockedCellError",
    "Cell",
    "CurvePoint",
    "DStarLite",
    "GeneticPath",
    "Georef",
    "Grid",
    "InvalidPathError",
    "LinePath",
    "ManyPaths",
    "MapFormatError",
    "Metric",
    "Moves",
    "NoPathError",
    "OutOfGridError",
    "Path",
    "PlannerFailedError",
    "PlannerSpec",
    "PlanningError",
    "Query",
    "Report",
    "Run",
    "Scenario",
    "Summary",
    "TrigonometryPath",
    "UnknownPlannerError",
    "UnsupportedGridError",
    "aco",
    "astar",
    "auto",
    "dijkstra",
    "direction_planner",
    "dstarlite",
    "fast_astar",
    "from_first_quadrant",
    "from_matrix",
    "from_number",
    "from_quadrant",
    "from_transposed_quadrant",
    "genetic",
    "jps",
    "jps_plus",
    "line",
    "line_of_sight",
    "make_path",
    "neural",
    "octile",
    "one_to_many",
    "parse_obstacle_string",
    "parse_scenarios",
    "path_cost",
    "plan",
    "planner_names",
    "polyline_length_m",
    "quadrant_number",
    "read_map",
    "read_scenarios",
    "run_compare",
    "scenario_queries",
    "step_cost",
    "thesis_protocol",
    "thetastar",
    "to_first_quadrant",
    "to_matrix",
    "to_number",
    "to_quadrant",
    "to_transposed_quadrant",
    "trigonometry",
    "validate_any_angle",
    "validate_cells",
    "write_map",
]
