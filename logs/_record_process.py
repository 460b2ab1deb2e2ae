"""The recorder process: every Zenoh message under ``fireline/<site>/**`` into one MCAP file.

A recording is evidence, not a filter. Every sample is written as it arrived, to the channel of
its key:

- a payload valid against its schema (:func:`logs.schema_for`) on a JSON channel with that
  JSON Schema (``message_encoding: json``, schema encoding ``jsonschema``);
- a payload that breaks its schema, raw, on ``/invalid/<key>``, counted, and noted on ``/log``;
- a key with no schema: JSON if it parses as a JSON object, otherwise raw bytes;
- MAVLink frames (``gcs/mavlink/<sysid>/{rx,tx}``) raw with the exact bytes, and decoded, one
  JSON message per frame on ``/mavlink/<sysid>/<dir>/<MESSAGE>``; STATUSTEXT also on ``/log``;
- vehicle positions also as ``foxglove.LocationFix`` (``/fix/gcs/<sysid>``,
  ``/fix/sim/<sysid>``) and the world as ``foxglove.Grid`` (``/world/grid``);
- liveliness tokens appearing and vanishing (a sensor node's ``wsan/nodes/<x>/<y>``) and
  Zenoh deletes, as ``fireline.ZenohEvent`` on ``/liveliness`` and ``/delete`` (one channel
  each, the key in the message: a forest of a million nodes must not make a million channels).

Topics of derived channels start with ``/`` (never a Zenoh key), and every channel that holds
Zenoh traffic carries the key in its metadata (``zenoh_key``), which is what replay publishes.

Log time is the arrival time (``time.time_ns()`` in the subscriber callback, one clock for
everything); publish time is the payload's ``stamp_ns`` where it has one. The subscriber
callback only stamps and queues; one writer thread does the rest, so a slow disk never blocks
Zenoh. The process counts what it received and what it wrote and records both at the end.
"""

from __future__ import annotations

import contextlib
import json
import queue
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from logs._errors import PayloadError
from logs._mavlink_decode import MavlinkStream, message_schema
from logs._recorder import ChannelSpec, Compression, Recorder
from logs._schemas import decode, schema_for
from logs._wellknown import SCHEMAS, WorldGrid, location_fix, log_message, statustext_log
from logs._zenoh import PREFIX, ZenohOptions, open_session, suffix_of

RAW_ENCODING = "raw"
MAVLINK_SCHEMA = ChannelSpec(
    topic="",
    message_encoding=RAW_ENCODING,
    schema_name="mavlink.v2.Frame",
    schema_encoding="text",
    schema_data=b"MAVLink 2 frames (dialect ardupilotmega), the exact bytes as received or sent",
)
RAW_SCHEMA = ChannelSpec(
    topic="",
    message_encoding=RAW_ENCODING,
    schema_name="fireline.RawBytes",
    schema_encoding="text",
    schema_data=b"a Zenoh payload, the exact bytes as received",
)
LOG_TOPIC = "/log"
EVENT_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "fireline.ZenohEvent",
    "description": "A liveliness token appeared (alive) or vanished, or a key was deleted",
    "type": "object",
    "required": ["key", "event"],
    "properties": {"key": {"type": "string"}, "event": {"enum": ["alive", "gone", "delete"]}},
}
EVENTS = ("alive", "gone", "delete")
_GCS_COLOR = (0.1, 0.4, 1.0, 1.0)
_SIM_COLOR = (1.0, 0.55, 0.0, 1.0)


class LiveSink(Protocol):
    def send(self, spec: ChannelSpec, data: bytes, *, log_time_ns: int) -> None: ...


def _json_bytes(obj: Any) -> bytes:
    return json.dumps(obj, separators=(",", ":")).encode()


