"""The simulator process over real Zenoh on loopback: alerts, acknowledgements, liveliness,
bursts, pumps, drill commands and the ground truth."""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest
import zenoh

import logs
from planners import Grid
from sitl_bridge._fire import BURNT, FireParams
from sitl_bridge._sensors import SensorParams
from sitl_bridge._sim_process import Ignition, SimConfig, SimProcess, SimSummary
from sitl_bridge._terrain import Terrain
from sitl_bridge._world import PumpParams

SITE = "t"


def _wait(pred: Callable[[], bool], timeout_s: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(0.01)
    return pred()


def _channel() -> Any:
    return zenoh.handlers.FifoChannel(100_000)


@dataclass
class Running:
    sim: SimProcess
    client: Any
    stop: threading.Event
    thread: threading.Thread
    result: list[SimSummary] = field(default_factory=list)

    def finish(self, timeout_s: float = 30.0) -> SimSummary:
        self.thread.join(timeout_s)
        assert not self.thread.is_alive(), "the simulator did not stop"
        return self.result[0]

    def ask(self, verb: str, body: bytes | dict[str, Any]) -> tuple[bool, dict[str, Any]]:
        payload = body if isinstance(body, bytes) else json.dumps(body).encode()
        replies = list(
            self.client.get(logs.key(SITE, f"sim/cmd/{verb}"), payload=payload, timeout=10.0)
        )
        assert len(replies) == 1
        reply = replies[0]
        assert reply.ok is not None  # refusals too are normal replies, saying ok false
        data = logs.decode(f"sim/cmd/{verb}/reply", reply.ok.payload.to_bytes())
        return bool(data["ok"]), data


@contextmanager
def _running(
    terrain: Terrain, config: SimConfig, *, speedup: float = 50.0, setup: Callable[[Any], None]
) -> Iterator[Running]:
    endpoint = logs.free_tcp_endpoint()
    with logs.open_session(logs.ZenohOptions(site=SITE, listen=(endpoint,))) as client:
        setup(client)
        sim = SimProcess(
            terrain,
            config=config,
            options=logs.ZenohOptions(site=SITE, connect=(endpoint,)),
            clock=logs.SimClock(speedup=speedup),
        )
        stop = threading.Event()
        running = Running(sim=sim, client=client, stop=stop, thread=threading.Thread(target=id))
        running.thread = threading.Thread(target=lambda: running.result.append(sim.run(stop)))
        try:
            # Let the sessions meet and the simulator's declarations arrive (its liveliness
            # tokens are declared after its queryables and subscribers) before the first step.
            # (A liveliness query for more tokens than its channel holds never ends: give it
            # room for all of them.)
            tokens = logs.key(SITE, "wsan/nodes/**")
            assert _wait(lambda: len(list(client.liveliness().get(tokens, _channel(), timeout=1))))
            running.thread.start()
            yield running
        finally:
            stop.set()
            if running.thread.is_alive():
                running.thread.join(30.0)
            sim.close()


def _open(width: int, height: int) -> Terrain:
    return Terrain.from_grid(Grid.from_occupancy(np.zeros((height, width), dtype=bool)))


def _single_fuel_cell(width: int, height: int, cell: tuple[int, int]) -> Terrain:
    """Rock everywhere but one cell, so one fire burns in place."""
    occupied = np.ones((height, width), dtype=bool)
    occupied[cell[1], cell[0]] = False
    return Terrain.from_grid(Grid.from_occupancy(occupied))


class Alerts:
    """A subscriber that validates every alert and keeps them."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.items: list[dict[str, Any]] = []
        self.bad: list[str] = []

    def __call__(self, sample: Any) -> None:
        try:
            obj = logs.decode(logs.suffix_of(SITE, str(sample.key_expr)), sample.payload.to_bytes())
        except logs.PayloadError as exc:
            self.bad.append(str(exc))
            return
        with self.lock:
            self.items.append(obj)

    def of(self, cell: tuple[int, int]) -> list[dict[str, Any]]:
        with self.lock:
            return [a for a in self.items if (a["x"], a["y"]) == cell]

    def count(self) -> int:
        with self.lock:
            return len(self.items)


def _incidents(cells: list[tuple[int, int]]) -> bytes:
    obj = {
        "version": 1,
        "stamp_ns": time.time_ns(),
        "incidents": [
            {
                "id": "inc-1",
                "cells": [list(c) for c in cells],
                "state": "new",
                "first_seen_ns": time.time_ns(),
                "reported_by": [],
            }
        ],
    }
    return logs.encode("gcs/incidents", obj)


def test_alerts_repeat_until_ground_control_acknowledges() -> None:
    fire_cell = (3, 3)
    alerts = Alerts()
    subs: list[Any] = []
    config = SimConfig(
        fire=FireParams(step_s=10.0, burn_time_s=10_000.0),
        sensors=SensorParams(repeat_s=10.0),
        ignitions=(Ignition(cell=fire_cell, at_s=0.0),),
    )
    with _running(
        _single_fuel_cell(8, 8, fire_cell),
        config,
        setup=lambda c: subs.append(c.declare_subscriber(logs.key(SITE, "wsan/alerts/**"), alerts)),
    ) as run:
        assert _wait(lambda: len(alerts.of(fire_cell)) >= 3)
        first = alerts.of(fire_cell)
        assert [a["seq"] for a in first[:3]] == [0, 1, 2]
        assert first[0]["rule"] == "threshold"
        assert first[0]["relay"] == {
            "via": "cluster_head",
            "cluster_head": 3,
            "quadrant": 3,
            "actor": 1,
        }
        # A neighbour feels it too (duplicates are for ground control to drop).
        assert _wait(lambda: len(alerts.of((4, 4))) >= 1)
        run.client.put(logs.key(SITE, "gcs/incidents"), _incidents([fire_cell]))
        time.sleep(0.6)  # three steps at 50x: the ack is in, alerts in flight have landed
        settled = len(alerts.of(fire_cell))
        neighbour = len(alerts.of((4, 4)))
        time.sleep(1.0)
        assert len(alerts.of(fire_cell)) == settled, "an acknowledged node kept repeating"
        assert len(alerts.of((4, 4))) > neighbour, "an unacknowledged node stopped"
        run.stop.set()
        run.finish()
    assert not alerts.bad


def test_node_failure_drops_its_liveliness_token() -> None:
    events: list[tuple[str, str]] = []
    lock = threading.Lock()

    def on_token(sample: Any) -> None:
        with lock:
            events.append((str(sample.kind), str(sample.key_expr)))

    subs: list[Any] = []
    config = SimConfig(fire=FireParams(step_s=10.0, burn_time_s=10.0))
    with _running(
        _open(6, 6),
        config,
        setup=lambda c: subs.append(
            c.liveliness().declare_subscriber(
                logs.key(SITE, "wsan/nodes/**"), on_token, history=True
            )
        ),
    ) as run:
        assert _wait(lambda: len(events) >= 36)
        target = logs.key(SITE, "wsan/nodes/2/5")
        ok, reply = run.ask("fail", {"version": 1, "cells": [[2, 5]]})
        assert ok
        assert reply["result"] == {"failed": 1}
        assert _wait(lambda: ("SampleKind.DELETE", target) in events)
        alive = [
            str(r.ok.key_expr)
            for r in run.client.liveliness().get(logs.key(SITE, "wsan/nodes/**"), _channel())
        ]
        assert len(alive) == 35
        assert target not in alive
        run.stop.set()
        summary = run.finish()
    assert summary.nodes_alive == 35
    assert not summary.node_alive[5, 2]
    # The coverage hole is in the ground truth too.
    world = logs.decode("sim/world", logs.encode("sim/world", run.sim.world_payload()))
    assert world["nodes_failed"] == [[2, 5]]


def test_a_burst_of_alerts_is_not_lost() -> None:
    # 60 x 60 cells alight at once: every node alerts in the same step.
    width = height = 60
    alerts = Alerts()
    subs: list[Any] = []
    config = SimConfig(
        fire=FireParams(step_s=10.0, burn_time_s=10_000.0),
        sensors=SensorParams(repeat_s=1e6, relay="corner"),
        ignitions=tuple(Ignition(cell=(x, y)) for x in range(width) for y in range(height)),
        duration_s=20.0,
    )
    with _running(
        _open(width, height),
        config,
        setup=lambda c: subs.append(c.declare_subscriber(logs.key(SITE, "wsan/alerts/**"), alerts)),
    ) as run:
        summary = run.finish()
        assert summary.alerts_sent == width * height
        assert _wait(lambda: alerts.count() >= summary.alerts_sent, 10.0)
    assert alerts.count() == width * height
    assert len({(a["x"], a["y"]) for a in alerts.items}) == width * height
    assert not alerts.bad


def test_a_vehicle_pumping_beside_a_fire_puts_it_out() -> None:
    fire_cell = (5, 5)
    config = SimConfig(
        fire=FireParams(step_s=10.0, burn_time_s=10_000.0),
        pump=PumpParams(reach_m=2.0, extinguish_time_s=30.0),
        ignitions=(Ignition(cell=fire_cell),),
    )
    with _running(_single_fuel_cell(10, 10, fire_cell), config, setup=lambda c: None) as run:
        vehicle_key = logs.key(SITE, "sim/vehicles/7")

        def publish(pump_on: bool) -> None:
            msg = {
                "version": 1,
                "sysid": 7,
                "stamp_ns": time.time_ns(),
                "sim_s": run.sim.clock.sim_s(),
                "lat_deg": 0.0,
                "lon_deg": 0.0,
                "x_m": 5.5,
                "y_m": 4.2,  # beside the cell's centre (5.5, 5.5), within reach
                "heading_deg": 0.0,
                "speed_m_s": 0.0,
                "pump_on": pump_on,
            }
            run.client.put(vehicle_key, logs.encode("sim/vehicles/7", msg))

        # Pump off: the fire keeps burning.
        for _ in range(10):
            publish(False)
            time.sleep(0.05)
        assert run.sim.world.fire.burning_count() == 1
        assert _wait(lambda: (publish(True), run.sim.world.fire.extinguished == 1)[1], 10.0)
        run.stop.set()
        summary = run.finish()
    assert summary.history[-1].extinguished == 1
    assert summary.history[-1].burning == 0
    assert run.sim.world.fire.state[5, 5] == BURNT


def test_drill_commands_reply_with_results_or_typed_errors() -> None:
    config = SimConfig(fire=FireParams(step_s=10.0, burn_time_s=10_000.0))
    with _running(_open(12, 12), config, setup=lambda c: None) as run:
        ok, reply = run.ask("ignite", {"version": 1, "cells": [[1, 1], [2, 2]]})
        assert ok
        assert reply["result"] == {"ignited": 2}
        ok, reply = run.ask("wind", {"version": 1, "speed_m_s": 6.5, "from_deg": 450})
        assert ok
        assert reply["result"] == {"speed_m_s": 6.5, "from_deg": 90.0}
        ok, reply = run.ask("block", {"version": 1, "cells": [[8, 8], [8, 9]], "firebreak": True})
        assert ok
        assert reply["result"]["blocked"] == 2
        # Bad requests: typed errors, nothing changed.
        for verb, body, code in (
            ("ignite", {"version": 1, "cells": [[12, 0]]}, "out_of_grid"),
            ("ignite", {"version": 1, "cells": [[8, 8]]}, "no_fuel"),
            ("ignite", b"{not json", "bad_request"),
            ("wind", {"version": 1, "speed_m_s": -3, "from_deg": 0}, "bad_request"),
            ("block", {"version": 1}, "bad_request"),
        ):
            ok, reply = run.ask(verb, body)
            assert not ok, verb
            assert reply["error"]["code"] == code, reply
        run.stop.set()
        run.finish()
    assert run.sim.world.fire.wind.speed_m_s == 6.5
    assert run.sim.world.blocked_added == [(8, 8), (8, 9)]


def test_the_world_publishes_its_ground_truth() -> None:
    worlds: list[dict[str, Any]] = []

    def on_world(sample: Any) -> None:
        worlds.append(logs.decode("sim/world", sample.payload.to_bytes()))

    subs: list[Any] = []
    config = SimConfig(
        fire=FireParams(step_s=10.0, burn_time_s=30.0),
        ignitions=(Ignition(cell=(10, 10), at_s=0.0),),
        world_period_s=0.1,
    )
    with _running(
        _open(20, 20),
        config,
        setup=lambda c: subs.append(c.declare_subscriber(logs.key(SITE, "sim/world"), on_world)),
    ) as run:
        assert _wait(lambda: any(w["burnt_count"] > 0 for w in worlds))
        run.stop.set()
        run.finish()
    last = worlds[-1]
    assert (last["width"], last["height"], last["nodes_total"]) == (20, 20, 400)
    assert last["burning_count"] == len(last["burning"])
    assert all(0 <= x < 20 and 0 <= y < 20 for x, y in last["burning"])
    assert last["wind"] == {"speed_m_s": 0.0, "from_deg": 0.0}


def test_bad_vehicle_payloads_are_counted_and_dropped() -> None:
    config = SimConfig(fire=FireParams(step_s=10.0, burn_time_s=10.0))
    with _running(_open(5, 5), config, setup=lambda c: None) as run:
        run.client.put(logs.key(SITE, "sim/vehicles/3"), b'{"version": 1, "sysid": 3}')
        assert _wait(lambda: run.sim.bad_payloads == 1)
        run.stop.set()
        run.finish()
    assert run.sim.world.vehicles == {}


@pytest.mark.parametrize("relay", ["corner", "direct"])
def test_alert_relay_fields_per_mode(relay: str) -> None:
    alerts = Alerts()
    subs: list[Any] = []
    config = SimConfig(
        fire=FireParams(step_s=10.0, burn_time_s=10_000.0),
        sensors=SensorParams(relay=relay),  # type: ignore[arg-type]
        ignitions=(Ignition(cell=(7, 1)),),
    )
    with _running(
        _single_fuel_cell(9, 9, (7, 1)),
        config,
        setup=lambda c: subs.append(c.declare_subscriber(logs.key(SITE, "wsan/alerts/**"), alerts)),
    ) as run:
        assert _wait(lambda: len(alerts.of((7, 1))) >= 1)
        run.stop.set()
        run.finish()
    expected = {"via": "corner", "corner": [8, 0]} if relay == "corner" else {"via": "direct"}
    assert alerts.of((7, 1))[0]["relay"] == expected


@pytest.mark.parametrize(("period_s", "expect"), [(0.0, 0), (20.0, 48)])
def test_readings_are_off_by_default_and_flow_at_their_rate(period_s: float, expect: int) -> None:
    readings: list[dict[str, Any]] = []

    def on_reading(sample: Any) -> None:
        suffix = logs.suffix_of(SITE, str(sample.key_expr))
        readings.append(logs.decode(suffix, sample.payload.to_bytes()))

    subs: list[Any] = []
    config = SimConfig(
        fire=FireParams(step_s=10.0, burn_time_s=10.0),
        readings_period_s=period_s,
        duration_s=60.0,
    )
    assert SimConfig().readings_period_s == 0.0
    with _running(
        _open(4, 4),
        config,
        setup=lambda c: subs.append(
            c.declare_subscriber(logs.key(SITE, "wsan/readings/**"), on_reading)
        ),
    ) as run:
        summary = run.finish()
        assert _wait(lambda: len(readings) >= expect)
        time.sleep(0.2)
    assert summary.readings_sent == expect
    assert len(readings) == expect
    if expect:
        # Every node, at 20, 40 and 60 s.
        assert sorted({r["sim_s"] for r in readings}) == [20.0, 40.0, 60.0]
        every = {(x, y) for x in range(4) for y in range(4)}
        assert {(r["x"], r["y"]) for r in readings} == every
        assert all(abs(r["temperature_c"] - 25.0) < 5.0 for r in readings)
