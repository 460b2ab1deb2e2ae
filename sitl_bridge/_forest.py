"""Generated forests for drills: tree stands, a creek with fords, open ground, from a seed.

The map is written in the Moving AI letters the terrain reads (``_terrain``): ``T`` a stand of
trees (an obstacle for the UGV, and dense pine that burns), ``W`` the creek (an obstacle without
fuel), ``.`` open ground with thickets (passable, and it burns). The same seed gives the same
forest, so a scenario that names a seed names a map.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from planners import Cell


def generate_forest(
    width: int,
    height: int,
    *,
    seed: int,
    obstacle_density: float = 0.12,
    clear: Iterable[Cell] = (),
    clear_radius: int = 2,
) -> str:
    """A forest as Moving AI ``.map`` text.

    Parameters
    ----------
    width, height : int
        Cells east and north.
    seed : int
        The forest's seed.
    obstacle_density : float
        The share of cells that are tree stands or water (0 to 0.5).
    clear : cells
        Cells kept free with a margin of ``clear_radius`` (the base, vehicles, ignitions).

    Examples
    --------
    >>> text = generate_forest(12, 6, seed=1, clear=[(0, 0)])
    >>> text.splitlines()[:4]
    ['type octile', 'height 6', 'width 12', 'map']
    >>> text == generate_forest(12, 6, seed=1, clear=[(0, 0)])
    True
    """
    if not 0.0 <= obstacle_density <= 0.5:
        raise ValueError(f"obstacle density {obstacle_density} is not in 0..0.5")
    rng = np.random.default_rng(seed)
    terrain = np.full((height, width), ".", dtype="<U1")
    yy, xx = np.mgrid[0:height, 0:width]

    # A creek across the forest, a third of the way east, with a ford every ~25 cells so that
    # the two banks stay connected.
    creek = np.zeros((height, width), dtype=bool)
    if width >= 12:
        phase = rng.uniform(0, 2 * np.pi)
        base_x = width // 3 + int(rng.integers(-width // 10, width // 10 + 1))
        for y in range(height):
            x = int(base_x + 3 * np.sin(y / 6.0 + phase))
            creek[y, max(0, x) : min(width, x + 2)] = True
        for ford in range(int(rng.integers(3, 9)), height, 25):
            creek[ford : ford + 3] = False
    terrain[creek] = "W"

    target = obstacle_density * width * height
    while (terrain != ".").sum() < target:
        cx, cy = rng.integers(0, width), rng.integers(0, height)
        radius = rng.uniform(1.0, max(1.5, min(width, height) / 14))
        stretch = rng.uniform(0.6, 1.6)
        stand = ((xx - cx) / stretch) ** 2 + ((yy - cy) * stretch) ** 2 < radius**2
        terrain[stand & (terrain == ".")] = "T"

    for x, y in clear:
        y0, y1 = max(0, y - clear_radius), min(height, y + clear_radius + 1)
        x0, x1 = max(0, x - clear_radius), min(width, x + clear_radius + 1)
        terrain[y0:y1, x0:x1] = "."

    rows = ["".join(terrain[y]) for y in range(height - 1, -1, -1)]
    return "\n".join(["type octile", f"height {height}", f"width {width}", "map", *rows]) + "\n"