def _raw(base: ChannelSpec, topic: str, meta: Mapping[str, str]) -> ChannelSpec:
    return ChannelSpec(
        topic=topic,
        message_encoding=base.message_encoding,
        schema_name=base.schema_name,
        schema_encoding=base.schema_encoding,
        schema_data=base.schema_data,
        metadata=tuple(sorted(meta.items())),
    )


@dataclass(slots=True, kw_only=True)
class Counts:
    """What the recorder saw: every sample ``received``, each ``written`` once (raw or valid).

    ``dropped`` samples were received but never queued, because the writer was already
    :data:`MAX_BACKLOG_BYTES` behind; they are in ``received`` and therefore in ``lost``.
    """

    received: int = 0
    written: int = 0
    invalid: int = 0
    derived: int = 0
    failed: int = 0
    dropped: int = 0
    peak_backlog_bytes: int = 0

    def as_metadata(self) -> dict[str, str]:
        return {
            "received": str(self.received),
            "written": str(self.written),
            "invalid": str(self.invalid),
            "derived": str(self.derived),
            "failed": str(self.failed),
            "dropped": str(self.dropped),
            "lost": str(self.received - self.written),
            "peak_backlog_bytes": str(self.peak_backlog_bytes),
        }


# Python's cost of one queued sample beyond its payload: the tuple, the key string, the stamp
# and the bytes object's header (measured with sys.getsizeof for an alert: about 250 bytes).
_ITEM_OVERHEAD_BYTES = 256
MAX_BACKLOG_BYTES = 32 * 1024 * 1024
_Item = tuple[str, bytes, int, str]


class _Inbox:
    """The queue from Zenoh's callback threads to the writer, bounded in bytes.

    A writer slower than the traffic (a loaded machine, a burst of alerts) used to queue
    without limit: the recorder grew by 70 MiB in a four-hour soak and would have grown until
    the machine swapped. Past ``max_bytes`` a sample is dropped and counted instead, so memory
    stays bounded and the loss is visible in the recording's counts and on ``/log``; blocking
    Zenoh's thread instead would drop the same samples upstream, uncounted.
    """

    def __init__(self, max_bytes: int) -> None:
        self._queue: queue.SimpleQueue[_Item | None] = queue.SimpleQueue()
        self._lock = threading.Lock()
        self._max_bytes = max_bytes
        self.queued_bytes = 0
        self.peak_bytes = 0
        self.dropped = 0

    def put(self, item: _Item) -> None:
        size = len(item[1]) + _ITEM_OVERHEAD_BYTES
        with self._lock:
            if self.queued_bytes + size > self._max_bytes:
                self.dropped += 1
                return
            self.queued_bytes += size
            self.peak_bytes = max(self.peak_bytes, self.queued_bytes)
        self._queue.put(item)

    def close(self) -> None:
        self._queue.put(None)

    def get(self) -> _Item | None:
        item = self._queue.get()
        if item is not None:
            with self._lock:
                self.queued_bytes -= len(item[1]) + _ITEM_OVERHEAD_BYTES
        return item


