"""Simplification, and the proof that the vehicle stays within the cells the planner allowed.

The walk test builds fire-response missions on seeded random grids and walks every segment the
vehicle drives twice: exactly, over the waypoint cells with rational arithmetic (an
independent Liang-Barsky clip in Fractions), and over the mission's own latitudes and
longitudes, mapped back to the grid and sampled every 1/50 of a cell.
"""

from __future__ import annotations

import itertools
import math
from fractions import Fraction

import numpy as np
import pytest

from missions import (
    DRIVEN,
    Cmd,
    MissionBuildError,
    Simplified,
    fire_response_mission,
    latlon_to_grid_m,
    line_of_sight,
    simplify,
    swept_cells,
    turning_points,
)
from planners import Cell, Georef, Grid, Moves, NoPathError, plan

HALF = Fraction(1, 2)


def clip(a: Cell, b: Cell, cell: Cell) -> tuple[Fraction, Fraction]:
    """Exact parameter interval of the centre-to-centre segment a-b inside a closed cell."""
    lo, hi = Fraction(0), Fraction(1)
    for k in (0, 1):
        start = a[k] + HALF
        d = b[k] - a[k]
        c0, c1 = Fraction(cell[k]), Fraction(cell[k] + 1)
        if d == 0:
            if not c0 <= start <= c1:
                return Fraction(1), Fraction(0)
        else:
            t1, t2 = (c0 - start) / d, (c1 - start) / d
            lo, hi = max(lo, min(t1, t2)), min(hi, max(t1, t2))
    return lo, hi


def dist2_point_box(p: tuple[Fraction, Fraction], cell: Cell) -> Fraction:
    dx = max(cell[0] - p[0], Fraction(0), p[0] - (cell[0] + 1))
    dy = max(cell[1] - p[1], Fraction(0), p[1] - (cell[1] + 1))
    return dx * dx + dy * dy


def dist2_point_segment(p: tuple[Fraction, Fraction], a: Cell, b: Cell) -> Fraction:
    ax, ay = a[0] + HALF, a[1] + HALF
    dx, dy = Fraction(b[0] - a[0]), Fraction(b[1] - a[1])
    t = ((p[0] - ax) * dx + (p[1] - ay) * dy) / (dx * dx + dy * dy)
    t = min(max(t, Fraction(0)), Fraction(1))
    ex, ey = p[0] - (ax + t * dx), p[1] - (ay + t * dy)
    return ex * ex + ey * ey


def segment_is_clear(grid: Grid, a: Cell, b: Cell, moves: Moves, clearance_cells: Fraction) -> bool:
    cut = moves.corner_cutting and moves.connectivity == 8
    pad = math.ceil(clearance_cells) + 1
    for x in range(min(a[0], b[0]) - pad, max(a[0], b[0]) + pad + 1):
        for y in range(min(a[1], b[1]) - pad, max(a[1], b[1]) + pad + 1):
            lo, hi = clip(a, b, (x, y))
            if clearance_cells > 0:
                ends = [(a[0] + HALF, a[1] + HALF), (b[0] + HALF, b[1] + HALF)]
                corners = [(Fraction(x + i), Fraction(y + j)) for i in (0, 1) for j in (0, 1)]
                d2 = min(
                    [dist2_point_box(p, (x, y)) for p in ends]
                    + [dist2_point_segment(c, a, b) for c in corners]
                )
                must = lo <= hi or d2 < clearance_cells**2
            else:
                must = lo < hi or (lo == hi and not cut)
            if must and not grid.is_free((x, y)):
                return False
    return True


