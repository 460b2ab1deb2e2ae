"""How far apart two reports may be and still be one fire (``IncidentBook(join_cells=)``).

Sensor nodes read the heat of fires a few cells away, so a front is reported by nodes ahead of
it: with the default (the eight neighbours) each such report opens an incident of its own."""

from __future__ import annotations

import pytest

from gcs._alerts import Alert
from gcs._incidents import IncidentBook


def alert(x: int, y: int, t: int = 1) -> Alert:
    return Alert(cell=(x, y), seq=0, stamp_ns=t, sim_s=0.0, temperature_c=90.0,
                 rule="threshold", via="direct", received_ns=t)  # fmt: skip


def test_by_default_only_the_eight_neighbours_join() -> None:
    book = IncidentBook()
    assert book.add(alert(10, 10)).incident.id == "F1"
    assert book.add(alert(11, 11)).incident.id == "F1"
    assert book.add(alert(13, 11)).incident.id == "F2"  # two cells from F1's nearest


def test_reports_within_the_reach_join_one_fire_and_farther_ones_do_not() -> None:
    book = IncidentBook(join_cells=3)
    assert book.add(alert(10, 10)).incident.id == "F1"
    assert book.add(alert(13, 7)).incident.id == "F1"  # three cells in each direction
    assert book.add(alert(17, 10)).incident.id == "F2"  # four from (13, 7): a fire of its own
    joined = book.add(alert(15, 9))  # within three of both: they are one fire
    assert joined.incident.id == "F1"
    assert [i.id for i in joined.absorbed] == ["F2"]
    assert set(joined.incident.cells) == {(10, 10), (13, 7), (17, 10), (15, 9)}
    assert len(book) == 1


def test_a_front_reported_ahead_of_itself_is_one_incident() -> None:
    # Nodes alert up to three cells ahead of a burning line (the simulator's heat radius): a
    # line burning at x = 20 and its nodes' reports at x = 21..23, every other row reporting.
    reports = [(x, y) for y in range(0, 30, 2) for x in (23, 20, 22, 21)]
    for reach, incidents in ((1, 15), (3, 1)):
        book = IncidentBook(join_cells=reach)
        for i, (x, y) in enumerate(reports):
            book.add(alert(x, y, t=i + 1))
        assert len(book.live()) == incidents, (reach, len(book.live()))


def test_a_reach_below_one_is_refused() -> None:
    with pytest.raises(ValueError, match="join_cells"):
        IncidentBook(join_cells=0)