@dataclass(slots=True, kw_only=True)
class Capture:
    """Turns one Zenoh sample into the channels it belongs on. No Zenoh inside: testable alone.

    ``live`` (a Foxglove server) receives every message the file does.
    """

    recorder: Recorder
    site: str
    cell_size_m: float = 1.0
    live: LiveSink | None = None
    counts: Counts = field(default_factory=Counts)
    _specs: dict[tuple[str, str], ChannelSpec] = field(default_factory=dict)
    _mavlink: dict[str, MavlinkStream] = field(default_factory=dict)
    _world: WorldGrid | None = None

    def _emit(self, spec: ChannelSpec, data: bytes, log_time_ns: int, publish_time_ns: int) -> None:
        self.recorder.write(spec, data, log_time_ns=log_time_ns, publish_time_ns=publish_time_ns)
        if self.live is not None:
            self.live.send(spec, data, log_time_ns=log_time_ns)

    def _spec(self, kind: str, topic: str, make: Callable[[], ChannelSpec]) -> ChannelSpec:
        spec = self._specs.get((kind, topic))
        if spec is None:
            spec = self._specs[(kind, topic)] = make()
        return spec

    def _derived(self, topic: str, schema_name: str, obj: Any, key: str, log_ns: int) -> None:
        schema = SCHEMAS.get(schema_name) or message_schema(schema_name.removeprefix("mavlink."))
        spec = self._spec(
            "derived",
            topic,
            lambda: ChannelSpec.json(
                topic, schema_name=schema_name, schema=schema, metadata={"derived_from": key}
            ),
        )
        self._emit(spec, _json_bytes(obj), log_ns, log_ns)
        self.counts.derived += 1

    def note(self, message: str, *, level: int = 2, log_time_ns: int | None = None) -> None:
        """A ``foxglove.Log`` line from the recorder itself on ``/log``."""
        now = time.time_ns() if log_time_ns is None else log_time_ns
        obj = log_message(stamp_ns=now, level=level, message=message, name="recorder")
        self._derived(LOG_TOPIC, "foxglove.Log", obj, "", now)

    def handle(self, key: str, payload: bytes, log_time_ns: int, kind: str = "put") -> None:
        """Record one sample (``kind`` ``put``, or one of :data:`EVENTS`).

        Counted as received first, so a failure still shows in the counts (``failed``, and
        ``received - written`` when the sample itself was not written).
        """
        self.counts.received += 1
        try:
            if kind == "put":
                self._handle(key, payload, log_time_ns)
            else:
                self._event(key, kind, log_time_ns)
        except Exception:
            self.counts.failed += 1
            raise

    def _event(self, key: str, kind: str, log_ns: int) -> None:
        topic = "/delete" if kind == "delete" else "/liveliness"
        spec = self._spec(
            "event",
            topic,
            lambda: ChannelSpec.json(topic, schema_name="fireline.ZenohEvent", schema=EVENT_SCHEMA),
        )
        self._emit(spec, _json_bytes({"key": key, "event": kind}), log_ns, log_ns)
        self.counts.written += 1

    def _handle(self, key: str, payload: bytes, log_ns: int) -> None:
        suffix = suffix_of(self.site, key)
        meta = {"zenoh_key": key}
        parts = suffix.split("/")
        if len(parts) == 4 and parts[:2] == ["gcs", "mavlink"] and parts[3] in ("rx", "tx"):
            spec = self._spec("raw", key, lambda: _raw(MAVLINK_SCHEMA, key, meta))
            self._emit(spec, payload, log_ns, log_ns)
            self.counts.written += 1
            self._decode_mavlink(key, parts[2], parts[3], payload, log_ns)
            return
        entry = schema_for(suffix)
        if entry is None:
            self._unknown(key, payload, log_ns, meta)
            return
        try:
            obj = decode(suffix, payload)
        except PayloadError as exc:
            topic = f"/invalid/{key}"
            spec = self._spec(
                "invalid", topic, lambda: _raw(RAW_SCHEMA, topic, {**meta, "schema": entry.name})
            )
            self._emit(spec, payload, log_ns, log_ns)
            self.counts.written += 1
            self.counts.invalid += 1
            self.note(str(exc), level=3, log_time_ns=log_ns)
            return
        spec = self._spec(
            "json",
            key,
            lambda: ChannelSpec.json(
                key, schema_name=entry.name, schema=entry.schema, metadata=meta
            ),
        )
        stamp = obj.get("stamp_ns")
        publish_ns = stamp if isinstance(stamp, int) and not isinstance(stamp, bool) else log_ns
        self._emit(spec, payload, log_ns, publish_ns)
        self.counts.written += 1
        self._well_known(key, parts, obj, log_ns)

    def _unknown(self, key: str, payload: bytes, log_ns: int, meta: dict[str, str]) -> None:
        try:
            is_json = isinstance(json.loads(payload), dict)
        except (UnicodeDecodeError, json.JSONDecodeError, RecursionError):
            is_json = False
        if is_json:
            spec = self._spec("json", key, lambda: ChannelSpec.json(key, metadata=meta))
        else:
            spec = self._spec("raw", key, lambda: _raw(RAW_SCHEMA, key, meta))
        self._emit(spec, payload, log_ns, log_ns)
        self.counts.written += 1

    def _decode_mavlink(self, key: str, sysid: str, way: str, payload: bytes, log_ns: int) -> None:
        stream = self._mavlink.setdefault(key, MavlinkStream())
        for frame in stream.feed(payload):
            topic = f"/mavlink/{sysid}/{way}/{frame.name}"
            self._derived(topic, f"mavlink.{frame.name}", frame.as_json(), key, log_ns)
            if frame.name == "STATUSTEXT":
                obj = statustext_log(
                    stamp_ns=log_ns,
                    severity=int(frame.fields["severity"]),
                    text=str(frame.fields["text"]),
                    sysid=frame.sysid,
                )
                self._derived(LOG_TOPIC, "foxglove.Log", obj, key, log_ns)

    def _well_known(self, key: str, parts: list[str], obj: dict[str, Any], log_ns: int) -> None:
        if len(parts) == 3 and parts[0] in ("gcs", "sim") and parts[1] == "vehicles":
            lat, lon = obj.get("lat_deg"), obj.get("lon_deg")
            if isinstance(lat, int | float) and isinstance(lon, int | float):
                fix = location_fix(
                    stamp_ns=int(obj["stamp_ns"]),
                    frame_id=f"{parts[0]}/vehicle/{parts[2]}",
                    lat_deg=lat,
                    lon_deg=lon,
                    heading_deg=obj.get("heading_deg"),
                    color=_GCS_COLOR if parts[0] == "gcs" else _SIM_COLOR,
                )
                self._derived(
                    f"/fix/{parts[0]}/{parts[2]}", "foxglove.LocationFix", fix, key, log_ns
                )
        elif parts == ["sim", "world"]:
            if self._world is None:
                self._world = WorldGrid(cell_size_m=self.cell_size_m)
            self._derived("/world/grid", "foxglove.Grid", self._world.grid(obj), key, log_ns)


