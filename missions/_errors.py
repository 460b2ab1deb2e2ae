"""Errors raised by the missions package.

The tree::

    MissionError
     +-- MissionFileError     a mission file cannot be read (carries the line number)
     +-- MissionItemError     an item cannot be encoded or decoded (bad coordinate, frame...)
     +-- GeoreferenceError    a position cannot be mapped to or from the grid
"""

from __future__ import annotations


class MissionError(Exception):
    """Root of every error ``missions`` raises."""


class MissionFileError(MissionError):
    def __init__(self, *, source: str, reason: str, line: int | None = None) -> None:
        self.source, self.reason, self.line = source, reason, line
        where = f" line {line}" if line is not None else ""
        super().__init__(f"{source}{where}: {reason}")


class MissionItemError(MissionError):
    def __init__(self, *, reason: str, seq: int | None = None) -> None:
        self.reason, self.seq = reason, seq
        where = f"item {seq}: " if seq is not None else ""
        super().__init__(f"{where}{reason}")


class GeoreferenceError(MissionError):
    def __init__(self, *, reason: str) -> None:
        self.reason = reason
        super().__init__(reason)
