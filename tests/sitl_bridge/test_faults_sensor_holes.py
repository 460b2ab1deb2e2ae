"""Sensor nodes failing (the thesis's "replacement of failed nodes"): the failed node's
liveliness token goes, so the operator sees the coverage hole, and a fire that starts in the
hole is still reported, by a neighbour that feels its heat."""

from __future__ import annotations

from typing import Any

import logs
from sitl_bridge._fire import FireParams
from sitl_bridge._sensors import SensorParams
from sitl_bridge._sim_process import Ignition, SimConfig
from tests.sitl_bridge.test_sim_process import SITE, Alerts, _running, _single_fuel_cell, _wait


def test_a_fire_in_a_coverage_hole_is_found_by_a_neighbour() -> None:
    fire = (3, 3)
    alerts = Alerts()
    nodes: list[tuple[str, str]] = []
    subs: list[Any] = []

    def setup(client: Any) -> None:
        subs.append(client.declare_subscriber(logs.key(SITE, "wsan/alerts/**"), alerts))
        subs.append(client.liveliness().declare_subscriber(
            logs.key(SITE, "wsan/nodes/**"),
            lambda s: nodes.append((str(s.kind), str(s.key_expr))), history=True))  # fmt: skip

    config = SimConfig(
        fire=FireParams(step_s=10.0, burn_time_s=10_000.0),
        sensors=SensorParams(repeat_s=10.0),
        # Sim time: 50x, so the node fails about a second of wall time before the fire starts.
        ignitions=(Ignition(cell=fire, at_s=100.0),),
    )
    with _running(_single_fuel_cell(8, 8, fire), config, setup=setup) as run:
        ok, reply = run.ask("fail", {"version": 1, "cells": [list(fire)]})
        assert ok and reply["result"] == {"failed": 1}
        hole = logs.key(SITE, f"wsan/nodes/{fire[0]}/{fire[1]}")
        assert _wait(lambda: ("SampleKind.DELETE", hole) in nodes)
        assert _wait(lambda: any(alerts.of(c) for c in _around(fire)), 20.0), "nobody saw it"
        assert not alerts.of(fire), "a failed node reported"
        near = [a for c in _around(fire) for a in alerts.of(c)]
        assert near[0]["temperature_c"] > 0
        run.stop.set()
        summary = run.finish()
    assert not summary.node_alive[fire[1], fire[0]]
    assert not alerts.bad


def _around(cell: tuple[int, int]) -> list[tuple[int, int]]:
    x, y = cell
    return [(x + dx, y + dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if (dx, dy) != (0, 0)]
