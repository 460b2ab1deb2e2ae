"""Ch. 4: Algorithms 1-3 and the straight line."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from planners import Georef, Grid, Moves, PlannerFailedError, plan
from planners._trigonometry import TrigonometryPath, quadrant_angle_deg, trigonometry


def empty(n: int) -> Grid:
    return Grid.from_occupancy(np.zeros((n, n), dtype=bool))


def test_heading_points_at_the_goal_in_all_four_quadrants() -> None:
    grid = empty(9)
    actor = (4, 4)
    for goal in itertools.product(range(9), range(9)):
        dx, dy = goal[0] - actor[0], goal[1] - actor[1]
        if dx == 0 or dy == 0:
            continue
        p = trigonometry(grid, actor, goal)
        assert p.theta_deg == pytest.approx(math.degrees(math.atan2(dy, dx)) % 360)


def test_printed_arctan_agrees_in_quadrants_1_and_3() -> None:
    # Algorithm 2's signed arctan(YC/XC) plus 0 or 180 is what the module computes there.
    for xc, yc in ((1, 2), (3, 1)):
        assert quadrant_angle_deg(1, xc, yc) == pytest.approx(math.degrees(math.atan(yc / xc)))
        assert quadrant_angle_deg(3, -xc, -yc) == pytest.approx(
            math.degrees(math.atan(-yc / -xc)) + 180
        )


def test_distance_is_centre_to_centre_less_half_a_cell_in_metres() -> None:
    grid = empty(5).with_georef(Georef(cell_size_m=10.0))
    p = trigonometry(grid, (2, 2), (4, 3))
    assert p.distance_m == pytest.approx((math.hypot(2, 1) - 0.5) * 10.0)


def test_the_centre_of_an_even_grid_is_the_printed_frame() -> None:
    # On the thesis's 20 x 20 grid the actor at cell (9, 9) is half a cell from the centre; the
    # frame is translated to it, so the goal (10, 10) is at 45 degrees.
    p = trigonometry(empty(20), (9, 9), (10, 10))
    assert p.quadrant == 1
    assert p.theta_deg == pytest.approx(45.0)
    assert p.cells == ((9, 9), (10, 10))


def test_goal_on_an_axis_is_an_assumption_failure() -> None:
    with pytest.raises(PlannerFailedError) as err:
        trigonometry(empty(5), (2, 2), (2, 4))
    assert err.value.kind == "assumption"


def test_line_through_an_obstacle_is_a_collision_not_a_path() -> None:
    grid = empty(5).with_blocked([(3, 3)])
    with pytest.raises(PlannerFailedError) as err:
        trigonometry(grid, (1, 1), (4, 4))
    assert err.value.kind == "collision"


def test_a_segment_touching_only_a_corner_is_not_a_collision() -> None:
    # The line (0,0) -> (2,2) passes the corners of (1,0) and (0,1), not their interiors.
    grid = empty(3).with_blocked([(1, 0), (0, 1)])
    p = trigonometry(grid, (0, 0), (2, 2), moves=Moves(corner_cutting=True))
    assert p.cells == ((0, 0), (1, 1), (2, 2))
    # ...but a vehicle that may not cut corners cannot drive it.
    with pytest.raises(PlannerFailedError) as err:
        trigonometry(grid, (0, 0), (2, 2))
    assert err.value.kind == "move-rule"


def test_plan_returns_the_trigonometry_result() -> None:
    p = plan(empty(5), (2, 2), (0, 3), planner="trigonometry")
    assert isinstance(p, TrigonometryPath)
    assert p.quadrant == 2
    assert p.cells[0] == (2, 2)
    assert p.cells[-1] == (0, 3)
