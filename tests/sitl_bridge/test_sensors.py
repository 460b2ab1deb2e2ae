"""The sensor network in bulk: temperature, the two alert rules, relays, energy and failures."""

from __future__ import annotations

import math

import numpy as np
import pytest

import logs
from sitl_bridge._sensors import (
    E_ELEC_J_PER_BIT,
    EPS_AMP_J_PER_BIT_M2,
    SensorNetwork,
    SensorParams,
)


def _net(width: int = 10, height: int = 10, **params: object) -> SensorNetwork:
    return SensorNetwork(
        width=width,
        height=height,
        cell_size_m=10.0,
        rng=np.random.default_rng(0),
        params=SensorParams(**params),  # type: ignore[arg-type]
    )


def _flat(net: SensorNetwork, x: int, y: int) -> int:
    return y * net.width + x


def test_one_node_per_cell_centre() -> None:
    # Thesis ch. 4.3: n^2 nodes for n x n cells, not the (n + 1)^2 of grid points.
    net = _net(7, 7)
    assert net.size == 49 == net.alive_count()


def test_no_fire_no_alert_over_a_long_quiet_spell() -> None:
    net = _net(100, 100)
    for k in range(1, 200):
        net.sense(burning=np.empty(0, dtype=np.intp), now_s=10.0 * k, dt_s=10.0)
        assert not net.alerting.any()
    assert abs(float(net.temperature_c.mean()) - 25.0) < 0.05


def test_the_burning_cells_node_alerts_on_its_threshold() -> None:
    net = _net()
    fire = np.array([_flat(net, 4, 6)])
    net.sense(burning=fire, now_s=10.0, dt_s=10.0)
    i = _flat(net, 4, 6)
    assert i in net.due(now_s=10.0)
    alert = net.alert(i, stamp_ns=123)
    assert alert is not None
    assert (alert["x"], alert["y"], alert["rule"]) == (4, 6, "threshold")
    assert alert["temperature_c"] == pytest.approx(325.0, abs=3.0)
    logs.decode("wsan/alerts/4/6", logs.encode("wsan/alerts/4/6", alert))
    # Far nodes stay quiet.
    assert not net.alerting[_flat(net, 0, 0)]


def test_rate_of_rise_catches_a_fire_below_the_threshold() -> None:
    # A weak fire: the node reads 25 + 20 C, under 57 C, but it rose 20 C in one step.
    net = _net(fire_rise_c=20.0)
    i = _flat(net, 5, 5)
    net.sense(burning=np.array([i]), now_s=10.0, dt_s=10.0)
    assert net.alerting[i]
    alert = net.alert(i, stamp_ns=0)
    assert alert is not None
    assert alert["rule"] == "rate_of_rise"
    assert alert["rise_c_per_min"] >= 8.3
    # The same fire with the rate-of-rise rule off raises nothing.
    quiet = _net(fire_rise_c=20.0, rise_c_per_min=math.inf)
    quiet.sense(burning=np.array([i]), now_s=10.0, dt_s=10.0)
    assert not quiet.alerting.any()


def test_a_latched_alert_repeats_until_acknowledged_and_clears_when_cool() -> None:
    net = _net(repeat_s=10.0)
    i = _flat(net, 2, 2)
    burning = np.array([i])
    net.sense(burning=burning, now_s=10.0, dt_s=10.0)
    net.mark_sent(i, now_s=10.0, payload_bytes=200)
    assert i not in net.due(now_s=15.0)
    assert i in net.due(now_s=20.0)
    assert net.acknowledge(np.array([[2, 2]])) == 1
    assert i not in net.due(now_s=30.0)
    # The incident list no longer names it while it still burns: it is reported again.
    net.acknowledge(np.empty((0, 2), dtype=np.intp))
    assert i in net.due(now_s=30.0)
    for k in range(4, 30):
        net.sense(burning=np.empty(0, dtype=np.intp), now_s=10.0 * k, dt_s=10.0)
    assert not net.alerting[i]


def test_cluster_head_packets_follow_the_thesis() -> None:
    net = _net(10, 10)
    # Quadrants about the centre (Algorithm 1): NE 1, NW 2, SW 3, SE 4.
    cases = {(7, 8): 1, (1, 9): 2, (0, 0): 3, (9, 2): 4}
    for (x, y), q in cases.items():
        fields = net.relay_fields(_flat(net, x, y))
        assert fields == {"via": "cluster_head", "cluster_head": q, "quadrant": q, "actor": 1}
    # The cluster head of quadrant 1 sits at its outer corner; when it fails its members go
    # to the nearest live one.
    net.fail_index(np.array([_flat(net, 9, 9)]))
    fields = net.relay_fields(_flat(net, 7, 8))
    assert fields is not None
    assert fields["quadrant"] == 1
    assert fields["cluster_head"] in (2, 4)
    net.fail_index(np.array([_flat(net, 0, 9), _flat(net, 0, 0), _flat(net, 9, 0)]))
    assert net.relay_fields(_flat(net, 7, 8)) is None
    assert net.alert(_flat(net, 7, 8), stamp_ns=0) is None


def test_corner_nodes_take_the_nearest_corner() -> None:
    net = _net(10, 10, relay="corner")
    assert net.relay_fields(_flat(net, 8, 1)) == {"via": "corner", "corner": [9, 0]}
    assert net.relay_fields(_flat(net, 2, 7)) == {"via": "corner", "corner": [0, 9]}
    assert _net(relay="direct").relay_fields(0) == {"via": "direct"}
    with pytest.raises(ValueError, match="relay"):
        SensorParams(relay="mesh")  # type: ignore[arg-type]


def test_every_transmission_drains_the_first_order_radio_model() -> None:
    net = _net(10, 10, uplink_m=100.0)
    i = _flat(net, 2, 1)  # quadrant 3: its cluster head is (0, 0), sqrt(5) cells away
    ch = _flat(net, 0, 0)
    node0, ch0 = net.battery_j[i], net.battery_j[ch]
    net.transmit(i, payload_bytes=250)
    bits = 2000
    hop_m = math.hypot(2, 1) * 10.0
    assert node0 - net.battery_j[i] == pytest.approx(
        bits * (E_ELEC_J_PER_BIT + EPS_AMP_J_PER_BIT_M2 * hop_m**2)
    )
    assert ch0 - net.battery_j[ch] == pytest.approx(
        bits * (2 * E_ELEC_J_PER_BIT + EPS_AMP_J_PER_BIT_M2 * 100.0**2)
    )


def test_an_empty_battery_fails_the_node() -> None:
    net = _net(10, 10, battery_j=0.001)
    i = _flat(net, 4, 4)
    sends = 0
    while net.alive[i]:
        net.transmit(i, payload_bytes=250)
        sends += 1
    assert 1 < sends < 100
    assert net.battery_j[i] == 0.0
    assert (4, 4) not in net.token_cells()


def test_random_failures_follow_the_rate() -> None:
    net = _net(100, 100, failure_rate_per_h=3600.0 * math.log(2) / 10.0)  # half-life 10 s
    net.sense(burning=np.empty(0, dtype=np.intp), now_s=10.0, dt_s=10.0)
    assert net.alive_count() == pytest.approx(5000, rel=0.05)


def test_tokens_per_node_on_small_forests_per_relay_on_large_ones() -> None:
    small = _net(10, 10)
    assert len(small.token_cells()) == 100
    large = _net(200, 200, max_node_tokens=10_000)
    assert large.token_cells() == {(0, 0), (199, 0), (0, 199), (199, 199)}
    large.fail_index(np.array([0]))
    assert (0, 0) not in large.token_cells()
