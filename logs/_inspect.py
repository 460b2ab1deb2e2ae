"""What is in a recording: ``fireline log info``, ``log cat`` and ``log export --tlog``.

Everything here works on any valid MCAP file (and on a cut-short one up to its damage):
channels Fireline does not know are counted and printed like the others.

The incident timeline is read from ``gcs/incidents`` (the whole list, published on every
change) and the alerts: ``alert`` is the first alert from any cell of the incident (or the
incident's ``first_seen_ns`` when no alert was recorded), then each state the incident
enters: ``new`` is *incident*, ``assigned`` *dispatch*, ``en_route`` *mission accepted*,
``extinguishing`` *arrival*, ``out`` *fire out*, ``unreachable`` *unreachable*.
"""

from __future__ import annotations

import base64
import fnmatch
import json
import struct
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from logs._errors import RecordingError
from logs._read import (
    ChannelInfo,
    RecordedMessage,
    Scan,
    open_file,
    ordered_messages,
    read_messages,
)

EVENT_OF_STATE = {
    "new": "incident",
    "assigned": "dispatch",
    "en_route": "mission accepted",
    "extinguishing": "arrival",
    "out": "fire out",
    "unreachable": "unreachable",
}
MAVLINK_FRAME_SCHEMA = "mavlink.v2.Frame"
_MAVLINK_KEY = "*/gcs/mavlink/*/*"
_TRUNCATED = "  (TRUNCATED: run fireline log recover)"


@dataclass(frozen=True, slots=True, kw_only=True)
class ChannelStats:
    topic: str
    schema_name: str
    message_encoding: str
    messages: int
    bytes: int
    first_ns: int
    last_ns: int

    def rate_hz(self, duration_s: float) -> float:
        return self.messages / duration_s if duration_s > 0 else 0.0


@dataclass(frozen=True, slots=True, kw_only=True)
class TimelineEvent:
    """One step of an incident: when (log time, and seconds from the file's start)."""

    t_ns: int
    t_s: float
    incident: str
    event: str
    detail: str = ""


@dataclass(frozen=True, slots=True, kw_only=True)
class LogInfo:
    """The summary ``fireline log info`` prints."""

    path: str
    start_ns: int
    end_ns: int
    messages: int
    channels: tuple[ChannelStats, ...]
    schemas: tuple[tuple[str, str], ...]
    metadata: tuple[tuple[str, dict[str, str]], ...]
    timeline: tuple[TimelineEvent, ...]
    truncated: bool
    library: str

    @property
    def duration_s(self) -> float:
        return (self.end_ns - self.start_ns) / 1e9 if self.messages else 0.0

    def as_json(self) -> dict[str, Any]:
        duration = self.duration_s
        return {
            "path": self.path,
            "library": self.library,
            "truncated": self.truncated,
            "start_ns": self.start_ns,
            "end_ns": self.end_ns,
            "duration_s": duration,
            "messages": self.messages,
            "channels": [
                {
                    "topic": c.topic,
                    "schema": c.schema_name,
                    "message_encoding": c.message_encoding,
                    "messages": c.messages,
                    "bytes": c.bytes,
                    "rate_hz": c.rate_hz(duration),
                }
                for c in self.channels
            ],
            "schemas": [{"name": n, "encoding": e} for n, e in self.schemas],
            "metadata": [{"name": n, "data": d} for n, d in self.metadata],
            "timeline": [
                {
                    "t_s": e.t_s,
                    "t_ns": e.t_ns,
                    "incident": e.incident,
                    "event": e.event,
                    "detail": e.detail,
                }
                for e in self.timeline
            ],
        }

    def table(self) -> str:
        """The human-readable report."""
        duration = self.duration_s
        lines = [
            f"file:      {self.path}{_TRUNCATED if self.truncated else ''}",
            f"written by {self.library or '(unknown)'}",
            f"duration:  {duration:.3f} s, {self.messages} messages",
        ]
        for name, data in self.metadata:
            pairs = ", ".join(f"{k}={v}" for k, v in sorted(data.items()))
            lines.append(f"metadata:  {name}: {pairs}")
        width = max([len(c.topic) for c in self.channels] + [5])
        lines.append("")
        lines.append(f"{'topic':<{width}}  {'messages':>8}  {'rate Hz':>9}  {'bytes':>10}  schema")
        for c in self.channels:
            lines.append(
                f"{c.topic:<{width}}  {c.messages:>8}  {c.rate_hz(duration):>9.2f}  "
                f"{c.bytes:>10}  {c.schema_name or '(none)'} [{c.message_encoding}]"
            )
        lines.append("")
        lines.append("schemas:   " + (", ".join(f"{n} ({e})" for n, e in self.schemas) or "none"))
        if self.timeline:
            lines.append("")
            lines.append(f"{'t s':>9}  {'incident':<12}  event")
            for e in self.timeline:
                detail = f"  ({e.detail})" if e.detail else ""
                lines.append(f"{e.t_s:>9.3f}  {e.incident:<12}  {e.event}{detail}")
        return "\n".join(lines)


