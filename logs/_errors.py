"""Errors raised by the wire layer and the recorder.

The tree::

    LogError
     +-- PayloadError        a Zenoh payload is not valid JSON or breaks its schema
     +-- RecordingError      an MCAP file cannot be written, read or recovered
     +-- KeyFileError        a signing key file is missing, malformed or readable by others

A ``PayloadError`` names the key and the reason, so the receiver can count and log it.
"""

from __future__ import annotations


class LogError(Exception):
    """Root of every error ``logs`` raises."""


class PayloadError(LogError):
    def __init__(self, *, key: str, reason: str) -> None:
        self.key, self.reason = key, reason
        super().__init__(f"bad payload on {key}: {reason}")


class RecordingError(LogError):
    def __init__(self, *, path: str, reason: str) -> None:
        self.path, self.reason = path, reason
        super().__init__(f"{path}: {reason}")


class KeyFileError(LogError):
    def __init__(self, *, path: str, reason: str) -> None:
        self.path, self.reason = path, reason
        super().__init__(f"key file {path}: {reason}")
