"""QGC WPL 110: golden files, exact round trips, pymavlink's loader, and bad files refused."""

from __future__ import annotations

import math
import os
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from missions import (
    Cmd,
    Fence,
    FencePolygon,
    Frame,
    Home,
    Mission,
    MissionFileError,
    MissionItem,
    MissionType,
    RallyPoint,
    fire_response_mission,
    format_wpl,
    parse_wpl,
    read_mission,
    write_mission,
)
from planners import Georef, Grid, plan
from tests.missions.missions_golden import DATA, assert_same_mission, expected, mission_json


@pytest.mark.parametrize("name", ["rover_loop", "mission_planner_crlf", "fence", "rally"])
def test_golden_files_read_as_their_expected_items(name: str) -> None:
    mission = read_mission(DATA / f"{name}.waypoints")
    assert mission_json(mission) == expected(name)


@pytest.mark.parametrize("name", ["rover_loop", "mission_planner_crlf"])
def test_golden_missions_write_back_to_the_same_items(name: str, tmp_path: Path) -> None:
    mission = read_mission(DATA / f"{name}.waypoints")
    out = tmp_path / "again.waypoints"
    write_mission(out, mission)
    assert_same_mission(read_mission(out), mission)


def test_written_lines_have_the_exact_field_order_and_tabs() -> None:
    m = Mission(
        home=Home(lat_deg=-35.3632621, lon_deg=149.1652374, alt_m=584.09),
        items=(
            MissionItem(
                command=Cmd.NAV_LOITER_TIME,
                param1=30.0,
                lat_deg=-35.3628813,
                lon_deg=149.1652219,
                autocontinue=False,
            ),
        ),
    )
    lines = format_wpl(m).splitlines()
    assert lines[0] == "QGC WPL 110"
    home = lines[1].split("\t")
    item = lines[2].split("\t")
    assert len(home) == len(item) == 12
    # seq current frame command p1 p2 p3 p4 lat lon alt autocontinue
    assert home[:4] == ["0", "1", "0", "16"]
    assert home[8:] == ["-35.36326210", "149.16523740", "584.090000", "1"]
    assert item[:5] == ["1", "0", "3", "19", "30.000000"]
    assert item[8:] == ["-35.36288130", "149.16522190", "0.000000", "0"]


finite = st.floats(-1e7, 1e7, allow_nan=False, allow_subnormal=True)
params = st.one_of(finite, st.just(math.nan))
items = st.builds(
    MissionItem,
    command=st.sampled_from(
        [
            Cmd.NAV_WAYPOINT,
            Cmd.DO_CHANGE_SPEED,
            Cmd.NAV_LOITER_TIME,
            Cmd.DO_SET_SERVO,
            Cmd.DO_JUMP,
            Cmd.NAV_RETURN_TO_LAUNCH,
        ]
    ),
    frame=st.sampled_from([Frame.GLOBAL, Frame.GLOBAL_RELATIVE_ALT, Frame.MISSION]),
    param1=params,
    param2=params,
    param3=params,
    param4=params,
    lat_deg=st.floats(-90, 90),
    lon_deg=st.floats(-180, 180),
    alt_m=finite,
    autocontinue=st.booleans(),
)


@settings(max_examples=150, deadline=None)
@given(
    home_lat=st.floats(-90, 90), home_lon=st.floats(-180, 180), body=st.lists(items, max_size=12)
)
def test_any_mission_round_trips_exactly(
    home_lat: float, home_lon: float, body: list[MissionItem]
) -> None:
    m = Mission(home=Home(lat_deg=home_lat, lon_deg=home_lon, alt_m=12.5), items=tuple(body))
    assert_same_mission(parse_wpl(format_wpl(m)), m)


def test_fence_and_rally_go_to_companion_files_and_come_back(tmp_path: Path) -> None:
    georef = Georef(origin_lat_deg=-35.363261, origin_lon_deg=149.165230, cell_size_m=4.0)
    grid = Grid.from_ascii(
        """
......
.##...
....#.
""",
        georef=georef,
    )
    m = fire_response_mission(
        grid, plan(grid, (0, 0), (5, 2)), fire=(5, 2), fence="polygon", rally=True
    ).mission
    written = write_mission(tmp_path / "fire.waypoints", m)
    assert [p.name for p in written] == [
        "fire.waypoints",
        "fire.fence.waypoints",
        "fire.rally.waypoints",
    ]
    assert_same_mission(read_mission(tmp_path / "fire.waypoints"), m)
    alone = read_mission(tmp_path / "fire.waypoints", companions=False)
    assert alone.fence.empty
    assert alone.rally == ()
    write_mission(tmp_path / "fire.waypoints", alone)  # no fence now: no stale fence file
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fire.waypoints"]
    assert read_mission(tmp_path / "fire.waypoints") == alone


@pytest.fixture
def mavwp(monkeypatch: pytest.MonkeyPatch):  # type: ignore[no-untyped-def]
    monkeypatch.setenv("MAVLINK20", "1")
    from pymavlink import mavutil, mavwp

    mavutil.set_dialect("ardupilotmega")
    return mavwp


