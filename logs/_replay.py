"""Re-publish a recording's Zenoh traffic at its recorded pace (``fireline replay``).

What is replayed: every channel that holds Zenoh traffic -- the channel metadata names its key
(``zenoh_key``), or, in a file Fireline did not write, its topic is a key under ``fireline/``.
Derived channels (topics starting with ``/``: decoded MAVLink, Foxglove messages) are never
published. The bytes are published exactly as recorded (invalid payloads included: they were
part of the drill), with congestion control BLOCK so a burst is not thinned out.

Pace: a message recorded ``dt`` after the first replayed one is published ``dt / rate`` after
the replay started, on the monotonic clock; ``rate=0`` publishes as fast as possible.
``--site NEW`` rewrites ``fireline/<old>/...`` to ``fireline/<NEW>/...`` so a replay can never
be taken for live traffic.
"""

from __future__ import annotations

import itertools
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

from logs._errors import RecordingError
from logs._inspect import start_time_ns
from logs._read import RecordedMessage, ordered_messages, topic_matches
from logs._zenoh import PREFIX, check_site

Publish = Callable[[str, bytes], None]
Progress = Callable[[int, int, float], None]


@dataclass(frozen=True, slots=True, kw_only=True)
class ReplayReport:
    published: int
    passes: int
    wall_s: float


def zenoh_key(msg: RecordedMessage) -> str | None:
    """The Zenoh key a recorded message was received on, or None for a derived channel.

    >>> from logs._read import ChannelInfo
    >>> ch = ChannelInfo(id=1, topic="/fix/sim/1", message_encoding="json",
    ...                  schema_name="foxglove.LocationFix", schema_encoding="jsonschema")
    >>> zenoh_key(RecordedMessage(channel=ch, log_time_ns=0, publish_time_ns=0, sequence=0,
    ...                           data=b"")) is None
    True
    """
    key = msg.channel.metadata.get("zenoh_key")
    if key:
        return key
    if msg.topic.startswith(f"{PREFIX}/") and "derived_from" not in msg.channel.metadata:
        return msg.topic
    return None


def rekey(key: str, site: str | None) -> str:
    """Move a key to another site.

    >>> rekey("fireline/drill/wsan/alerts/3/4", "replay")
    'fireline/replay/wsan/alerts/3/4'
    """
    if site is None:
        return key
    parts = key.split("/", 2)
    if len(parts) < 3 or parts[0] != PREFIX:
        return key
    return f"{PREFIX}/{check_site(site)}/{parts[2]}"


def iter_plan(
    path: str | Path, *, topics: Sequence[str] = (), start_s: float = 0.0
) -> Iterator[tuple[int, str, bytes]]:
    """The (log time, key, bytes) to publish, in log-time order, from ``start_s`` on.

    ``topics`` globs match the recorded key (``*/wsan/alerts/*``); ``start_s`` counts from the
    file's first message. A complete file streams through its index (a long drill is never
    held in memory); a file without a summary is read in file order, which is log-time order
    for the recorder's files.
    """
    first = start_time_ns(path)
    if first is None:
        return
    begin = first + round(start_s * 1e9)
    for msg in ordered_messages(path, start_ns=begin):
        key = zenoh_key(msg)
        if key is not None and topic_matches(key, topics):
            yield (msg.log_time_ns, key, msg.data)


def plan(
    path: str | Path, *, topics: Sequence[str] = (), start_s: float = 0.0
) -> list[tuple[int, str, bytes]]:
    """:func:`iter_plan` as a list."""
    return list(iter_plan(path, topics=topics, start_s=start_s))


def replay(
    path: str | Path,
    publish: Publish,
    *,
    rate: float = 1.0,
    topics: Sequence[str] = (),
    start_s: float = 0.0,
    loop: bool = False,
    site: str | None = None,
    stop: threading.Event | None = None,
    progress: Progress | None = None,
    before_start: Callable[[str], None] | None = None,
    clock: Callable[[], float] = time.monotonic,
) -> ReplayReport:
    """Publish a recording through ``publish(key, payload)``.

    Parameters
    ----------
    rate
        Speed factor over the recorded pace; ``0`` means as fast as possible.
    loop
        Start again from ``start_s`` after the last message, until ``stop`` is set.
    progress
        Called as ``progress(done, total, recorded_seconds)`` after each message (the total
        costs one extra pass over the file, made only when ``progress`` is given).
    before_start
        Called once with the first key to be published, before the clock starts (to wait
        for subscribers: :func:`wait_for_subscribers`).

    Raises
    ------
    RecordingError
        When the file cannot be read, or the rate is negative.
    """
    if rate < 0:
        raise RecordingError(path=str(path), reason=f"rate {rate} must be 0 (fastest) or more")
    if site is not None:
        check_site(site)
    stop = stop or threading.Event()
    total = 0
    if progress is not None:
        total = sum(1 for _ in iter_plan(path, topics=topics, start_s=start_s))
    began = clock()
    published = passes = 0
    while not stop.is_set():
        items = iter_plan(path, topics=topics, start_s=start_s)
        head = next(items, None)
        if head is None:
            break
        if passes == 0 and before_start is not None:
            before_start(rekey(head[1], site))
        passes += 1
        t0_ns, t0 = head[0], clock()
        for done, (log_ns, key, data) in enumerate(itertools.chain([head], items), 1):
            if rate > 0:
                due = t0 + (log_ns - t0_ns) / 1e9 / rate
                # Event.wait sleeps and wakes early on stop, unlike time.sleep.
                if stop.wait(max(0.0, due - clock())):
                    break
            elif stop.is_set():
                break
            publish(rekey(key, site), data)
            published += 1
            if progress is not None:
                progress(done, max(total, done), (log_ns - t0_ns) / 1e9)
        if not loop:
            break
    return ReplayReport(published=published, passes=passes, wall_s=clock() - began)


def zenoh_publisher(session: object) -> Publish:
    """A ``publish`` that puts on a Zenoh session with congestion control BLOCK."""
    import zenoh

    def put(key: str, data: bytes) -> None:
        session.put(key, data, congestion_control=zenoh.CongestionControl.BLOCK)  # type: ignore[attr-defined]

    return put


def wait_for_subscribers(session: object, key: str, *, timeout_s: float) -> bool:
    """Wait until some subscriber matches ``key`` (at most ``timeout_s``); True if one did.

    A freshly opened session learns the network's subscriptions a moment after it connects;
    publishing before that would send the first messages to no one.
    """
    pub = session.declare_publisher(key)  # type: ignore[attr-defined]
    try:
        deadline = time.monotonic() + timeout_s
        while not pub.matching_status.matching:
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.01)
        return True
    finally:
        pub.undeclare()
