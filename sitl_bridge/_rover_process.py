"""One simulated rover as a process: its MAVLink server, the world over Zenoh, its ground truth.

The rover learns the world as any separate process would: the map file it was started with and
``sim/world`` over Zenoh (``blocked_added`` cells become obstacles). It publishes its true
position and pump state on ``sim/vehicles/<sysid>`` (``fireline.sim.Vehicle``) a few times a
second and whenever the pump changes, with congestion control BLOCK so the world never misses
a pump switching. Without Zenoh peers it still runs: a peer session needs nobody to talk to.
"""

from __future__ import annotations

import contextlib
import logging
import queue
import signal
import threading
from collections.abc import Callable, Iterator
from typing import Any

from logs import LogError, SimClock, ZenohOptions, decode, encode, key, open_session
from planners import Georef, Grid
from sitl_bridge._rover import Obstacles
from sitl_bridge._rover_mavlink import RoverConfig, RoverSim
from sitl_bridge._sitl_attach import SitlAttach

log = logging.getLogger(__name__)

WORLD_KEY = "sim/world"


def vehicle_key(sysid: int) -> str:
    """The key suffix of a vehicle's ground truth.

    >>> vehicle_key(3)
    'sim/vehicles/3'
    """
    return f"sim/vehicles/{sysid}"


@contextlib.contextmanager
def zenoh_world(
    options: ZenohOptions,
) -> Iterator[tuple[queue.SimpleQueue[dict[str, Any]], Callable[[dict[str, Any]], None]]]:
    """A Zenoh session for a vehicle: the world updates it receives (a queue the vehicle's loop
    drains) and the function that publishes its truth on ``sim/vehicles/<sysid>``."""
    import zenoh

    updates: queue.SimpleQueue[dict[str, Any]] = queue.SimpleQueue()

    def on_world(sample: Any) -> None:
        # Zenoh's thread: validate here, hand over through the queue.
        try:
            updates.put(decode(WORLD_KEY, sample.payload.to_bytes()))
        except LogError as exc:
            log.warning("ignored %s", exc)

    with open_session(options) as session:
        subscriber = session.declare_subscriber(key(options.site, WORLD_KEY), on_world)
        publishers: dict[int, Any] = {}

        def publish(truth: dict[str, Any]) -> None:
            sysid = int(truth["sysid"])
            if sysid not in publishers:
                publishers[sysid] = session.declare_publisher(
                    key(options.site, vehicle_key(sysid)),
                    congestion_control=zenoh.CongestionControl.BLOCK,
                )
            publishers[sysid].put(encode(vehicle_key(sysid), truth))

        try:
            yield updates, publish
        finally:
            for publisher in publishers.values():
                publisher.undeclare()
            subscriber.undeclare()


def _stop_on_signals(stop: threading.Event) -> None:
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda *_: stop.set())


def run_rover(
    config: RoverConfig,
    clock: SimClock,
    *,
    zenoh: ZenohOptions | None,
    stop: threading.Event | None = None,
    on_ready: Callable[[RoverSim], None] | None = None,
) -> int:
    """Run one rover until ``stop`` is set (or SIGINT/SIGTERM in the main thread)."""
    stop = stop or threading.Event()
    _stop_on_signals(stop)
    with contextlib.ExitStack() as stack:
        updates: queue.SimpleQueue[dict[str, Any]] | None = None
        publish: Callable[[dict[str, Any]], None] | None = None
        if zenoh is not None:
            updates, publish = stack.enter_context(zenoh_world(zenoh))
        sim = RoverSim(config, clock, world_updates=updates, publish=publish)
        stack.callback(sim.close)
        if on_ready is not None:
            on_ready(sim)
        sim.run(stop)
    return 0


def run_attach(
    connection: str,
    *,
    grid: Grid | None,
    georef: Georef,
    clock: SimClock,
    zenoh: ZenohOptions,
    stop: threading.Event | None = None,
) -> int:
    """Bridge an external SITL vehicle into the world until ``stop`` (or SIGINT/SIGTERM)."""
    stop = stop or threading.Event()
    _stop_on_signals(stop)
    obstacles = Obstacles(grid)
    with zenoh_world(zenoh) as (updates, publish):

        def publish_with_world(truth: dict[str, Any]) -> None:
            while True:
                try:
                    world = updates.get_nowait()
                except queue.Empty:
                    break
                obstacles.add((int(c[0]), int(c[1])) for c in world.get("blocked_added", []))
            publish(truth)

        with SitlAttach(
            connection, georef=georef, obstacles=obstacles, clock=clock, publish=publish_with_world
        ) as attach:
            attach.run(stop)
    return 0