def test_files_fireline_writes_load_in_pymavlinks_mavwp(mavwp, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    georef = Georef(origin_lat_deg=-35.363261, origin_lon_deg=149.165230, cell_size_m=4.0)
    grid = Grid.from_ascii(
        """
........
.###....
......#.
""",
        georef=georef,
    )
    m = fire_response_mission(
        grid, plan(grid, (0, 0), (7, 2)), fire=(7, 2), fence="polygon", rally=True
    ).mission
    write_mission(tmp_path / "fire.waypoints", m)

    loader = mavwp.MAVWPLoader()
    assert loader.load(str(tmp_path / "fire.waypoints")) == len(m.items) + 1
    home = loader.wp(0)
    assert (home.x, home.y, home.z) == (m.home.lat_deg, m.home.lon_deg, m.home.alt_m)
    for seq, item in enumerate(m.items, start=1):
        wp = loader.wp(seq)
        assert (wp.seq, wp.command, wp.frame, wp.autocontinue) == (
            seq,
            item.command,
            item.frame,
            item.autocontinue,
        )
        assert [wp.param1, wp.param2, wp.param3, wp.param4, wp.x, wp.y, wp.z] == [
            item.param1,
            item.param2,
            item.param3,
            item.param4,
            item.lat_deg,
            item.lon_deg,
            item.alt_m,
        ]

    fence = mavwp.MissionItemProtocol_Fence()
    fence.load(str(tmp_path / "fire.fence.waypoints"))
    vertices = [v for p in m.fence.polygons for v in p.vertices]
    assert [(fence.item(i).x, fence.item(i).y) for i in range(fence.count())] == vertices
    assert {fence.item(i).mission_type for i in range(fence.count())} == {MissionType.FENCE}
    rally = mavwp.MissionItemProtocol_Rally()
    rally.load(str(tmp_path / "fire.rally.waypoints"))
    assert [(rally.item(0).x, rally.item(0).y)] == [(p.lat_deg, p.lon_deg) for p in m.rally]


HEADER = "QGC WPL 110\n"
HOME = "0\t1\t0\t16\t0\t0\t0\t0\t-35.3632621\t149.1652374\t584.0\t1\n"
WP = "1\t0\t3\t16\t0\t0\t0\t0\t-35.36288\t149.16522\t0\t1\n"


@pytest.mark.parametrize(
    ("text", "line", "reason"),
    [
        (HEADER + HOME + WP.replace("\t16\t", "\t4242\t"), 3, "unknown command 4242"),
        (
            HEADER + HOME + WP.replace("\t1\n", "\t1\t7\n"),
            3,
            "expected 12 tab-separated fields, got 13",
        ),
        (HEADER + HOME + "1\t0\t3\t16\t0\t0\t0\n" + WP.replace("1\t", "2\t", 1), 3, "got 7"),
        (HEADER + HOME + WP.replace("-35.36288", "95.5"), 3, "latitude 95.5 is out of range"),
        (HEADER + HOME + WP.replace("149.16522", "-181"), 3, "longitude -181 is out of range"),
        (HEADER + HOME + WP[:25], 3, "truncated line"),
        (HEADER + HOME + WP.replace("\t3\t", "\t99\t", 1), 3, "unknown frame 99"),
        (HEADER + HOME + WP.replace("-35.36288", "north"), 3, "'north' is not a number"),
        (
            HEADER + HOME + WP.replace("\t0\t0\t0\t0\t", "\t0\tinf\t0\t0\t", 1),
            3,
            "param2 is infinite",
        ),
        (HEADER + HOME + WP.replace("1\t", "5\t", 1), 3, "seq 5 where 1 was expected"),
        (HEADER + HOME + WP.replace("\t16\t", "\t5100\t"), 3, "belongs in a fence or rally file"),
        (HEADER + HOME.replace("\t16\t", "\t178\t") + WP, 2, "item 0 is home"),
        ("QGC WPL 100\n" + HOME, 1, "expected 'QGC WPL 110'"),
    ],
)
def test_bad_files_are_refused_with_line_and_reason(
    text: str, line: int, reason: str, tmp_path: Path
) -> None:
    path = tmp_path / "bad.waypoints"
    path.write_text(text)
    with pytest.raises(MissionFileError) as err:
        read_mission(path)
    assert err.value.line == line
    assert reason in err.value.reason
    assert str(path) in str(err.value)


def test_mission_planners_command_0_home_and_a_byte_order_mark_are_read(tmp_path: Path) -> None:
    path = tmp_path / "mp.waypoints"
    path.write_bytes(("\ufeff" + HEADER + HOME.replace("\t16\t", "\t0\t") + WP).encode())
    mission = read_mission(path)
    assert mission.home == Home(lat_deg=-35.3632621, lon_deg=149.1652374, alt_m=584.0)
    assert len(mission.items) == 1


def test_a_failed_write_leaves_the_old_file_whole(tmp_path: Path) -> None:
    path = tmp_path / "keep.waypoints"
    good = Mission(home=Home(lat_deg=1.0, lon_deg=2.0))
    write_mission(path, good)
    before = path.read_bytes()
    homeless = Mission(home=None, items=(MissionItem(command=Cmd.NAV_RETURN_TO_LAUNCH),))
    with pytest.raises(MissionFileError, match="home"):
        write_mission(path, homeless)
    assert path.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["keep.waypoints"]
    with pytest.raises(MissionFileError, match="unknown suffix"):
        write_mission(tmp_path / "m.kml", good)
    with pytest.raises(MissionFileError, match="no such file"):
        read_mission(tmp_path / "missing.waypoints")


def test_an_empty_mission_and_a_fence_alone_round_trip(tmp_path: Path) -> None:
    empty = Mission(home=None)
    assert parse_wpl(format_wpl(empty)) == empty
    fence = Mission(
        home=None,
        fence=Fence(
            polygons=(FencePolygon(vertices=((1.0, 2.0), (1.0, 2.5), (1.5, 2.5)), inclusion=True),)
        ),
    )
    written = write_mission(tmp_path / "f.waypoints", fence)
    assert [p.name for p in written] == ["f.fence.waypoints"]
    assert read_mission(written[0]) == fence
    rally = Mission(home=None, rally=(RallyPoint(lat_deg=1.0, lon_deg=2.0),))
    assert parse_wpl(format_wpl(rally, MissionType.RALLY)) == rally
