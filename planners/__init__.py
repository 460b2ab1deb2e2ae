"""Grid path planning: the Grid, its cell conventions, every planner and path metrics.

No I/O beyond reading and writing map files, nothing of MAVLink or Zenoh.
"""

from planners._astar import astar, dijkstra
from planners._conventions import (
    from_first_quadrant,
    from_matrix,
    from_number,
    from_quadrant,
    quadrant_number,
    to_first_quadrant,
    to_matrix,
    to_number,
    to_quadrant,
)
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
from planners._grid import Georef, Grid
from planners._mapfiles import (
    MAX_CELLS,
    Scenario,
    parse_scenarios,
    read_map,
    read_scenarios,
    write_map,
)
from planners._moves import METRICS, Metric, Moves, octile, step_cost
from planners._path import Path, make_path, path_cost, polyline_length_m, validate_cells
from planners._plan import PLANNERS, PlannerSpec, plan, planner_names

__all__ = [
    "MAX_CELLS",
    "METRICS",
    "PLANNERS",
    "BlockedCellError",
    "Cell",
    "Georef",
    "Grid",
    "InvalidPathError",
    "MapFormatError",
    "Metric",
    "Moves",
    "NoPathError",
    "OutOfGridError",
    "Path",
    "PlannerFailedError",
    "PlannerSpec",
    "PlanningError",
    "Scenario",
    "UnknownPlannerError",
    "UnsupportedGridError",
    "astar",
    "dijkstra",
    "from_first_quadrant",
    "from_matrix",
    "from_number",
    "from_quadrant",
    "make_path",
    "octile",
    "parse_scenarios",
    "path_cost",
    "plan",
    "planner_names",
    "polyline_length_m",
    "quadrant_number",
    "read_map",
    "read_scenarios",
    "step_cost",
    "to_first_quadrant",
    "to_matrix",
    "to_number",
    "to_quadrant",
    "validate_cells",
    "write_map",
]
