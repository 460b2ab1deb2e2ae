"""Errors of the simulated rover and the SITL attach bridge.

::

    RoverError
     ├── RoverConfigError       a bad option (home, speed-up, impairment, map georeference)
     ├── ProtocolStateError     an illegal transition of the mission-protocol state machine
     └── AttachError            the external SITL vehicle could not be reached or went silent

The world and sensor modules of ``sitl_bridge`` keep their own tree; the integrator may hang
both under one package root.
"""

from __future__ import annotations


class RoverError(Exception):
    """Root of the simulated rover's errors."""


class RoverConfigError(RoverError):
    """A rover option that cannot work, named with the value and why."""

    def __init__(self, *, option: str, value: object, reason: str) -> None:
        self.option = option
        self.value = value
        self.reason = reason
        super().__init__(f"{option} {value!r}: {reason}")


class ProtocolStateError(RoverError):
    """The mission-protocol state machine was asked to make a move its state forbids."""

    def __init__(self, *, state: str, operation: str) -> None:
        self.state = state
        self.operation = operation
        super().__init__(f"cannot {operation} in state {state}")


class AttachError(RoverError):
    """The external SITL vehicle did not answer (connection string and what was missing)."""

    def __init__(self, *, connection: str, reason: str) -> None:
        self.connection = connection
        self.reason = reason
        super().__init__(f"SITL vehicle at {connection}: {reason}")
