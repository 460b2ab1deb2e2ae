"""Rewrite a cut-short MCAP file into a complete one, with its summary and index.

A recorder killed mid-run leaves a file that ends without a summary, often inside a chunk.
Everything up to the last intact record is read (:func:`logs._read.stream_records`) and
written again through the mcap writer, which adds the chunk indexes, statistics and summary
that readers and Foxglove use to seek. The Python mcap package has no recover of its own; this
follows what the ``mcap recover`` command of the Go CLI does.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

from logs._errors import RecordingError
from logs._read import Scan, stream_records
from logs._recorder import LIBRARY


@dataclass(frozen=True, slots=True, kw_only=True)
class RecoverResult:
    """What :func:`recover` kept, and whether the input was damaged."""

    out_path: Path
    messages: int
    channels: int
    metadata: int
    attachments: int
    was_truncated: bool
    reason: str


def default_recovered_path(path: Path) -> Path:
    """``drill.mcap`` -> ``drill.recovered.mcap``.

    >>> default_recovered_path(Path("runs/drill.mcap"))
    PosixPath('runs/drill.recovered.mcap')
    """
    return path.with_name(f"{path.stem}.recovered{path.suffix or '.mcap'}")


def recover(in_path: str | Path, out_path: str | Path | None = None) -> RecoverResult:
    """Copy every intact record of ``in_path`` into a new, indexed file.

    Parameters
    ----------
    in_path
        The damaged (or complete) MCAP file; it is never modified.
    out_path
        Where to write; by default ``NAME.recovered.mcap`` next to the input.

    Raises
    ------
    RecordingError
        When the input is not MCAP, or the output would overwrite the input.
    """
    src = Path(in_path)
    dst = Path(out_path) if out_path is not None else default_recovered_path(src)
    if dst.resolve() == src.resolve():
        raise RecordingError(path=str(dst), reason="recover writes a new file; give another OUT")
    scan = Scan()
    schema_ids: dict[int, int] = {}
    channel_ids: dict[int, int] = {}
    counts = {"messages": 0, "metadata": 0, "attachments": 0}
    try:
        stream = open(dst, "wb")  # noqa: SIM115
    except OSError as exc:
        raise RecordingError(path=str(dst), reason=exc.strerror or str(exc)) from None
    try:
        with stream:
            _copy(src, stream, scan, counts, schema_ids, channel_ids)
    except RecordingError:
        dst.unlink(missing_ok=True)  # nothing half-written is left behind
        raise
    return RecoverResult(
        out_path=dst,
        messages=counts["messages"],
        channels=len(channel_ids),
        metadata=counts["metadata"],
        attachments=counts["attachments"],
        was_truncated=scan.truncated,
        reason=scan.error or ("no summary" if scan.truncated else ""),
    )


def _copy(
    src: Path,
    stream: BinaryIO,
    scan: Scan,
    counts: dict[str, int],
    schema_ids: dict[int, int],
    channel_ids: dict[int, int],
) -> None:
    from mcap.records import Attachment, Channel, Message, Metadata, Schema
    from mcap.writer import CompressionType, Writer

    writer = Writer(stream, compression=CompressionType.ZSTD)
    started = False
    for record in stream_records(src, scan):
        if not started:
            writer.start(profile=scan.profile, library=scan.library or LIBRARY)
            started = True
        if isinstance(record, Schema) and record.id not in schema_ids:
            schema_ids[record.id] = writer.register_schema(
                name=record.name, encoding=record.encoding, data=record.data
            )
        elif isinstance(record, Channel) and record.id not in channel_ids:
            channel_ids[record.id] = writer.register_channel(
                topic=record.topic,
                message_encoding=record.message_encoding,
                schema_id=schema_ids.get(record.schema_id, 0),
                metadata=dict(record.metadata),
            )
        elif isinstance(record, Message) and record.channel_id in channel_ids:
            writer.add_message(
                channel_id=channel_ids[record.channel_id],
                log_time=record.log_time,
                data=record.data,
                publish_time=record.publish_time,
                sequence=record.sequence,
            )
            counts["messages"] += 1
        elif isinstance(record, Metadata):
            writer.add_metadata(record.name, dict(record.metadata))
            counts["metadata"] += 1
        elif isinstance(record, Attachment):
            writer.add_attachment(
                create_time=record.create_time,
                log_time=record.log_time,
                name=record.name,
                media_type=record.media_type,
                data=record.data,
            )
            counts["attachments"] += 1
    if not started:
        writer.start(profile="", library=LIBRARY)
    writer.finish()  # type: ignore[no-untyped-call]
