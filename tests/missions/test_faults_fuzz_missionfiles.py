"""Mission files from outside (.waypoints, .plan): random text and mutations of real files give a
Mission or a MissionFileError with a reason, never another exception, and a refused file writes
nothing (reading is pure)."""

from __future__ import annotations

from pathlib import Path

from hypothesis import given, settings
from hypothesis import strategies as st

from missions import Mission, MissionError, parse_mission, parse_plan, parse_wpl, read_mission
from tests.missions.missions_golden import DATA

WPL = [(DATA / n).read_text() for n in ("rover_loop.waypoints", "fence.waypoints")]
PLAN = (DATA / "qgc_rover.plan").read_text()

WPL_PIECES = st.sampled_from(
    [*"\t\n\r -.0123456789eE", "QGC WPL 110\n", "nan", "inf", "16", "3", "1e400", "\ufeff"]
)
JSON_PIECES = st.sampled_from(
    [
        *'{}[],:"\n -.0123456789',
        "null",
        "true",
        '"items"',
        '"mission"',
        '"fileType"',
        '"Plan"',
        '"SimpleItem"',
        '"params"',
        '"command"',
        '"frame"',
        "1e400",
        "NaN",
    ]
)


def _parses_or_refuses(parse: object, text: str) -> None:
    try:
        got = parse(text)  # type: ignore[operator]
    except MissionError as exc:
        assert str(exc)  # a reason the operator can read
        return
    assert isinstance(got, Mission)


def _mutate(text: str, edits: list[tuple[int, int, str]]) -> str:
    chars = list(text)
    for where, kind, piece in edits:
        i = where % (len(chars) + 1)
        if kind == 0:
            chars.insert(i, piece)
        elif kind == 1 and chars:
            del chars[min(i, len(chars) - 1)]
        elif chars:
            chars[min(i, len(chars) - 1)] = piece
    return "".join(chars)


EDITS = st.lists(
    st.tuples(st.integers(0, 10_000), st.integers(0, 2), st.sampled_from([*'\t\n.-9 0x{}",:e'])),
    min_size=1,
    max_size=8,
)


@settings(max_examples=200, deadline=None)
@given(st.lists(WPL_PIECES, max_size=120).map("".join))
def test_random_waypoints_text(text: str) -> None:
    _parses_or_refuses(parse_wpl, "QGC WPL 110\n" + text)
    _parses_or_refuses(parse_mission, text)


@settings(max_examples=200, deadline=None)
@given(st.sampled_from(WPL), EDITS)
def test_mutated_waypoints_files(text: str, edits: list[tuple[int, int, str]]) -> None:
    _parses_or_refuses(parse_wpl, _mutate(text, edits))


@settings(max_examples=200, deadline=None)
@given(st.lists(JSON_PIECES, max_size=80).map("".join))
def test_random_plan_json(text: str) -> None:
    _parses_or_refuses(parse_plan, text)
    _parses_or_refuses(parse_mission, text)


@settings(max_examples=200, deadline=None)
@given(EDITS)
def test_mutated_plan_files(edits: list[tuple[int, int, str]]) -> None:
    _parses_or_refuses(parse_plan, _mutate(PLAN, edits))


@settings(max_examples=50, deadline=None)
@given(st.binary(max_size=400))
def test_random_bytes_on_disk_are_refused_or_read_and_nothing_is_written(data: bytes) -> None:
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        for name in ("m.waypoints", "m.plan"):
            path = Path(tmp) / name
            path.write_bytes(data)
            try:
                got = read_mission(path)
            except MissionError as exc:
                assert str(exc)
            else:
                assert isinstance(got, Mission)
            assert path.read_bytes() == data  # the input is never touched
        assert sorted(p.name for p in Path(tmp).iterdir()) == ["m.plan", "m.waypoints"]
