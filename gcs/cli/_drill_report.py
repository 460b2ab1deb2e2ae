"""The drill's pictures: the burnt area with the paths driven, and the fire's growth."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from gcs.cli._plots import START_COLOUR, figure
from planners import Grid

BURNT_COLOUR = "#d62728"
VEHICLE_COLOURS = ("#1f77b4", "#9467bd", "#17becf", "#8c564b", "#e377c2", "#2ca02c")


def plot_drill(grid: Grid, observer: Any, out_dir: Path, clock: Any) -> None:
    """Write ``burnt_area.png`` (burnt cells and paths driven) and ``fire_growth.png``."""
    import matplotlib.pyplot as plt
    import numpy as np

    out_dir.mkdir(parents=True, exist_ok=True)
    with observer.lock:
        burnt = list(observer.ever_burning)
        tracks = {s: list(t.points_m) for s, t in observer.vehicles.items()}
        growth = list(observer.growth)

    fig, ax = figure(grid)
    if burnt:
        xs, ys = np.array(burnt).T
        ax.scatter(xs, ys, marker="s", s=12, color=BURNT_COLOUR, label="burnt or burning")
    size = grid.resolution_m
    for i, (sysid, points) in enumerate(sorted(tracks.items())):
        if points:
            px, py = np.array(points).T / size - 0.5  # metres from the corner -> cell centres
            colour = VEHICLE_COLOURS[i % len(VEHICLE_COLOURS)]
            ax.plot(px, py, color=colour, linewidth=1.5, label=f"vehicle {sysid}")
            ax.plot(px[0], py[0], "o", color=START_COLOUR, markersize=7)
    ax.set_title(f"burnt area ({len(burnt)} cells) and paths driven; obstacles in yellow")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=4, fontsize=8, frameon=False)
    fig.tight_layout()
    fig.savefig(out_dir / "burnt_area.png", dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(8, 4))
    if growth:
        t, burning, burnt_count = np.array(growth).T
        ax.plot(t, burning, color=BURNT_COLOUR, label="burning")
        ax.plot(t, burnt_count, color="#444444", label="burnt out")
    ax.set_xlabel("drill time (s)")
    ax.set_ylabel("cells")
    ax.set_title("the fire over time")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out_dir / "fire_growth.png", dpi=110)
    plt.close(fig)
