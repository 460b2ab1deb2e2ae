"""An incident's size: its burning area estimated from its alert area (``burning_cells``), and
the book's running estimate (``IncidentBook.size``) as alerts arrive, merge and are checked."""

from __future__ import annotations

import numpy as np
import pytest

from gcs._alerts import Alert
from gcs._incidents import BurningArea, IncidentBook, alert_reach, burning_cells

Cell = tuple[int, int]
REACH = alert_reach(2.5)


def grown(burning: list[Cell], reach: tuple[Cell, ...] = REACH) -> set[Cell]:
    """The alert area ideal sensors raise around ``burning``: it dilated by the reach."""
    return {(x + dx, y + dy) for x, y in burning for dx, dy in reach}


def block(x0: int, y0: int, w: int, h: int) -> list[Cell]:
    return [(x, y) for x in range(x0, x0 + w) for y in range(y0, y0 + h)]


def alert(cell: Cell) -> Alert:
    return Alert(cell=cell, seq=0, stamp_ns=1, sim_s=0.0, temperature_c=90.0, rule="threshold",
                 via="direct", received_ns=1)  # fmt: skip


def test_the_reach_is_a_euclidean_disc() -> None:
    assert alert_reach(0.0) == ((0, 0),) == alert_reach(0.9)
    assert set(alert_reach(1.5)) == {(dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1)}
    disc = set(alert_reach(2.5))
    assert len(disc) == 21 and (2, 1) in disc and (2, 2) not in disc and (3, 0) not in disc
    assert len(alert_reach(3.0)) == 29
    # Symmetric (the incremental erosion relies on it) and the centre first.
    for r in (0.5, 1.0, 1.5, 2.0, 2.5, 3.2, 4.7):
        offsets = alert_reach(r)
        assert offsets[0] == (0, 0) and set(offsets) == {(-x, -y) for x, y in offsets}
    for bad in (-1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="alert reach"):
            alert_reach(bad)
    with pytest.raises(ValueError, match="alert reach"):
        IncidentBook(reach_cells=-0.5)


@pytest.mark.parametrize(
    ("name", "burning"),
    [
        ("one cell", [(0, 0)]),
        ("two apart", [(0, 0), (20, 0)]),
        ("5 x 5", block(0, 0, 5, 5)),
        ("12 x 3", block(0, 0, 12, 3)),
        ("line", [(x, 0) for x in range(10)]),
        ("diagonal", [(k, k) for k in range(8)]),
        ("disc", [(x, y) for x in range(-8, 9) for y in range(-8, 9) if x * x + y * y <= 64]),
    ],
)
def test_an_alert_area_is_sized_at_the_fire_that_raised_it(name: str, burning: list[Cell]) -> None:
    area = grown(burning)
    assert len(area) > 1.6 * len(burning)
    assert burning_cells(area) == len(burning)
    assert burning_cells(sorted(area, reverse=True)) == len(burning)


def test_a_gap_narrower_than_the_reach_counts_as_burning() -> None:
    """The erosion of a dilation is the fire's closing: two fires a cell apart read as one
    fire with the cell between them (the sensors cannot tell), never as more than the area."""
    area = grown([(0, 0), (2, 0)])
    assert burning_cells(area) == 3


def test_bounds_empty_partial_and_no_erosion() -> None:
    assert burning_cells([]) == 0
    # A fire whose alerts have only begun to arrive: at least one cell, at most the alerts.
    for n in (1, 2, 7, 20):
        assert burning_cells(sorted(REACH)[:n]) == 1
    # With a reach of 0 nothing is eroded: the size is the alert area, as before.
    area = grown(block(0, 0, 4, 4))
    assert burning_cells(area, reach_cells=0.0) == len(area)
    # Duplicates are one cell.
    assert burning_cells([(0, 0), (0, 0)]) == 1


def test_a_failed_node_inside_the_fire_does_not_cut_a_hole() -> None:
    burning = block(0, 0, 10, 10)
    area = grown(burning)
    for hole in [(4, 4), (0, 9), (-1, 5)]:  # inside, at the fire's corner, in the reach
        assert burning_cells(area - {hole}) == len(burning)
    # A node missing on the alert area's outline is a notch, not a hole (five neighbours): the
    # fire cells that reach it are not counted, a few of them.
    assert len(burning) - 3 <= burning_cells(area - {(-2, 5)}) < len(burning)
    # Two side by side: each still has 7 of its 8 neighbours alerting.
    assert burning_cells(area - {(4, 4), (5, 4)}) == len(burning)
    # A 2 x 2 block of silent nodes (5 of 8 each) is not filled: the fire cells whose reach
    # holds one of them are not counted (a 6 x 6 square without its corners, 32 cells).
    square = {(4, 4), (5, 4), (4, 5), (5, 5)}
    assert burning_cells(area - square) == len(burning) - 32


