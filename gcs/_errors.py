"""Errors raised by ground control.

The tree (the vehicle-link and ground-control modules add their leaves here)::

    GcsError
     +-- LinkError            a vehicle link cannot be opened, or went silent
     +-- CommandError         a COMMAND_LONG/INT was refused or never acknowledged
     +-- MissionTransferError an upload, download or clear failed (carries the MISSION_ACK)
     +-- AlertError           an alert payload was rejected (malformed, stale, forged...)
     +-- IncidentStateError   an incident cannot make that move in its life cycle
     +-- OperatorError        an operator command cannot be carried out (``code`` says why)
"""

from __future__ import annotations


class GcsError(Exception):
    """Root of every error ground control raises."""


class LinkError(GcsError):
    def __init__(self, *, connection: str, reason: str) -> None:
        self.connection, self.reason = connection, reason
        super().__init__(f"{connection}: {reason}")


class CommandError(GcsError):
    """``result`` is the MAV_RESULT name (``"DENIED"``, ``"FAILED"``...) or ``"TIMEOUT"``."""

    def __init__(self, *, command: str, result: str, detail: str = "") -> None:
        self.command, self.result, self.detail = command, result, detail
        extra = f": {detail}" if detail else ""
        super().__init__(f"{command} refused ({result}){extra}")


class MissionTransferError(GcsError):
    """``result`` is the MAV_MISSION_RESULT name (``"NO_SPACE"``...) or ``"TIMEOUT"``."""

    def __init__(self, *, operation: str, result: str, mission_type: str, detail: str = "") -> None:
        self.operation, self.result, self.mission_type, self.detail = (
            operation,
            result,
            mission_type,
            detail,
        )
        extra = f": {detail}" if detail else ""
        super().__init__(f"{operation} of the {mission_type} failed ({result}){extra}")


class AlertError(GcsError):
    def __init__(self, *, key: str, reason: str) -> None:
        self.key, self.reason = key, reason
        super().__init__(f"alert on {key} rejected: {reason}")


class IncidentStateError(GcsError):
    def __init__(self, *, incident: str, reason: str) -> None:
        self.incident, self.reason = incident, reason
        super().__init__(f"incident {incident}: {reason}")


class OperatorError(GcsError):
    """``code`` is the typed error an operator command replies with, one of
    ``logs._schemas_gcs.COMMAND_ERRORS`` (``"bad_request"``, ``"unknown_vehicle"``,
    ``"unknown_incident"``, ``"outside_grid"``, ``"unknown_planner"``,
    ``"vehicle_unavailable"``, ``"no_path"``, ``"vehicle_refused"``...)."""

    def __init__(self, *, code: str, detail: str) -> None:
        self.code, self.detail = code, detail
        super().__init__(f"{code}: {detail}")
