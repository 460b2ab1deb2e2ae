"""Reading any MCAP file, complete or cut short.

:func:`read_messages` reads any file record by record with ``mcap.stream_reader.StreamReader``,
in file order, so a file without a summary -- a recorder that was killed -- reads exactly like a
complete one up to its first damaged record, and is reported as truncated (``fireline log
recover`` rewrites it with an index). :func:`ordered_messages` reads a complete file through
its index in log-time order, and falls back to file order, which is log-time order for the
recorder's files (it writes in arrival order). Files Fireline did not write read the same way:
nothing here depends on Fireline's channels.
"""

from __future__ import annotations

import errno
import fnmatch
import os
import struct
import zlib
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from logs._errors import RecordingError


@dataclass(frozen=True, slots=True, kw_only=True)
class ChannelInfo:
    id: int
    topic: str
    message_encoding: str
    schema_name: str
    schema_encoding: str
    metadata: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True, slots=True, kw_only=True)
class RecordedMessage:
    """One message as read back: its channel, times (integer ns) and bytes."""

    channel: ChannelInfo
    log_time_ns: int
    publish_time_ns: int
    sequence: int
    data: bytes

    @property
    def topic(self) -> str:
        return self.channel.topic


def topic_matches(topic: str, globs: Sequence[str]) -> bool:
    """Shell-style globs over the whole topic; no globs matches everything.

    >>> topic_matches("fireline/drill/wsan/alerts/3/4", ["*/wsan/alerts/*"])
    True
    """
    return not globs or any(fnmatch.fnmatchcase(topic, g) for g in globs)


# What a truncated or corrupt tail raises inside the mcap stream reader.
# (OverflowError: a length past 2**63 inside a chunk, read from memory.)
_TAIL_ERRORS: tuple[type[BaseException], ...] = (
    struct.error,
    ValueError,
    EOFError,
    zlib.error,
    OverflowError,
)


def _tail_errors() -> tuple[type[BaseException], ...]:
    from mcap.exceptions import McapError

    try:
        import zstandard

        extra: tuple[type[BaseException], ...] = (zstandard.ZstdError,)
    except ImportError:  # pragma: no cover - zstandard is a dependency
        extra = ()
    # MemoryError too: reading holds one chunk at a time (a few megabytes), so running out of
    # memory inside the reader means a damaged size, such as a zstd frame whose header claims
    # petabytes (zstandard allocates what a frame claims; found by the fault fuzz).
    return (*_TAIL_ERRORS, McapError, RuntimeError, MemoryError, *extra)


def _damage(exc: BaseException) -> str:
    if isinstance(exc, MemoryError):
        return "MemoryError: a damaged record claims more memory than there is"
    return f"{type(exc).__name__}: {exc}"


@dataclass(slots=True, kw_only=True)
class Scan:
    """Everything found reading a file front to back."""

    profile: str = ""
    library: str = ""
    channels: dict[int, ChannelInfo] = field(default_factory=dict)
    schemas: dict[int, Any] = field(default_factory=dict)
    metadata: list[tuple[str, dict[str, str]]] = field(default_factory=list)
    attachments: list[Any] = field(default_factory=list)
    truncated: bool = False
    complete: bool = False
    error: str = ""


class _FileReader:
    """A file opened for reading whose ``read(n)`` never asks for more than the file holds.

    A damaged length field (a flipped byte) makes the mcap reader ask for petabytes; a plain
    file's ``read`` allocates what it is asked for first, which raises ``MemoryError`` or
    ``OverflowError``, or on a large enough machine takes all of its memory. Clamped, the read
    comes back short and the reader reports a damaged record like any other.
    """

    def __init__(self, path: Path) -> None:
        self._f = open(path, "rb")  # noqa: SIM115 - closed by close(), the callers' with
        self._size = os.fstat(self._f.fileno()).st_size

    def read(self, n: int | None = -1) -> bytes:
        if n is None or n < 0:
            return self._f.read()
        return self._f.read(min(n, max(0, self._size - self._f.tell())))

    def seek(self, offset: int, whence: int = 0) -> int:
        try:
            return self._f.seek(offset, whence)
        except OSError as exc:
            if exc.errno != errno.EINVAL:
                raise
            # A damaged index points before the file's start: a damaged record, not the disk.
            raise ValueError(f"seek to {offset} (whence {whence}) outside the file") from None

    def tell(self) -> int:
        return self._f.tell()

    def seekable(self) -> bool:
        return True

    def readable(self) -> bool:
        return True

    def close(self) -> None:
        self._f.close()

    def __enter__(self) -> _FileReader:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def open_file(path: Path) -> Any:
    """``path`` opened for the mcap readers (reads clamped to its size), or RecordingError."""
    try:
        return _FileReader(path)  # closed by the callers' with
    except OSError as exc:
        raise RecordingError(path=str(path), reason=exc.strerror or str(exc)) from None


