"""Map and scenario files from outside: any text gives a Grid or a MapFormatError, never a crash."""

from hypothesis import given, settings
from hypothesis import strategies as st

from planners import MapFormatError, parse_scenarios
from planners._mapfiles import parse_ascii, parse_movingai

PIECES = st.sampled_from([*".GS@OTW#x\r\n \t0123456789", "type octile\n", "map\n", "height 2\n"])


@settings(max_examples=300, deadline=None)
@given(st.lists(PIECES, max_size=80).map("".join))
def test_movingai_text(text):
    try:
        grid = parse_movingai(text)
    except MapFormatError:
        return
    assert grid.width >= 1 and grid.height >= 1


@settings(max_examples=300, deadline=None)
@given(
    st.integers(0, 6),
    st.integers(0, 6),
    st.lists(st.text(st.sampled_from(".@T\r"), max_size=8), max_size=8),
)
def test_movingai_headers_and_rows(height, width, rows):
    text = f"type octile\nheight {height}\nwidth {width}\nmap\n" + "\n".join(rows)
    try:
        grid = parse_movingai(text)
    except MapFormatError:
        return
    assert (grid.height, grid.width) == (height, width)


@settings(max_examples=300, deadline=None)
@given(st.text(st.sampled_from(list(".#SG*\n ?")), max_size=120))
def test_ascii_text(text):
    try:
        grid = parse_ascii(text)
    except MapFormatError:
        return
    assert grid.width >= 1


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=300))
def test_scenario_text(text):
    try:
        parse_scenarios("version 1\n" + text)
    except MapFormatError:
        pass
