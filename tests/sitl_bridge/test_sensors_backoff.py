"""Sensor repeats back off (issue 12: a front of unacknowledged nodes must not flood the network)
and still deliver (issue 11: an alert sent while ground control is down arrives once it
listens); a node that ground control stops listing sends at once; the simulator reads only the
newest incident list. The last three over real Zenoh on loopback."""

from __future__ import annotations

import time

import numpy as np
import pytest

import logs
from sitl_bridge._fire import FireParams
from sitl_bridge._sensors import SensorNetwork, SensorParams
from sitl_bridge._sim_process import Ignition, SimConfig
from tests.sitl_bridge.test_sim_process import (
    SITE,
    Alerts,
    _incidents,
    _running,
    _single_fuel_cell,
    _wait,
)


def _net(**params: object) -> SensorNetwork:
    return SensorNetwork(width=5, height=5, cell_size_m=10.0, rng=np.random.default_rng(0),
                         params=SensorParams(noise_c=0.0, **params))  # type: ignore[arg-type]  # fmt: skip


def _sends(net: SensorNetwork, i: int, until_s: float) -> list[float]:
    """The sim times node ``i`` sends at, stepping 1 s at a time."""
    out = []
    for t in np.arange(0.0, until_s + 1e-9, 1.0):
        if i in net.due(now_s=float(t)):
            net.mark_sent(i, now_s=float(t), payload_bytes=200)
            out.append(float(t))
    return out


def test_unacknowledged_repeats_double_up_to_the_longest_wait() -> None:
    net = _net(repeat_s=10.0)  # the longest wait is three times repeat_s unless set
    i = 12
    net.sense(burning=np.array([i]), now_s=0.0, dt_s=10.0)
    assert _sends(net, i, 200.0) == [0, 10, 30, 60, 90, 120, 150, 180]
    capped = _net(repeat_s=5.0, repeat_max_s=40.0)
    capped.sense(burning=np.array([i]), now_s=0.0, dt_s=10.0)
    assert _sends(capped, i, 160.0) == [0, 5, 15, 35, 75, 115, 155]
    with pytest.raises(ValueError, match="repeat_max_s"):
        SensorParams(repeat_s=10.0, repeat_max_s=5.0)


def test_a_node_dropped_from_the_list_sends_at_once_and_backs_off_from_the_start() -> None:
    net = _net(repeat_s=10.0)
    i = 12
    net.sense(burning=np.array([i]), now_s=0.0, dt_s=10.0)
    _sends(net, i, 65.0)  # waits of 10, 20, 30 s by now
    net.acknowledge(np.array([[2, 2]]))
    assert i not in net.due(now_s=500.0)  # listed: silent (its neighbours, unlisted, alert)
    # Its fire was pumped and is being checked: not listed, and it still burns.
    net.acknowledge(np.empty((0, 2), dtype=np.intp))
    assert i in net.due(now_s=66.0)
    net.mark_sent(i, now_s=66.0, payload_bytes=200)
    assert i not in net.due(now_s=75.0)
    assert i in net.due(now_s=76.0)  # repeat_s again, not the 30 s it had reached


def test_a_node_repeats_until_someone_listens_and_falls_quiet() -> None:
    # Ground control is down from the start (nobody lists the cell). The node's alert is
    # repeated, more and more rarely, and a subscriber that joins late still receives it.
    fire_cell = (3, 3)
    config = SimConfig(
        fire=FireParams(step_s=10.0, burn_time_s=10_000.0),
        sensors=SensorParams(repeat_s=10.0, relay="direct"),
        ignitions=(Ignition(cell=fire_cell, at_s=0.0),),
    )
    early, late = Alerts(), Alerts()
    subs: list[object] = []
    with _running(
        _single_fuel_cell(8, 8, fire_cell),
        config,
        speedup=50.0,
        setup=lambda c: subs.append(c.declare_subscriber(logs.key(SITE, "wsan/alerts/**"), early)),
    ) as run:
        assert _wait(lambda: len(early.of(fire_cell)) >= 1)
        time.sleep(3.0)  # 150 sim s with nobody acknowledging: 0, 10, 30, 60, 90, 120, 150
        subs.append(run.client.declare_subscriber(logs.key(SITE, "wsan/alerts/**"), late))
        assert _wait(lambda: len(late.of(fire_cell)) >= 1, timeout_s=10.0), (
            "an alert nobody acknowledged was not repeated for a late listener"
        )
        stamps = [a["sim_s"] for a in early.of(fire_cell)]
        gaps = np.diff(stamps)
        # Backing off: never faster than repeat_s, and at most 3 x repeat_s apart (the wall
        # clock of a loaded machine can stretch a gap by a step).
        assert len(stamps) >= 4
        assert gaps.min() >= 10.0 - 1e-6
        assert gaps[-1] >= 20.0
        assert gaps.max() <= 30.0 + 10.0 + 1e-6
        # Once listed, the node falls quiet.
        run.client.put(logs.key(SITE, "gcs/incidents"), _incidents([fire_cell]))
        time.sleep(1.0)
        settled = len(early.of(fire_cell))
        time.sleep(1.5)  # 75 sim s: more than two of its longest waits
        assert len(early.of(fire_cell)) == settled
        run.stop.set()
        run.finish()
    assert not early.bad and not late.bad


def test_the_simulator_acts_on_the_newest_incident_list_only() -> None:
    fire_cell = (3, 3)
    config = SimConfig(
        fire=FireParams(step_s=10.0, burn_time_s=10_000.0),
        sensors=SensorParams(repeat_s=10.0, relay="direct"),
        ignitions=(Ignition(cell=fire_cell, at_s=0.0),),
    )
    alerts = Alerts()
    subs: list[object] = []
    with _running(
        _single_fuel_cell(8, 8, fire_cell),
        config,
        speedup=20.0,
        setup=lambda c: subs.append(c.declare_subscriber(logs.key(SITE, "wsan/alerts/**"), alerts)),
    ) as run:
        assert _wait(lambda: len(alerts.of(fire_cell)) >= 1)
        key = logs.key(SITE, "gcs/incidents")
        # A burst of lists, the last of which names the cell, then a bad one after it: the
        # newest good list stands (the bad one is counted), and the node falls quiet.
        for _ in range(10):
            run.client.put(key, _incidents([(0, 0)]))
        run.client.put(key, _incidents([fire_cell]))
        run.client.put(key, b'{"version": 1}')
        assert _wait(lambda: run.sim.bad_payloads >= 1)
        time.sleep(0.5)
        settled = len(alerts.of(fire_cell))
        time.sleep(2.0)  # 40 sim s: at least one repeat if it were not acknowledged
        assert len(alerts.of(fire_cell)) == settled
        run.stop.set()
        run.finish()


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("repeat_max_s", 5.0, "repeat_max_s"),
        ("heat_radius_cells", -1, "must not be negative"),
        ("noise_c", -0.5, "must not be negative"),
        ("failure_rate_per_h", -1.0, "must not be negative"),
    ],
)
def test_bad_sensor_parameters_are_refused(field: str, value: float, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        SensorParams(**{field: value})  # type: ignore[arg-type]
