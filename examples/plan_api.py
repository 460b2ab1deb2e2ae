"""Plan a path with the Python API: the example the README points to (a test runs it)."""

from pathlib import Path

from planners import Grid, plan

grid = Grid.from_file(str(Path(__file__).with_name("forest.txt")))
path = plan(grid, (2, 2), (43, 20))
print(f"{path.hops} moves, {path.length_m:.1f} m, cost {path.cost:.3f}")
print(grid.to_ascii({cell: "*" for cell in path.cells}))