@dataclass(slots=True, kw_only=True)
class _Timeline:
    first_alert_ns: dict[tuple[int, int], int] = field(default_factory=dict)
    state: dict[str, str] = field(default_factory=dict)
    events: list[tuple[int, str, str, str]] = field(default_factory=list)

    def alert(self, msg: RecordedMessage) -> None:
        try:
            obj = json.loads(msg.data)
            cell = (int(obj["x"]), int(obj["y"]))
        except (ValueError, KeyError, TypeError):
            return
        self.first_alert_ns.setdefault(cell, msg.log_time_ns)

    def incidents(self, msg: RecordedMessage) -> None:
        try:
            listed = json.loads(msg.data)["incidents"]
        except (ValueError, KeyError, TypeError):
            return
        for inc in listed if isinstance(listed, list) else []:
            if not isinstance(inc, dict) or "id" not in inc or "state" not in inc:
                continue
            ident, state = str(inc["id"]), str(inc["state"])
            if ident not in self.state:
                cells = [tuple(c) for c in inc.get("cells", []) if isinstance(c, list)]
                alerts = [self.first_alert_ns[c] for c in cells if c in self.first_alert_ns]
                first_seen = inc.get("first_seen_ns")
                at = min(alerts) if alerts else first_seen
                if isinstance(at, int):
                    where = ", ".join(f"{c[0]},{c[1]}" for c in cells[:4])
                    self.events.append((at, ident, "alert", f"cells {where}" if where else ""))
            if self.state.get(ident) != state:
                self.state[ident] = state
                detail = ""
                if inc.get("vehicle") is not None:
                    detail = f"vehicle {inc['vehicle']}"
                if inc.get("reason"):
                    detail = f"{detail}; {inc['reason']}" if detail else str(inc["reason"])
                event = EVENT_OF_STATE.get(state, state)
                self.events.append((msg.log_time_ns, ident, event, detail))


def info(path: str | Path) -> LogInfo:
    """Read a file once and summarise it (see :class:`LogInfo`).

    Raises
    ------
    RecordingError
        When the file cannot be read or is not MCAP.
    """
    scan = Scan()
    per: dict[int, list[int]] = {}
    channels_seen: dict[int, ChannelInfo] = {}
    timeline = _Timeline()
    start = end = 0
    total = 0
    for msg in read_messages(path, scan=scan):
        t = msg.log_time_ns
        total += 1
        start = t if total == 1 else min(start, t)
        end = max(end, t)
        channels_seen.setdefault(msg.channel.id, msg.channel)
        stats = per.setdefault(msg.channel.id, [0, 0, t, t])
        stats[0] += 1
        stats[1] += len(msg.data)
        stats[2] = min(stats[2], t)
        stats[3] = max(stats[3], t)
        if msg.channel.message_encoding == "json":
            if fnmatch.fnmatchcase(msg.topic, "*/wsan/alerts/*/*"):
                timeline.alert(msg)
            elif fnmatch.fnmatchcase(msg.topic, "*/gcs/incidents"):
                timeline.incidents(msg)
    channels = tuple(
        sorted(
            (
                ChannelStats(
                    topic=channels_seen[cid].topic,
                    schema_name=channels_seen[cid].schema_name,
                    message_encoding=channels_seen[cid].message_encoding,
                    messages=n,
                    bytes=size,
                    first_ns=first,
                    last_ns=last,
                )
                for cid, (n, size, first, last) in per.items()
            ),
            key=lambda c: c.topic,
        )
    )

    events = sorted(timeline.events, key=lambda e: e[0])
    return LogInfo(
        path=str(path),
        start_ns=start,
        end_ns=end,
        messages=total,
        channels=channels,
        schemas=tuple(sorted({(s.name, s.encoding) for s in scan.schemas.values()})),
        metadata=tuple(scan.metadata),
        timeline=tuple(
            TimelineEvent(t_ns=t, t_s=(t - start) / 1e9, incident=i, event=e, detail=d)
            for t, i, e, d in events
        ),
        truncated=scan.truncated,
        library=scan.library,
    )