def on_segment(a: Cell, b: Cell, c: Cell) -> bool:
    cross = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    inside = min(a[0], b[0]) <= c[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= c[1] <= max(
        a[1], b[1]
    )
    return cross == 0 and inside


def assert_within_allowed_cells(
    grid: Grid, path: tuple[Cell, ...], kept: tuple[Cell, ...], moves: Moves, clearance_m: float
) -> None:
    """Every segment splits at path cells into planner steps or segments clear of obstacles."""
    steps = {frozenset(p) for p in itertools.pairwise(path)}
    r = Fraction(clearance_m) / Fraction(grid.georef.cell_size_m)
    order = {c: i for i, c in enumerate(path)}
    for a, b in itertools.pairwise(kept):
        assert a in order
        assert b in order
        assert order[a] < order[b]
        pieces = [c for c in path[order[a] : order[b] + 1] if on_segment(a, b, c)]
        pieces.sort(key=lambda c: abs(c[0] - a[0]) + abs(c[1] - a[1]))
        for p, q in itertools.pairwise(pieces):
            if frozenset((p, q)) in steps:
                assert segment_is_clear(grid, p, q, moves, Fraction(0))
            else:
                assert segment_is_clear(grid, p, q, moves, r), (p, q)


def walk_latlon(grid: Grid, route: list[tuple[float, float]]) -> int:
    """Sample the driven route in grid cells; every sample well inside a cell is on a free one."""
    s = grid.georef.cell_size_m
    pts = [np.array(latlon_to_grid_m(grid.georef, lat, lon)) / s for lat, lon in route]
    tol = 0.01 / s  # the degE7 grid moves a point by at most ~1 cm
    checked = 0
    for p, q in itertools.pairwise(pts):
        n = max(2, int(np.linalg.norm(q - p) * 50))
        for t in np.linspace(0.0, 1.0, n):
            x, y = p + t * (q - p)
            fx, fy = x - math.floor(x), y - math.floor(y)
            if min(fx, 1 - fx, fy, 1 - fy) < tol:
                continue
            assert grid.is_free((math.floor(x), math.floor(y))), (x, y)
            checked += 1
    return checked


CASES = [
    (Moves(), False, 0.0),
    (Moves(), True, 0.0),
    (Moves(), True, 1.0),
    (Moves(), True, 3.0),
    (Moves(corner_cutting=True), False, 0.0),
    (Moves(corner_cutting=True), True, 0.0),
    (Moves(connectivity=4), True, 0.0),
    (Moves(connectivity=4), True, 1.5),
]


@pytest.mark.parametrize(("moves", "shortcut", "clearance_m"), CASES)
def test_the_mission_stays_within_the_cells_the_planner_allowed(
    moves: Moves, shortcut: bool, clearance_m: float
) -> None:
    rng = np.random.default_rng(20261212)
    georef = Georef(
        origin_lat_deg=-35.3632, origin_lon_deg=149.1652, cell_size_m=2.0, rotation_deg=23.0
    )
    built = 0
    while built < 6:
        occupied = rng.random((36, 36)) < 0.28
        grid = Grid.from_occupancy(occupied, georef=georef)
        free = np.argwhere(~occupied)
        (sy, sx), (gy, gx) = free[rng.choice(len(free), 2, replace=False)]
        try:
            path = plan(
                grid,
                (int(sx), int(sy)),
                (int(gx), int(gy)),
                corner_cutting=moves.corner_cutting,
                connectivity=moves.connectivity,
            )
        except NoPathError:
            continue
        if len(path.cells) < 12:
            continue
        result = fire_response_mission(
            grid, path, fire=path.goal, moves=moves, shortcut=shortcut, clearance_m=clearance_m
        )
        kept = result.simplified.cells
        assert kept[0] == path.start
        assert kept[-1] == path.goal
        assert len(kept) <= len(turning_points(path.cells))
        assert_within_allowed_cells(grid, path.cells, kept, moves, clearance_m)
        mission = result.mission
        assert mission.home is not None
        route = [(mission.home.lat_deg, mission.home.lon_deg)]
        for item in mission.items:
            if item.command in DRIVEN:
                route.append((item.lat_deg, item.lon_deg))
            elif item.command == Cmd.NAV_RETURN_TO_LAUNCH:
                route.append(route[0])
        assert walk_latlon(grid, route) > 50 * len(kept)
        built += 1


def test_turning_points_keep_only_changes_of_direction() -> None:
    cells = [(0, 0), (1, 0), (2, 0), (3, 1), (4, 2), (5, 3), (5, 4), (5, 5)]
    assert turning_points(cells) == ((0, 0), (2, 0), (5, 3), (5, 5))
    assert turning_points([(0, 0)]) == ((0, 0),)
    assert turning_points([(0, 0), (1, 1)]) == ((0, 0), (1, 1))


def test_a_long_corridor_becomes_two_waypoints_and_the_report_says_so() -> None:
    grid = Grid.from_occupancy(np.zeros((1, 300), dtype=bool))
    s = simplify(grid, [(x, 0) for x in range(300)])
    assert s == Simplified(
        cells=((0, 0), (299, 0)), path_cells=300, shortcut=False, clearance_m=0.0
    )
    assert s.summary() == "300 cells -> 2 waypoints"


def test_the_diagonal_rule_is_the_planners() -> None:
    grid = Grid.from_ascii(
        """
    #..
    .#.
    """.replace("    ", "")
    )
    assert not line_of_sight(grid, (0, 0), (1, 1))
    assert line_of_sight(grid, (0, 0), (1, 1), moves=Moves(corner_cutting=True))
    # 4-connected planners never cut a corner, whatever the flag says.
    assert not line_of_sight(grid, (0, 0), (1, 1), moves=Moves(connectivity=4, corner_cutting=True))


def test_clearance_is_a_margin_in_metres() -> None:
    # A straight corridor one cell wide between two walls, 4 m cells: the walls are 2 m away.
    grid = Grid.from_ascii(
        """
    ##########
    ..........
    ##########
    """.replace("    ", ""),
        georef=Georef(cell_size_m=4.0),
    )
    assert line_of_sight(grid, (0, 1), (9, 1), clearance_m=2.0)
    assert not line_of_sight(grid, (0, 1), (9, 1), clearance_m=2.01)
    # The shortcut falls back to the planner's own steps, which stay legal.
    s = simplify(grid, [(x, 1) for x in range(10)], shortcut=True, clearance_m=3.0)
    assert s.cells[0] == (0, 1)
    assert s.cells[-1] == (9, 1)


def test_a_shortcut_never_crosses_a_burning_cell() -> None:
    grid = Grid.from_ascii(
        """
    .....
    .....
    .....
    """.replace("    ", "")
    )
    path = [(0, 0), (1, 0), (2, 0), (3, 0), (4, 0), (4, 1), (4, 2)]
    assert simplify(grid, path, shortcut=True).cells == ((0, 0), (4, 2))
    burning = grid.with_blocked([(2, 1)])
    kept = simplify(burning, path, shortcut=True).cells
    assert kept[0] == (0, 0)
    assert kept[-1] == (4, 2)
    assert len(kept) > 2
    for a, b in itertools.pairwise(kept):
        assert (2, 1) not in swept_cells(a, b)


def test_a_path_off_the_grid_or_through_an_obstacle_is_refused() -> None:
    grid = Grid.from_ascii(
        """
    ...
    .#.
    """.replace("    ", "")
    )
    with pytest.raises(MissionBuildError, match="blocked"):
        simplify(grid, [(0, 0), (1, 0), (2, 0)])
    with pytest.raises(MissionBuildError, match="empty"):
        simplify(grid, [])
    with pytest.raises(MissionBuildError, match="not one legal move"):
        simplify(grid, [(0, 0), (2, 1)])
