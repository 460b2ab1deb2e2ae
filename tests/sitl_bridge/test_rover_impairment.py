"""Link impairment: seeded, per message, in both directions."""

from __future__ import annotations

import itertools
import random
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mav

from logs import SimClock
from sitl_bridge import ImpairedQueue, Impairment, RoverConfig, RoverConfigError, running_rover
from tests.sitl_bridge.rover_client import Client


def through(imp: Impairment, n: int = 10_000, seed: int = 3) -> list[tuple[float, int]]:
    q: ImpairedQueue[int] = ImpairedQueue(imp, random.Random(seed))
    out: list[tuple[float, int]] = []
    for i in range(n):
        now = i * 0.001
        q.push(i, now_s=now)
        out += [(now, m) for m in q.pop_due(now_s=now)]
    out += [(1e9, m) for m in q.pop_due(now_s=1e9)]
    return out


def test_drop_rate_is_close_to_the_probability() -> None:
    got = through(Impairment(drop=0.2))
    assert 0.78 <= len(got) / 10_000 <= 0.82
    assert [m for _, m in got] == sorted(m for _, m in got)


def test_same_seed_same_losses() -> None:
    imp = Impairment(drop=0.3, duplicate=0.1, reorder=0.1, latency_s=0.002)
    assert through(imp, seed=5) == through(imp, seed=5)
    assert through(imp, seed=5) != through(imp, seed=6)


def test_duplicates_arrive_twice() -> None:
    got = [m for _, m in through(Impairment(duplicate=0.25))]
    extra = len(got) - len(set(got))
    assert 2300 <= extra <= 2700
    assert set(got) == set(range(10_000))


def test_reordering_lets_later_messages_overtake() -> None:
    got = [m for _, m in through(Impairment(reorder=0.1))]
    inversions = sum(1 for a, b in itertools.pairwise(got) if b < a)
    assert inversions > 500
    assert sorted(got) == list(range(10_000))


def test_latency_holds_every_message_back() -> None:
    got = through(Impairment(latency_s=0.05), n=1000)
    assert all(t >= m * 0.001 + 0.05 - 1e-9 for t, m in got)


@pytest.mark.parametrize(
    "kwargs", [{"drop": 1.5}, {"duplicate": -0.1}, {"reorder": float("nan")}, {"latency_s": -1}]
)
def test_bad_impairment_is_refused(kwargs: dict[str, float]) -> None:
    with pytest.raises(RoverConfigError):
        Impairment(**kwargs)  # type: ignore[arg-type]


def test_latency_applies_in_both_directions_of_a_real_link() -> None:
    config = RoverConfig(port=0, impairment=Impairment(latency_s=0.1, seed=1))
    with running_rover(config, SimClock(speedup=1.0)) as sim, Client(sim.port) as gcs:
        assert gcs.recv("HEARTBEAT") is not None
        began = time.monotonic()
        ack = gcs.command(mav.MAV_CMD_NAV_TAKEOFF)
        rtt = time.monotonic() - began
    assert ack.result == mav.MAV_RESULT_UNSUPPORTED
    assert 0.2 <= rtt < 0.6