def stream_records(path: str | Path, scan: Scan) -> Iterator[Any]:
    """Every record of the file in file order (chunks opened), filling ``scan`` as it goes.

    Stops quietly at a damaged tail and sets ``scan.truncated``.

    Raises
    ------
    RecordingError
        When the file is not an MCAP file at all.
    """
    from mcap.exceptions import InvalidMagic
    from mcap.records import Channel, DataEnd, Footer, Header, Metadata, Schema
    from mcap.stream_reader import StreamReader

    path = Path(path)
    with open_file(path) as stream:
        reader = StreamReader(stream, skip_magic=False)
        it = iter(reader.records)
        while True:
            try:
                record = next(it)
            except StopIteration:
                break
            except InvalidMagic:
                raise RecordingError(path=str(path), reason="not an MCAP file") from None
            except _tail_errors() as exc:
                scan.truncated, scan.error = True, _damage(exc)
                break
            if isinstance(record, Header):
                scan.profile, scan.library = record.profile, record.library
            elif isinstance(record, Schema):
                scan.schemas[record.id] = record
            elif isinstance(record, Channel):
                schema = scan.schemas.get(record.schema_id)
                scan.channels[record.id] = ChannelInfo(
                    id=record.id,
                    topic=record.topic,
                    message_encoding=record.message_encoding,
                    schema_name=schema.name if schema else "",
                    schema_encoding=schema.encoding if schema else "",
                    metadata=dict(record.metadata),
                )
            elif isinstance(record, Metadata):
                scan.metadata.append((record.name, dict(record.metadata)))
            elif isinstance(record, DataEnd):
                scan.complete = True
            elif isinstance(record, Footer):
                break
            yield record
    if not scan.complete:
        scan.truncated = True


def read_messages(
    path: str | Path,
    *,
    topics: Sequence[str] = (),
    start_ns: int | None = None,
    end_ns: int | None = None,
    scan: Scan | None = None,
) -> Iterator[RecordedMessage]:
    """The messages of a file, filtered by topic globs and absolute log time ``[start, end)``.

    Messages come in file order; ``scan`` (if given) is filled with the channels, metadata and
    whether the file was cut short.
    """
    from mcap.records import Message

    scan = Scan() if scan is None else scan
    for record in stream_records(path, scan):
        if not isinstance(record, Message):
            continue
        if start_ns is not None and record.log_time < start_ns:
            continue
        if end_ns is not None and record.log_time >= end_ns:
            continue
        channel = scan.channels.get(record.channel_id)
        if channel is None:
            channel = ChannelInfo(
                id=record.channel_id,
                topic=f"(unknown channel {record.channel_id})",
                message_encoding="",
                schema_name="",
                schema_encoding="",
            )
        if not topic_matches(channel.topic, topics):
            continue
        yield RecordedMessage(
            channel=channel,
            log_time_ns=record.log_time,
            publish_time_ns=record.publish_time,
            sequence=record.sequence,
            data=bytes(record.data),
        )


def ordered_messages(
    path: str | Path,
    *,
    topics: Sequence[str] = (),
    start_ns: int | None = None,
    end_ns: int | None = None,
) -> Iterator[RecordedMessage]:
    """Like :func:`read_messages`, but in log-time order (file position breaks ties).

    A complete file is read through its index with ``mcap.reader.make_reader`` (which merges
    overlapping chunks without loading the file); a file without a summary in file order.
    """
    from mcap.reader import make_reader

    with open_file(Path(path)) as stream:
        try:
            reader = make_reader(stream)
            summary = reader.get_summary()
        except _tail_errors():
            summary = None
        if summary is None:
            yield from read_messages(path, topics=topics, start_ns=start_ns, end_ns=end_ns)
            return
        channels = {}
        for cid, ch in summary.channels.items():
            schema = summary.schemas.get(ch.schema_id)
            channels[cid] = ChannelInfo(
                id=cid,
                topic=ch.topic,
                message_encoding=ch.message_encoding,
                schema_name=schema.name if schema else "",
                schema_encoding=schema.encoding if schema else "",
                metadata=dict(ch.metadata),
            )
        wanted = [c.topic for c in channels.values() if topic_matches(c.topic, topics)]
        if not wanted:
            return
        messages = reader.iter_messages(
            topics=wanted, starting_at=start_ns, ending_before=end_ns, log_time_order=True
        )
        damaged: tuple[type[BaseException], ...] = (*_tail_errors(), KeyError, IndexError)
        while True:
            # A whole summary does not vouch for the chunks: one can still be corrupt (found by
            # the fault fuzz, tests/logs/test_faults_fuzz_mcap.py). Messages already yielded
            # cannot be taken back, so the reader stops with the typed error, not a mix.
            try:
                _, channel, message = next(messages)
            except StopIteration:
                return
            except damaged as exc:  # KeyError, IndexError: a record naming no channel
                raise RecordingError(
                    path=str(path),
                    reason=f"damaged chunk ({_damage(exc)}); "
                    "'fireline log recover' keeps the intact records",
                ) from None
            yield RecordedMessage(
                channel=channels[channel.id],
                log_time_ns=message.log_time,
                publish_time_ns=message.publish_time,
                sequence=message.sequence,
                data=bytes(message.data),
            )
