"""Argument parsing shared by the commands: cells, coordinates, and the error exit."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

EXIT_OK = 0
EXIT_BAD_INPUT = 1
EXIT_NO_RESULT = 2


def cell(text: str) -> tuple[int, int]:
    """``X,Y`` -> a canonical cell; argparse reports the bad value by name."""
    parts = text.split(",")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"expected X,Y (two integers), got {text!r}")
    try:
        return (int(parts[0]), int(parts[1]))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y (two integers), got {text!r}") from None


def floats(count: int, names: str) -> Callable[[str], tuple[float, ...]]:
    """A parser for ``count`` comma-separated numbers, named in the error as ``names``."""

    def parse(text: str) -> tuple[float, ...]:
        parts = text.split(",")
        try:
            values = tuple(float(p) for p in parts)
        except ValueError:
            values = ()
        if len(values) != count:
            raise argparse.ArgumentTypeError(f"expected {names}, got {text!r}")
        return values

    return parse


def fail(message: str, code: int = EXIT_BAD_INPUT) -> int:
    print(f"fireline: {message}", file=sys.stderr)
    return code
