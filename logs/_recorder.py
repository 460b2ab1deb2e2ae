"""A typed MCAP writer: ``with Recorder(path) as rec: rec.write(channel, data, log_time_ns=...)``.

It wraps ``mcap.writer.Writer`` (chunked, indexed, zstd or lz4) and adds what a drill's
recorder needs:

- **time-based flushing**: the mcap writer closes a chunk only when it reaches
  ``chunk_size`` (1 MiB by default), so a recorder killed at 1,000 msg/s after 3 s had written
  nothing at all. A background thread finishes the open chunk and flushes the file every
  ``flush_interval_s`` (0.5 s by default), so a SIGKILL loses at most that much;
- **splitting** by size or duration into ``NAME.mcap``, ``NAME-001.mcap``, ...; every part is
  a complete MCAP file with its own schemas, channels and the recording's metadata;
- channels declared once as :class:`ChannelSpec` values and registered lazily in each part.

Writes may come from any thread (a lock serialises them).
"""

from __future__ import annotations

import json
import threading
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from logs._errors import RecordingError

Compression = Literal["zstd", "lz4", "none"]
COMPRESSIONS: tuple[Compression, ...] = ("zstd", "lz4", "none")
PROFILE = ""  # not a ROS profile: JSON and raw channels
LIBRARY = "fireline"


@dataclass(frozen=True, slots=True, kw_only=True)
class ChannelSpec:
    """An MCAP channel and its schema. ``schema_encoding=""`` means no schema (id 0)."""

    topic: str
    message_encoding: str
    schema_name: str = ""
    schema_encoding: str = ""
    schema_data: bytes = b""
    metadata: tuple[tuple[str, str], ...] = ()

    @staticmethod
    def json(
        topic: str,
        *,
        schema_name: str = "",
        schema: Mapping[str, Any] | None = None,
        metadata: Mapping[str, str] | None = None,
    ) -> ChannelSpec:
        """A JSON channel with its JSON Schema (schema encoding ``jsonschema``), if given."""
        data = b""
        if schema is not None:
            data = json.dumps(schema, sort_keys=True).encode()
            # One copy per distinct schema: every alert cell is a channel of its own, and the
            # soak's 10,000 of them held 18 MB of identical schema bytes.
            data = _SCHEMA_DATA.setdefault(data, data)
        return ChannelSpec(
            topic=topic,
            message_encoding="json",
            schema_name=schema_name if schema is not None else "",
            schema_encoding="jsonschema" if schema is not None else "",
            schema_data=data,
            metadata=tuple(sorted((metadata or {}).items())),
        )


# The serialised schemas in use, each kept once (a handful: one per payload type).
_SCHEMA_DATA: dict[bytes, bytes] = {}


@dataclass(frozen=True, slots=True, kw_only=True)
class _Part:
    path: Path
    first_log_time_ns: int | None


def part_path(path: Path, index: int) -> Path:
    """The file of split part ``index``: the path itself, then ``NAME-001.mcap``, ...

    >>> part_path(Path("drill.mcap"), 0), part_path(Path("drill.mcap"), 2)
    (PosixPath('drill.mcap'), PosixPath('drill-002.mcap'))
    """
    return path if index == 0 else path.with_name(f"{path.stem}-{index:03d}{path.suffix}")


