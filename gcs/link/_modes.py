"""ArduPilot Rover flight modes: the HEARTBEAT ``custom_mode`` numbers and their names.

Source: ArduPilot ``Rover/mode.h`` (``enum class Number``), the same table MAVProxy's
``mavutil.mode_mapping_rover`` holds.
"""

from __future__ import annotations

ROVER_MODES: dict[int, str] = {
    0: "MANUAL",
    1: "ACRO",
    3: "STEERING",
    4: "HOLD",
    5: "LOITER",
    6: "FOLLOW",
    7: "SIMPLE",
    8: "DOCK",
    9: "CIRCLE",
    10: "AUTO",
    11: "RTL",
    12: "SMART_RTL",
    15: "GUIDED",
    16: "INITIALISING",
}
ROVER_MODE_NUMBERS: dict[str, int] = {name: number for number, name in ROVER_MODES.items()}


def mode_name(custom_mode: int) -> str:
    """The Rover mode name of a HEARTBEAT ``custom_mode``.

    >>> mode_name(10), mode_name(2)
    ('AUTO', 'MODE_2')
    """
    return ROVER_MODES.get(custom_mode, f"MODE_{custom_mode}")


def mode_number(name: str) -> int:
    """The ``custom_mode`` of a Rover mode name (case-insensitive); ``KeyError`` if unknown.

    >>> mode_number("auto")
    10
    """
    try:
        return ROVER_MODE_NUMBERS[name.upper()]
    except KeyError:
        known = ", ".join(sorted(ROVER_MODE_NUMBERS))
        raise KeyError(f"unknown Rover mode {name!r} (known: {known})") from None
