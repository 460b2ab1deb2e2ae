"""One call for every planner: ``plan(grid, start, goal, planner=...)``.

Each planner registers a :class:`PlannerSpec` here; ``plan`` validates the common arguments,
builds the move rule and dispatches. A planner's own module keeps its extra knobs (a genetic
planner's population, say) on its own function; ``plan`` runs it with its documented defaults.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal, Protocol

import numpy as np

from planners import _aco, _direction, _genetic, _line, _neural, _trigonometry
from planners._anyangle import thetastar
from planners._astar import astar, dijkstra
from planners._dstarlite import dstarlite
from planners._errors import UnknownPlannerError
from planners._fast import auto, fast_astar, jps, jps_plus
from planners._grid import Cell, Grid
from planners._moves import Metric, Moves, check_metric
from planners._path import Path


class PlannerFn(Protocol):
    def __call__(
        self,
        grid: Grid,
        start: Cell,
        goal: Cell,
        *,
        moves: Moves,
        metric: Metric,
        rng: np.random.Generator,
    ) -> Path: ...


@dataclass(frozen=True, slots=True, kw_only=True)
class PlannerSpec:
    """A registered planner. ``seeded=False`` says that ``run`` never draws from its ``rng``:
    :func:`plan` then skips making a generator (9 us, a fifth of a small JPS+ query)."""

    name: str
    summary: str
    optimal: bool
    run: PlannerFn
    seeded: bool = True


def _deterministic(fn: Callable[..., Path]) -> PlannerFn:
    def run(
        grid: Grid,
        start: Cell,
        goal: Cell,
        *,
        moves: Moves,
        metric: Metric,
        rng: np.random.Generator,
    ) -> Path:
        return fn(grid, start, goal, moves=moves, metric=metric)

    return run


PLANNERS: dict[str, PlannerSpec] = {
    spec.name: spec
    for spec in (
        PlannerSpec(
            name="astar",
            summary="A* with the octile heuristic: optimal, the reference (Hart et al. 1968)",
            optimal=True,
            seeded=False,
            run=_deterministic(astar),
        ),
        PlannerSpec(
            name="dijkstra",
            summary="Dijkstra's uniform-cost search: optimal, no heuristic",
            optimal=True,
            seeded=False,
            run=_deterministic(dijkstra),
        ),
        PlannerSpec(
            name="auto",
            summary="the fastest exact planner for the grid: JPS+/JPS if uniform, else A*",
            optimal=True,
            seeded=False,
            run=_deterministic(auto),
        ),
        PlannerSpec(
            name="astar-numba",
            summary="A* compiled with numba: the same optimum as astar, weighted cells too",
            optimal=True,
            seeded=False,
            run=_deterministic(fast_astar),
        ),
        PlannerSpec(
            name="jps",
            summary="jump point search on uniform grids, both corner rules (Harabor 2011, 2012)",
            optimal=True,
            seeded=False,
            run=_deterministic(jps),
        ),
        PlannerSpec(
            name="jps+",
            summary="JPS over precomputed jump distances, no corner cutting (Rabin 2015)",
            optimal=True,
            seeded=False,
            run=_deterministic(jps_plus),
        ),
        PlannerSpec(
            name="dstarlite",
            summary="D* Lite's first plan; DStarLite replans as cells change (Koenig 2002)",
            optimal=True,
            seeded=False,
            run=_deterministic(dstarlite),
        ),
        PlannerSpec(
            name="thetastar",
            summary="Theta* any-angle path: straight segments in line of sight (Nash 2007)",
            optimal=False,
            seeded=False,
            run=_deterministic(thetastar),
        ),
        # The thesis's six planners (Sivaram Kumar 2013, ch. 4-9), each as published.
        PlannerSpec(
            name="trigonometry",
            summary="thesis ch. 4: quadrant, arctan heading and distance; the straight line",
            optimal=False,
            seeded=False,
            run=_deterministic(_trigonometry.trigonometry),
        ),
        PlannerSpec(
            name="direction",
            summary="thesis ch. 5: incremental moves toward the goal, freespacesearch at obstacles",
            optimal=False,
            seeded=False,
            run=_deterministic(_direction.direction_planner),
        ),
        PlannerSpec(
            name="neural",
            summary="thesis ch. 6: three-neuron model on cell numbers; actor at the top-left cell",
            optimal=False,
            seeded=False,
            run=_deterministic(_neural.neural),
        ),
        PlannerSpec(
            name="genetic",
            summary="thesis ch. 7: via-point chromosomes, F = D + ON, seeded",
            optimal=False,
            run=_genetic.run,
        ),
        PlannerSpec(
            name="line",
            summary="thesis ch. 8: straight-line cells, up/right alternates, integrity check",
            optimal=False,
            seeded=False,
            run=_deterministic(_line.line),
        ),
        PlannerSpec(
            name="aco",
            summary="thesis ch. 9: three ants on UP/RIGHT/DIAGONAL, 50 iterations, seeded",
            optimal=False,
            run=_aco.run,
        ),
    )
}


def planner_names() -> tuple[str, ...]:
    return tuple(PLANNERS)


def plan(
    grid: Grid,
    start: Cell,
    goal: Cell,
    *,
    planner: str = "auto",
    metric: Metric = "octile",
    corner_cutting: bool = False,
    connectivity: Literal[4, 8] = 8,
    seed: int = 0,
) -> Path:
    """Plan a path from ``start`` to ``goal`` with the named planner.

    Parameters
    ----------
    grid : Grid
        The map.
    start, goal : (x, y)
        Canonical cells (x east, y north, ``(0, 0)`` south-west).
    planner : str
        A name from :data:`PLANNERS` (``fireline planners`` lists them). The default,
        ``"auto"``, is exact: JPS+ or JPS on a uniform grid, compiled A* on a weighted one.
    metric : {"octile", "hops"}
        Octile metres-per-cell cost, or the thesis's hop count.
    corner_cutting : bool
        Allow a diagonal between two blocked orthogonal neighbours (the thesis's rule).
    connectivity : {4, 8}
        The neighbourhood.
    seed : int
        Seeds the random generator of the stochastic planners; the same seed gives the same
        path.

    Returns
    -------
    Path
        A validated path (start and goal included); never empty.

    Raises
    ------
    UnknownPlannerError
        When no planner has that name.
    OutOfGridError, BlockedCellError, NoPathError, PlannerFailedError
        From the planner.

    Examples
    --------
    >>> grid = Grid.from_ascii('''
    ... .#..
    ... .#..
    ... ....
    ... ''')
    >>> plan(grid, (0, 2), (3, 2)).cells
    ((0, 2), (0, 1), (0, 0), (1, 0), (2, 0), (3, 1), (3, 2))
    """
    spec = PLANNERS.get(planner)
    if spec is None:
        raise UnknownPlannerError(name=planner, known=planner_names())
    moves = Moves(connectivity=connectivity, corner_cutting=corner_cutting)
    start = (int(start[0]), int(start[1]))
    goal = (int(goal[0]), int(goal[1]))
    return spec.run(
        grid,
        start,
        goal,
        moves=moves,
        metric=check_metric(metric),
        rng=np.random.default_rng(seed) if spec.seeded else _NO_DRAWS,
    )


# Handed to the planners registered with ``seeded=False``, which never draw from it.
_NO_DRAWS = np.random.default_rng(0)
