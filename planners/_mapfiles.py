"""Map and scenario files: Moving AI ``.map``/``.scen``, ASCII drawings and ``.npy`` arrays.

Moving AI's format (Sturtevant 2012): a header ``type octile``, ``height H``, ``width W``,
``map``, then H rows with the *northern* row first; ``.``, ``G`` and ``S`` are passable and
``@``, ``O``, ``T``, ``W`` blocked. A ``.scen`` line gives x as the column and y as the row from
the top, so both readers flip y into the canonical south-origin frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path as FsPath

import numpy as np

from planners._errors import MapFormatError
from planners._grid import MAX_CELLS, Cell, Georef, Grid

_PASSABLE = frozenset(".GS")
_BLOCKED = frozenset("@OTW")
_ASCII_FREE = frozenset(".SGo*+x")
_ASCII_BLOCKED = frozenset("#@")


def _check_size(source: str, width: int, height: int) -> None:
    if width < 1 or height < 1:
        raise MapFormatError(source=source, reason=f"size {width} x {height} has no cells")
    if width * height > MAX_CELLS:
        raise MapFormatError(
            source=source,
            reason=f"{width} x {height} = {width * height} cells exceeds the {MAX_CELLS} limit",
        )


def parse_movingai(text: str, *, source: str = "<map>", georef: Georef | None = None) -> Grid:
    lines = text.splitlines()
    header: dict[str, str] = {}
    i = 0
    while i < len(lines) and lines[i].strip() != "map":
        parts = lines[i].split()
        if len(parts) != 2:
            raise MapFormatError(source=source, line=i + 1, reason=f"bad header line {lines[i]!r}")
        header[parts[0]] = parts[1]
        i += 1
    if i == len(lines):
        raise MapFormatError(source=source, reason="no 'map' line: not a Moving AI map")
    if header.get("type") != "octile":
        raise MapFormatError(source=source, line=1, reason="expected 'type octile'")
    try:
        height, width = int(header["height"]), int(header["width"])
    except (KeyError, ValueError):
        raise MapFormatError(
            source=source, reason="header needs integer height and width"
        ) from None
    _check_size(source, width, height)
    rows = lines[i + 1 : i + 1 + height]
    if len(rows) != height:
        raise MapFormatError(source=source, reason=f"expected {height} rows, found {len(rows)}")
    occupied = np.zeros((height, width), dtype=np.bool_)
    for r, row in enumerate(rows):
        row = row.rstrip("\r")
        if len(row) != width:
            raise MapFormatError(
                source=source, line=i + 2 + r, reason=f"row has {len(row)} cells, expected {width}"
            )
        bad = set(row) - _PASSABLE - _BLOCKED
        if bad:
            raise MapFormatError(
                source=source, line=i + 2 + r, reason=f"unknown terrain {sorted(bad)!r}"
            )
        occupied[height - 1 - r] = [c in _BLOCKED for c in row]
    return Grid(occupied=occupied, georef=georef or Georef())


def format_movingai(grid: Grid) -> str:
    rows = [
        "".join("@" if b else "." for b in grid.blocked[y]) for y in range(grid.height - 1, -1, -1)
    ]
    return (
        "\n".join(["type octile", f"height {grid.height}", f"width {grid.width}", "map", *rows])
        + "\n"
    )


def parse_ascii(text: str, *, source: str = "<ascii>", georef: Georef | None = None) -> Grid:
    rows = [line.rstrip() for line in text.splitlines() if line.strip()]
    if not rows:
        raise MapFormatError(source=source, reason="no rows")
    width = len(rows[0])
    _check_size(source, width, len(rows))
    occupied = np.zeros((len(rows), width), dtype=np.bool_)
    for r, row in enumerate(rows):
        if len(row) != width:
            raise MapFormatError(
                source=source, line=r + 1, reason=f"row has {len(row)} cells, expected {width}"
            )
        bad = set(row) - _ASCII_FREE - _ASCII_BLOCKED
        if bad:
            raise MapFormatError(source=source, line=r + 1, reason=f"unknown cells {sorted(bad)!r}")
        occupied[len(rows) - 1 - r] = [c in _ASCII_BLOCKED for c in row]
    return Grid(occupied=occupied, georef=georef or Georef())


def format_ascii(grid: Grid, marks: dict[Cell, str]) -> str:
    out = []
    for y in range(grid.height - 1, -1, -1):
        row = []
        for x in range(grid.width):
            mark = marks.get((x, y))
            row.append(mark if mark is not None else ("#" if grid.blocked[y, x] else "."))
        out.append("".join(row))
    return "\n".join(out) + "\n"


def read_map(path: str | FsPath, *, georef: Georef | None = None) -> Grid:
    """Read a map file, choosing the format by its suffix (``.map``, ``.npy``, else ASCII)."""
    p = FsPath(path)
    try:
        if p.suffix == ".npy":
            return _read_npy(p, georef)
        text = p.read_text(encoding="ascii")
    except FileNotFoundError:
        raise MapFormatError(source=str(p), reason="no such file") from None
    except (UnicodeDecodeError, IsADirectoryError, PermissionError) as exc:
        raise MapFormatError(source=str(p), reason=f"cannot read: {exc}") from None
    if p.suffix == ".map" or text.startswith("type "):
        return parse_movingai(text, source=str(p), georef=georef)
    return parse_ascii(text, source=str(p), georef=georef)


def _read_npy(p: FsPath, georef: Georef | None) -> Grid:
    try:
        # Mapped, not read: the header's shape is checked before the cells are loaded.
        mapped = np.load(p, allow_pickle=False, mmap_mode="r")
    except (ValueError, OSError) as exc:
        raise MapFormatError(source=str(p), reason=f"not a .npy array: {exc}") from None
    if mapped.ndim != 2:
        raise MapFormatError(
            source=str(p), reason=f"expected a 2-D array, got shape {mapped.shape}"
        )
    _check_size(str(p), mapped.shape[1], mapped.shape[0])
    array = np.array(mapped)
    del mapped
    if array.dtype == np.bool_:
        return Grid(occupied=array, georef=georef or Georef())
    if not np.issubdtype(array.dtype, np.number):
        raise MapFormatError(source=str(p), reason=f"unsupported dtype {array.dtype}")
    # A numeric array is a cost map: inf (or any value < 1 besides 0, which means free) is
    # read the way the Grid defines it, so a saved cost map loads unchanged.
    cost = np.where(array == 0, 1.0, array.astype(np.float64))
    if np.isnan(cost).any() or (cost < 1.0).any():
        raise MapFormatError(source=str(p), reason="cost values must be 0 (free), >= 1 or inf")
    return Grid(
        occupied=np.zeros(array.shape, dtype=np.bool_), cost=cost, georef=georef or Georef()
    )


def write_map(grid: Grid, path: str | FsPath) -> None:
    p = FsPath(path)
    if p.suffix == ".npy":
        np.save(p, grid.blocked if grid.cost is None else np.where(grid.blocked, np.inf, grid.cost))
    elif p.suffix == ".map":
        p.write_text(format_movingai(grid), encoding="ascii")
    else:
        p.write_text(format_ascii(grid, {}), encoding="ascii")


@dataclass(frozen=True, slots=True, kw_only=True)
class Scenario:
    """One Moving AI query, with its cells already in the canonical frame."""

    bucket: int
    map_name: str
    start: Cell
    goal: Cell
    optimal_length: float


def parse_scenarios(text: str, *, source: str = "<scen>") -> list[Scenario]:
    lines = text.splitlines()
    if not lines or not lines[0].startswith("version"):
        raise MapFormatError(source=source, line=1, reason="expected 'version 1'")
    out = []
    for n, line in enumerate(lines[1:], start=2):
        parts = line.split()
        if not parts:
            continue
        if len(parts) != 9:
            raise MapFormatError(
                source=source, line=n, reason=f"expected 9 fields, got {len(parts)}"
            )
        try:
            bucket, _width, height, sx, sy, gx, gy = (int(p) for p in (parts[0], *parts[2:8]))
            optimal = float(parts[8])
        except ValueError:
            raise MapFormatError(source=source, line=n, reason="non-numeric field") from None
        if not math.isfinite(optimal):
            raise MapFormatError(source=source, line=n, reason="optimal length is not finite")
        out.append(
            Scenario(
                bucket=bucket,
                map_name=parts[1],
                start=(sx, height - 1 - sy),
                goal=(gx, height - 1 - gy),
                optimal_length=optimal,
            )
        )
    return out


def read_scenarios(path: str | FsPath) -> list[Scenario]:
    p = FsPath(path)
    try:
        return parse_scenarios(p.read_text(encoding="ascii"), source=str(p))
    except FileNotFoundError:
        raise MapFormatError(source=str(p), reason="no such file") from None