class Recorder:
    """Write messages to an MCAP file (or a sequence of split parts).

    Parameters
    ----------
    path
        The output file; split parts are named after it (:func:`part_path`).
    compression
        Chunk compression: ``zstd`` (smaller), ``lz4`` (faster) or ``none``.
    chunk_size_bytes
        Close a chunk when it reaches this many bytes (as the mcap writer does).
    flush_interval_s
        Also close the open chunk and flush the file this often, so a killed recorder loses
        at most this much. ``None`` turns it off (the raw mcap writer's behaviour).
    split_size_bytes, split_duration_s
        Start a new part once the current one holds this many bytes or spans this many
        seconds of log time.
    metadata
        Key-value metadata (``name -> {key: value}``) written into every part.

    Raises
    ------
    RecordingError
        When the file cannot be created or an option is out of range.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     with Recorder(pathlib.Path(tmp) / "x.mcap") as rec:
    ...         rec.write(ChannelSpec.json("a/b"), b'{"v": 1}', log_time_ns=5)
    >>> rec.written, rec.paths[0].name
    (1, 'x.mcap')
    """

    def __init__(
        self,
        path: str | Path,
        *,
        compression: Compression = "zstd",
        chunk_size_bytes: int = 1024 * 1024,
        flush_interval_s: float | None = 0.5,
        split_size_bytes: int | None = None,
        split_duration_s: float | None = None,
        metadata: Mapping[str, Mapping[str, str]] | None = None,
    ) -> None:
        self._path = Path(path)
        if compression not in COMPRESSIONS:
            raise RecordingError(path=str(path), reason=f"unknown compression {compression!r}")
        for name, value in (
            ("chunk size", chunk_size_bytes),
            ("flush interval", flush_interval_s),
            ("split size", split_size_bytes),
            ("split duration", split_duration_s),
        ):
            if value is not None and not value > 0:
                raise RecordingError(path=str(path), reason=f"{name} {value} must be positive")
        self._compression = compression
        self._chunk_size = chunk_size_bytes
        self._split_size = split_size_bytes
        self._split_ns = None if split_duration_s is None else int(split_duration_s * 1e9)
        self._metadata = {k: dict(v) for k, v in (metadata or {}).items()}
        self._lock = threading.Lock()
        self._channels: dict[ChannelSpec, int] = {}
        self._schemas: dict[tuple[str, str, bytes], int] = {}
        self._parts: list[Path] = []
        self._part: _Part | None = None
        self._stream: Any = None
        self._writer: Any = None
        self._dirty = False
        self._closed = False
        self.written = 0
        self._open_part()
        self._stop = threading.Event()
        self._flusher: threading.Thread | None = None
        if flush_interval_s is not None:
            self._flusher = threading.Thread(
                target=self._flush_loop, args=(flush_interval_s,), name="mcap-flush", daemon=True
            )
            self._flusher.start()

    # -- parts ---------------------------------------------------------------------------
    def _open_part(self) -> None:
        from mcap.writer import CompressionType, Writer

        path = part_path(self._path, len(self._parts))
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            self._stream = open(path, "wb")  # noqa: SIM115 (closed in _close_part)
        except OSError as exc:
            raise RecordingError(path=str(path), reason=exc.strerror or str(exc)) from None
        kind = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4}
        self._writer = Writer(
            self._stream,
            chunk_size=self._chunk_size,
            compression=kind.get(self._compression, CompressionType.NONE),
        )
        self._writer.start(profile=PROFILE, library=LIBRARY)
        self._channels.clear()
        self._schemas.clear()
        self._parts.append(path)
        self._part = _Part(path=path, first_log_time_ns=None)
        part_info = {"part": str(len(self._parts) - 1), "first_part": self._path.name}
        for name, data in {**self._metadata, "fireline.part": part_info}.items():
            self._writer.add_metadata(name, data)
        self._stream.flush()

    def _close_part(self) -> None:
        self._writer.finish()
        self._stream.close()

    def _maybe_split(self, log_time_ns: int) -> None:
        assert self._part is not None
        if self._part.first_log_time_ns is None:
            self._part = _Part(path=self._part.path, first_log_time_ns=log_time_ns)
            return
        too_long = (
            self._split_ns is not None
            and log_time_ns - self._part.first_log_time_ns >= self._split_ns
        )
        too_big = self._split_size is not None and self._stream.tell() >= self._split_size
        if too_long or too_big:
            self._close_part()
            self._open_part()
            self._part = _Part(path=self._part.path, first_log_time_ns=log_time_ns)

    # -- writing -------------------------------------------------------------------------
    def _channel_id(self, spec: ChannelSpec) -> int:
        cid = self._channels.get(spec)
        if cid is None:
            schema_id = 0
            if spec.schema_encoding:
                skey = (spec.schema_name, spec.schema_encoding, spec.schema_data)
                schema_id = self._schemas.get(skey, 0)
                if not schema_id:
                    schema_id = self._writer.register_schema(
                        name=spec.schema_name, encoding=spec.schema_encoding, data=spec.schema_data
                    )
                    self._schemas[skey] = schema_id
            cid = self._writer.register_channel(
                topic=spec.topic,
                message_encoding=spec.message_encoding,
                schema_id=schema_id,
                metadata=dict(spec.metadata),
            )
            self._channels[spec] = cid
        return int(cid)

    def write(
        self,
        channel: ChannelSpec,
        data: bytes,
        *,
        log_time_ns: int,
        publish_time_ns: int | None = None,
        sequence: int = 0,
    ) -> None:
        """Append one message. ``publish_time_ns`` defaults to the log time."""
        with self._lock:
            if self._closed:
                raise RecordingError(path=str(self._path), reason="the recorder is closed")
            self._maybe_split(log_time_ns)
            self._writer.add_message(
                channel_id=self._channel_id(channel),
                log_time=log_time_ns,
                data=data,
                publish_time=log_time_ns if publish_time_ns is None else publish_time_ns,
                sequence=sequence,
            )
            self.written += 1
            self._dirty = True

    def add_metadata(self, name: str, data: Mapping[str, str]) -> None:
        """A metadata record in the current part (not repeated in later parts)."""
        with self._lock:
            if self._closed:
                raise RecordingError(path=str(self._path), reason="the recorder is closed")
            self._writer.add_metadata(name, dict(data))
            self._stream.flush()

    def flush(self) -> None:
        """Close the open chunk and push everything to the operating system."""
        with self._lock:
            if not self._closed and self._dirty:
                self._writer.flush()
                self._dirty = False

    def _flush_loop(self, interval_s: float) -> None:
        while not self._stop.wait(interval_s):
            self.flush()

    @property
    def paths(self) -> tuple[Path, ...]:
        """Every part written so far, in order."""
        return tuple(self._parts)

    def close(self) -> None:
        """Finish the file (summary and index). Safe to call more than once."""
        self._stop.set()
        if self._flusher is not None and self._flusher is not threading.current_thread():
            self._flusher.join()
        with self._lock:
            if self._closed:
                return
            self._closed = True
            self._close_part()

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