@dataclass(frozen=True, slots=True, kw_only=True)
class RecordingReport:
    """The outcome of a recording: the files and the counts (also in each file's metadata)."""

    paths: tuple[Path, ...]
    received: int
    written: int
    invalid: int
    failed: int
    dropped: int = 0
    peak_backlog_bytes: int = 0

    @property
    def lost(self) -> int:
        return self.received - self.written


def recording_metadata(
    *,
    site: str,
    speedup: float = 1.0,
    map_name: str = "",
    planner: str = "",
    scenario: str = "",
    cell_size_m: float | None = None,
    started_ns: int | None = None,
) -> dict[str, str]:
    """The ``fireline`` metadata record: what was recorded, and with which Fireline."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        fireline_version = version("fireline")
    except PackageNotFoundError:
        fireline_version = "unknown"
    out = {
        "site": site,
        "speedup": repr(float(speedup)),
        "map": map_name,
        "planner": planner,
        "scenario": scenario,
        "fireline_version": fireline_version,
        "started_ns": str(time.time_ns() if started_ns is None else started_ns),
        "key_expr": f"{PREFIX}/{site}/**",
    }
    if cell_size_m is not None:
        out["cell_size_m"] = repr(float(cell_size_m))
    return out


def record(
    options: ZenohOptions,
    out: str | Path,
    *,
    stop: threading.Event,
    compression: Compression = "zstd",
    split_size_bytes: int | None = None,
    split_duration_s: float | None = None,
    flush_interval_s: float = 0.5,
    metadata: Mapping[str, str] | None = None,
    cell_size_m: float = 1.0,
    live: LiveSink | None = None,
    on_ready: Callable[[], None] | None = None,
    max_backlog_bytes: int = MAX_BACKLOG_BYTES,
) -> RecordingReport:
    """Record ``fireline/<site>/**`` until ``stop`` is set, then finish the file.

    Parameters
    ----------
    options
        How to join Zenoh (site, endpoints); the recorder is an ordinary peer or client.
    out
        The MCAP file (split parts are named after it).
    stop
        Set it (from a signal handler, another thread) to end the recording cleanly.
    on_ready
        Called once the subscriber is declared, so a caller knows nothing will be missed.
    max_backlog_bytes
        How far (in queued bytes) the writer may fall behind Zenoh before samples are dropped
        and counted (``dropped`` in the counts) rather than queued: the recorder's memory bound.

    Returns
    -------
    RecordingReport
        Received and written counts; they are also the ``fireline.counts`` metadata record.
    """
    meta = dict(metadata or recording_metadata(site=options.site))
    import zenoh

    inbox = _Inbox(max_backlog_bytes)
    delete = zenoh.SampleKind.DELETE

    def on_sample(sample: Any) -> None:
        # Stamp at arrival, copy the bytes, hand over: nothing slow on Zenoh's thread.
        now = time.time_ns()
        kind = "delete" if sample.kind == delete else "put"
        inbox.put((str(sample.key_expr), sample.payload.to_bytes(), now, kind))

    def on_token(sample: Any) -> None:
        now = time.time_ns()
        inbox.put((str(sample.key_expr), b"", now, "gone" if sample.kind == delete else "alive"))

    with Recorder(
        out,
        compression=compression,
        split_size_bytes=split_size_bytes,
        split_duration_s=split_duration_s,
        flush_interval_s=flush_interval_s,
        metadata={"fireline": meta},
    ) as rec:
        capture = Capture(recorder=rec, site=options.site, cell_size_m=cell_size_m, live=live)
        capture.note(f"recording {PREFIX}/{options.site}/** to {out}")

        def drain() -> None:
            noted, noted_at = 0, 0.0
            while (item := inbox.get()) is not None:
                try:
                    capture.handle(*item)
                except Exception as exc:  # one bad sample must not end the recording
                    with contextlib.suppress(Exception):  # the disk may be what failed
                        capture.note(f"could not record a sample on {item[0]}: {exc}", level=4)
                if inbox.dropped > noted and time.monotonic() - noted_at >= 1.0:
                    noted, noted_at = inbox.dropped, time.monotonic()
                    capture.note(
                        f"the writer is {max_backlog_bytes / 2**20:.0f} MiB behind: "
                        f"{noted} samples dropped so far",
                        level=3,
                    )

        writer = threading.Thread(target=drain, name="recorder-writer")
        writer.start()
        try:
            with open_session(options) as session:
                keyexpr = f"{PREFIX}/{options.site}/**"
                sub = session.declare_subscriber(keyexpr, on_sample)
                tokens = session.liveliness().declare_subscriber(keyexpr, on_token, history=True)
                try:
                    if on_ready is not None:
                        on_ready()
                    stop.wait()
                finally:
                    tokens.undeclare()
                    sub.undeclare()
        finally:
            inbox.close()
            writer.join()
        c = capture.counts
        c.dropped, c.peak_backlog_bytes = inbox.dropped, inbox.peak_bytes
        c.received += inbox.dropped
        capture.note(
            f"recorded {c.written} of {c.received} messages received "
            f"({c.invalid} invalid, {c.dropped} dropped, {c.received - c.written} not written)"
        )
        rec.add_metadata("fireline.counts", c.as_metadata())
        paths = rec.paths
    return RecordingReport(
        paths=paths,
        received=c.received,
        written=c.written,
        invalid=c.invalid,
        failed=c.failed,
        dropped=c.dropped,
        peak_backlog_bytes=inbox.peak_bytes,
    )
