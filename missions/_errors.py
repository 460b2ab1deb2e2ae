"""Errors raised by the missions package.

The tree::

    MissionError
     +-- MissionFileError     a mission file cannot be read or written (carries the line number)
     +-- MissionItemError     an item cannot be encoded or decoded (bad coordinate, frame...)
     +-- GeoreferenceError    a position cannot be mapped to or from the grid
     +-- ProfileError         a vehicle profile value is out of range (speed, pump, PWM...)
     +-- MissionBuildError    a mission cannot be built from this path (off the grid, blocked,
                              the fire out of the pump's reach)

Every error carries the values that caused it, so a caller can act on it without parsing the
message.
"""

from __future__ import annotations


class MissionError(Exception):
    """Root of every error ``missions`` raises."""


class MissionFileError(MissionError):
    """``line`` is 1-based (the first line of the file is line 1); None for whole-file faults."""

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


class ProfileError(MissionError):
    def __init__(self, *, field: str, value: object, reason: str) -> None:
        self.field, self.value, self.reason = field, value, reason
        super().__init__(f"vehicle profile {field}={value!r}: {reason}")


class MissionBuildError(MissionError):
    def __init__(self, *, reason: str) -> None:
        self.reason = reason
        super().__init__(reason)
