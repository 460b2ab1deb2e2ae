"""The command line's pictures (matplotlib, drawn off-screen)."""

from __future__ import annotations

from typing import Any

from planners import Grid, Path

# The thesis's figures (ch. 5): the actor green, obstacles yellow, the fire red, the path cyan.
START_COLOUR = "#2ca02c"
OBSTACLE_COLOUR = "#f2c300"
GOAL_COLOUR = "#d62728"
PATH_COLOUR = "#00bcd4"


def figure(grid: Grid) -> tuple[Any, Any]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    width_in = 8.0
    height_in = min(12.0, max(3.0, width_in * grid.height / grid.width)) + 1.2
    fig, ax = plt.subplots(figsize=(width_in, height_in))
    ax.imshow(
        grid.blocked,
        origin="lower",
        cmap=ListedColormap(["white", OBSTACLE_COLOUR]),
        vmin=0,
        vmax=1,
        interpolation="nearest",
        extent=(-0.5, grid.width - 0.5, -0.5, grid.height - 0.5),
    )
    if grid.width <= 40 and grid.height <= 40:
        ax.set_xticks([x - 0.5 for x in range(grid.width + 1)], minor=True)
        ax.set_yticks([y - 0.5 for y in range(grid.height + 1)], minor=True)
        ax.grid(which="minor", color="#cccccc", linewidth=0.5)
    ax.set_xlabel("x (cells east)")
    ax.set_ylabel("y (cells north)")
    return fig, ax


def plot_path(grid: Grid, path: Path, out: str) -> None:
    """Write a PNG of the map with the path, start and goal."""
    import matplotlib.pyplot as plt

    fig, ax = figure(grid)
    xs = [c[0] for c in path.cells]
    ys = [c[1] for c in path.cells]
    ax.plot(xs, ys, color=PATH_COLOUR, linewidth=2, label=f"{path.planner} path")
    ax.plot(*path.start, "o", color=START_COLOUR, markersize=10, label="actor (start)")
    ax.plot(*path.goal, "s", color=GOAL_COLOUR, markersize=10, label="fire (goal)")
    ax.set_title(f"{path.planner}: cost {path.cost:.2f}, {path.hops} hops, {path.length_m:.0f} m")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=3, fontsize=8, frameon=False)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