def test_a_growing_area_never_shrinks_and_agrees_with_the_whole() -> None:
    """Fed in pieces (as alerts arrive) in any order, the estimate only grows, stays within
    [1, alerts], and ends where the whole area at once would."""
    rng = np.random.default_rng(2026)
    for trial in range(20):
        burning = {
            (int(x), int(y)) for x, y in rng.integers(0, 12, size=(int(rng.integers(1, 40)), 2))
        }
        cells = sorted(grown(sorted(burning)))
        rng.shuffle(cells)
        area = BurningArea()
        last = 0
        for start in range(0, len(cells), 7):
            area.add(cells[start : start + 7])
            assert 1 <= area.cells <= area.alerting
            assert area.cells >= last, trial
            last = area.cells
        assert area.cells == burning_cells(cells)
        # The closing of the fire: at least the fire itself.
        assert area.cells >= len(burning)


def test_the_book_keeps_the_size_through_growth_merge_and_check() -> None:
    book = IncidentBook(join_cells=3)
    west, east = grown(block(0, 0, 3, 3)), grown(block(12, 0, 3, 3))
    for cell in sorted(west):
        added = book.add(alert(cell))
    f1 = added.incident
    assert book.size(f1) == 9 and len(f1.cells) == len(west)
    for cell in sorted(east):
        added = book.add(alert(cell))
    f2 = added.incident
    assert f2.id == "F2" and book.size(f2) == 9
    # The cells between the two join them: one fire, sized as the whole area.
    bridge = grown([(x, 1) for x in range(3, 12)])
    for cell in sorted(bridge - west - east):
        added = book.add(alert(cell))
    merged = book.get("F1")
    assert merged is not None and book.get("F2") is None
    assert book.size(merged) == burning_cells(merged.cells)
    assert book.size(merged) >= 9 + 9 + 9
    # Pumped and checked: the cells move to the suspects, the size starts over.
    checked = book.start_check("F1", now_ns=5)
    assert book.size(checked) == 0
    again = book.add(alert((6, 1))).incident
    assert again.id == "F1" and book.size(again) == 1
    # An incident that is not the book's (a stale copy) is sized from its own cells.
    assert book.size(f1) == 9


def reference(alert_cells: set[Cell], reach: tuple[Cell, ...]) -> int:
    """The estimate written out plainly: fill, erode, count, bound."""
    if not alert_cells:
        return 0
    eight = [(dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if dx or dy]
    around = {(x + dx, y + dy) for x, y in alert_cells for dx, dy in eight} - alert_cells
    filled = {
        c for c in around if sum((c[0] + dx, c[1] + dy) in alert_cells for dx, dy in eight) >= 7
    }
    inside = alert_cells | filled
    core = sum(all((x + dx, y + dy) in inside for dx, dy in reach) for x, y in inside)
    return len(alert_cells) if len(reach) == 1 else min(len(alert_cells), max(1, core))


def test_the_running_estimate_is_the_plain_one_on_random_areas() -> None:
    """Random alert areas (scattered fires grown by the reach, with silent nodes knocked out),
    fed in random order and pieces: the same number as filling, eroding and counting at once."""
    rng = np.random.default_rng(12)
    for reach_cells in (0.0, 1.0, 1.5, 2.5, 3.0):
        reach = alert_reach(reach_cells)
        for _ in range(15):
            n = int(rng.integers(1, 30))
            burning = [(int(x), int(y)) for x, y in rng.integers(0, 15, size=(n, 2))]
            area = grown(burning, reach)
            silent = {c for c in area if rng.random() < 0.08}
            cells = sorted(area - silent)
            rng.shuffle(cells)
            running = BurningArea(reach_cells=reach_cells)
            for start in range(0, len(cells), 11):
                running.add(cells[start : start + 11])
            assert running.cells == reference(set(cells), reach), (reach_cells, n)
