"""A spreading fire grows its incident without rescanning it (issue 12: 12,000 cells, one alert
each) and the shortcut keeps the book exactly as the general rule would: checked against a plain model
of the rule over random fires, pumps and checks."""

from __future__ import annotations

import time
from dataclasses import dataclass

from hypothesis import given, settings
from hypothesis import strategies as st

from gcs._alerts import Alert
from gcs._incidents import LIVE, IncidentBook, IncidentState

Cell = tuple[int, int]


def alert(cell: Cell, t: int) -> Alert:
    return Alert(cell=cell, seq=0, stamp_ns=t, sim_s=0.0, temperature_c=90.0, rule="threshold",
                 via="direct", received_ns=t)  # fmt: skip


@dataclass
class Fire:
    cells: list[Cell]
    rep: list[Cell]
    suspect: list[Cell]
    first: int
    out: bool = False


class Model:
    """The rule in the module's words, with lists and scans: join the adjacent live incident,
    merge the ones a cell touches into the oldest (the committed one first), a reported suspect
    burns again."""

    def __init__(self) -> None:
        self.inc: dict[str, Fire] = {}
        self.next = 1

    def live(self) -> list[str]:
        return [i for i, v in self.inc.items() if not v.out]

    def add(self, cell: Cell, t: int) -> str:
        near = {(cell[0] + dx, cell[1] + dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1)}
        touching = sorted(
            (i for i in self.live() if near & {*self.inc[i].cells, *self.inc[i].suspect}),
            key=lambda i: (self.inc[i].first, int(i[1:])),
        )
        if not touching:
            name = f"F{self.next}"
            self.next += 1
            self.inc[name] = Fire(cells=[cell], rep=[cell], suspect=[], first=t)
            return name
        keep = touching[0]
        k = self.inc[keep]
        for other in touching[1:]:
            o = self.inc.pop(other)
            k.cells += [c for c in o.cells if c not in k.cells]
            k.rep += [c for c in o.rep if c not in k.rep]
            k.suspect += [c for c in o.suspect if c not in k.suspect]
            k.first = min(k.first, o.first)
        if cell in k.suspect:
            k.suspect.remove(cell)
        if cell not in k.cells:
            k.cells.append(cell)
        if cell not in k.rep:
            k.rep.append(cell)
        return keep


@settings(max_examples=150, deadline=None)
@given(
    steps=st.lists(
        st.one_of(
            st.tuples(st.just("alert"), st.integers(0, 11), st.integers(0, 11)),
            st.tuples(st.just("pump"), st.integers(0, 5), st.just(0)),
            st.tuples(st.just("end"), st.integers(0, 5), st.just(0)),
        ),
        max_size=80,
    )
)
def test_the_book_grows_as_the_rule_says(steps: list[tuple[str, int, int]]) -> None:
    book, model = IncidentBook(), Model()
    for t, (op, a, b) in enumerate(steps, start=1):
        if op == "alert":
            got = book.add(alert((a, b), t)).incident
            assert got.id == model.add((a, b), t)
        else:
            live = sorted(model.live())
            if not live:
                continue
            name = live[a % len(live)]
            m = model.inc[name]
            if op == "pump":
                book.start_check(name, now_ns=t)
                m.suspect = list(dict.fromkeys([*m.suspect, *m.cells, *m.rep]))
                m.cells, m.rep = [], []
            else:
                book.end_check(name)
                m.suspect = []
        # Every incident as the model has it, and the cell index exactly its live cells.
        assert {i.id for i in book.all()} == set(model.inc)
        index: dict[Cell, str] = {}
        for i in book.all():
            m = model.inc[i.id]
            assert list(i.cells) == m.cells
            assert list(i.reported_by) == m.rep
            assert list(i.suspect) == m.suspect
            assert i.first_seen_ns == m.first
            if i.state in LIVE:
                index.update((c, i.id) for c in (*i.cells, *i.suspect))
            assert book.at(i.cells[0]) == i if i.cells else True
        assert book._by_cell == index


def test_a_fire_of_ten_thousand_cells_is_filed_without_rescanning_it() -> None:
    # 10,000 alerts of one fire filed one by one. Measured on the 2-core machine under a load
    # of 18: the general rule (a scan of the incident and a rebuilt index per alert) 28 s;
    # growing in place (only the tuples copied, in C) 0.8 s.
    book = IncidentBook()
    began = time.perf_counter()
    for k in range(10_000):
        book.add(alert((k % 100, k // 100), k))
    took_s = time.perf_counter() - began
    (fire,) = book.all()
    assert len(fire.cells) == len(fire.reported_by) == 10_000
    assert fire.state is IncidentState.NEW
    assert len(book._by_cell) == 10_000
    assert took_s < 8.0, f"{took_s:.1f} s to file 10,000 alerts of one fire"
