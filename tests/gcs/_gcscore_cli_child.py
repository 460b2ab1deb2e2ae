"""``fireline gcs`` with the in-test rover in place of the MAVLink link (run as a process)."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from gcs.cli import _gcs
from gcs.cli._main import main
from planners import Georef, Grid
from tests.gcs._gcscore_rover import FakeRover, factory_for


def rover_factory(args: argparse.Namespace) -> tuple[Any, Any]:
    georef = Georef(
        origin_lat_deg=args.origin[0], origin_lon_deg=args.origin[1], cell_size_m=args.cell_size
    )
    grid = Grid.from_file(args.map, georef=georef)
    rovers = {
        c: FakeRover(sysid=i + 1, grid=grid, cell=(0, 0), speedup=30.0)
        for i, c in enumerate(args.vehicle)
    }
    return factory_for(rovers), None


if __name__ == "__main__":
    _gcs._link_factory = rover_factory  # type: ignore[assignment]
    sys.exit(main(sys.argv[1:]))
