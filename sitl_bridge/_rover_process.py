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
from sitl_bridge._rover_mavlink import RoverConfig, RoverSim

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
    options: ZenohOptions, sysid: int
) -> Iterator[tuple[queue.SimpleQueue[dict[str, Any]], Callable[[dict[str, Any]], None]]]:
    """A Zenoh session for one rover: the world updates it receives (a queue the rover's loop
    drains) and the function that publishes its truth."""
    import zenoh

    updates: queue.SimpleQueue[dict[str, Any]] = queue.SimpleQueue()
    suffix = vehicle_key(sysid)

    def on_world(sample: Any) -> None:
        # Zenoh's thread: validate here, hand over through the queue.
        try:
            updates.put(decode(WORLD_KEY, sample.payload.to_bytes()))
        except LogError as exc:
            log.warning("ignored %s", exc)

    with open_session(options) as session:
        subscriber = session.declare_subscriber(key(options.site, WORLD_KEY), on_world)
        publisher = session.declare_publisher(
            key(options.site, suffix), congestion_control=zenoh.CongestionControl.BLOCK
        )

        def publish(truth: dict[str, Any]) -> None:
            publisher.put(encode(suffix, truth))

        try:
            yield updates, publish
        finally:
            publisher.undeclare()
            subscriber.undeclare()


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
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda *_: stop.set())
    with contextlib.ExitStack() as stack:
        updates: queue.SimpleQueue[dict[str, Any]] | None = None
        publish: Callable[[dict[str, Any]], None] | None = None
        if zenoh is not None:
            updates, publish = stack.enter_context(zenoh_world(zenoh, config.sysid))
        sim = RoverSim(config, clock, world_updates=updates, publish=publish)
        stack.callback(sim.close)
        if on_ready is not None:
            on_ready(sim)
        sim.run(stop)
    return 0