def message_count(path: str | Path) -> int:
    """How many messages a file holds: from its summary when it has one, else counted through.

    A drill's report asks this of a recording of hours; reading every message (as :func:`info`
    does) would cost the drill process tens of MiB and seconds at the end of a long run.

    Raises
    ------
    RecordingError
        When the file cannot be read or is not MCAP.
    """
    from mcap.reader import make_reader

    try:
        with open_file(Path(path)) as stream:
            summary = make_reader(stream).get_summary()
        if summary is not None and summary.statistics is not None:
            return int(summary.statistics.message_count)
    except Exception:  # a damaged or missing summary: count through (which names the fault)
        pass
    return sum(1 for _ in read_messages(path))


def start_time_ns(path: str | Path) -> int | None:
    """The log time of the file's first message (from the summary when there is one)."""
    from mcap.reader import make_reader

    try:
        with open_file(Path(path)) as stream:
            summary = make_reader(stream).get_summary()
        if summary is not None and summary.statistics is not None:
            stats = summary.statistics
            return int(stats.message_start_time) if stats.message_count else None
    except Exception:  # a damaged summary: fall back to reading the file through
        pass
    first: int | None = None
    for msg in read_messages(path):
        first = msg.log_time_ns if first is None else min(first, msg.log_time_ns)
    return first


def message_json(msg: RecordedMessage, *, start_ns: int) -> dict[str, Any]:
    """One line of ``log cat``: JSON payloads inline, anything else as base64."""
    out: dict[str, Any] = {
        "t_s": round((msg.log_time_ns - start_ns) / 1e9, 9),
        "topic": msg.topic,
        "log_time_ns": msg.log_time_ns,
        "publish_time_ns": msg.publish_time_ns,
        "schema": msg.channel.schema_name,
    }
    if msg.channel.message_encoding == "json":
        try:
            out["data"] = json.loads(msg.data)
            return out
        except (UnicodeDecodeError, json.JSONDecodeError):
            pass
    out["base64"] = base64.b64encode(msg.data).decode("ascii")
    return out


def cat(
    path: str | Path,
    *,
    topics: Sequence[str] = (),
    start_s: float | None = None,
    end_s: float | None = None,
) -> Iterator[dict[str, Any]]:
    """The messages as JSON-able dicts in log-time order, filtered by topic globs and by
    seconds from the first message ``[start_s, end_s)``."""
    base = start_time_ns(path)
    if base is None:
        return
    start_ns = None if start_s is None else base + round(start_s * 1e9)
    end_ns = None if end_s is None else base + round(end_s * 1e9)
    for msg in ordered_messages(path, topics=topics, start_ns=start_ns, end_ns=end_ns):
        yield message_json(msg, start_ns=base)


def is_mavlink_frame(msg: RecordedMessage) -> bool:
    return msg.channel.schema_name == MAVLINK_FRAME_SCHEMA or (
        msg.channel.message_encoding != "json" and fnmatch.fnmatchcase(msg.topic, _MAVLINK_KEY)
    )


def export_tlog(path: str | Path, out: str | Path) -> int:
    """Write the raw MAVLink frames as a ``.tlog``; returns how many frames were written.

    Each frame is preceded by its log time as an 8-byte big-endian count of microseconds since
    the Unix epoch, the format MAVProxy writes and pymavlink's ``mavlink_connection`` reads.
    Both directions (``rx`` and ``tx``) go in, in log-time order.
    """
    frames = [m for m in ordered_messages(path) if is_mavlink_frame(m)]
    try:
        with open(out, "wb") as stream:
            for msg in frames:
                stream.write(struct.pack(">Q", msg.log_time_ns // 1000))
                stream.write(msg.data)
    except OSError as exc:
        raise RecordingError(path=str(out), reason=exc.strerror or str(exc)) from None
    return len(frames)
