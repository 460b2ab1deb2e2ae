"""The fire-response mission: its items in order, the profile's values, ArduPilot vs PX4."""

from __future__ import annotations

import dataclasses
import math

import pytest

from missions import (
    Cmd,
    Frame,
    MissionBuildError,
    MissionType,
    ProfileError,
    RelayPump,
    ServoPump,
    VehicleProfile,
    cell_to_latlon,
    fire_response_mission,
    from_item_int,
    mission_from_wire,
    to_item_int,
    wire_items,
)
from planners import Georef, Grid, Moves, plan

GEOREF = Georef(
    origin_lat_deg=-35.363261,
    origin_lon_deg=149.165230,
    origin_alt_m=584.0,
    cell_size_m=5.0,
    rotation_deg=10.0,
)
GRID = Grid.from_ascii(
    """
........
.####...
......#.
..#.....
""",
    georef=GEOREF,
)


def names(items) -> list[str]:  # type: ignore[no-untyped-def]
    return [Cmd(i.command).name for i in items]


def test_the_mission_is_speed_waypoints_pump_loiter_pump_return_rtl() -> None:
    path = plan(GRID, (0, 0), (7, 3))
    built = fire_response_mission(GRID, path, fire=(7, 3))
    cells = built.simplified.cells
    n = len(cells)
    assert names(built.mission.items) == (
        ["DO_CHANGE_SPEED"]
        + ["NAV_WAYPOINT"] * n
        + ["NAV_LOITER_TIME", "DO_SET_RELAY", "NAV_WAYPOINT", "DO_SET_RELAY"]
        + ["NAV_WAYPOINT"] * (n - 2)
        + ["NAV_RETURN_TO_LAUNCH"]
    )
    items = built.mission.items
    for item, c in zip(items[1 : n + 1], cells, strict=True):
        lat, lon = cell_to_latlon(GEOREF, c)
        assert item.frame == Frame.GLOBAL_RELATIVE_ALT
        assert item.alt_m == 0.0
        assert (item.lat_deg, item.lon_deg) == pytest.approx((lat, lon), abs=1e-7)
    back = [(i.lat_deg, i.lon_deg) for i in items if i.command == Cmd.NAV_WAYPOINT][n:]
    assert back == [(i.lat_deg, i.lon_deg) for i in items[1:n]][::-1]
    home = built.mission.home
    assert home is not None
    assert (home.lat_deg, home.lon_deg) == (items[1].lat_deg, items[1].lon_deg)
    assert home.alt_m == 584.0


def test_the_profile_sets_speed_acceptance_pump_and_time() -> None:
    path = plan(GRID, (0, 0), (7, 3))
    profile = VehicleProfile(
        speed_m_s=1.5,
        extinguish_time_s=90,
        pump=ServoPump(servo=10, on_pwm_us=2000, off_pwm_us=1000),
    )
    items = fire_response_mission(GRID, path, fire=(7, 3), profile=profile).mission.items
    speed = items[0]
    assert (speed.param1, speed.param2, speed.param3) == (1.0, 1.5, -1.0)
    wps = [i for i in items if i.command == Cmd.NAV_WAYPOINT]
    assert {w.param2 for w in wps} == {2.5}  # half of a 5 m cell
    servo = [i for i in items if i.command == Cmd.DO_SET_SERVO]
    assert [(s.param1, s.param2) for s in servo] == [(10.0, 2000.0), (10.0, 1000.0)]
    loiter = next(i for i in items if i.command == Cmd.NAV_LOITER_TIME)
    assert loiter.param1 == 90.0
    assert (loiter.lat_deg, loiter.lon_deg) == pytest.approx(
        cell_to_latlon(GEOREF, (7, 3)), abs=1e-7
    )
    relay = fire_response_mission(
        GRID,
        path,
        fire=(7, 3),
        profile=VehicleProfile(pump=RelayPump(relay=3), acceptance_radius_m=1.0),
    )
    pump = [i for i in relay.mission.items if i.command == Cmd.DO_SET_RELAY]
    assert [(p.param1, p.param2) for p in pump] == [(3.0, 1.0), (3.0, 0.0)]
    assert {i.param2 for i in relay.mission.items if i.command == Cmd.NAV_WAYPOINT} == {1.0}


def test_without_the_return_path_it_is_the_literal_sequence() -> None:
    path = plan(GRID, (0, 0), (7, 3))
    built = fire_response_mission(
        GRID, path, fire=(7, 3), profile=VehicleProfile(return_along_path=False)
    )
    tail = names(built.mission.items)[-4:]
    assert tail == ["NAV_LOITER_TIME", "DO_SET_RELAY", "NAV_RETURN_TO_LAUNCH", "DO_SET_RELAY"]


def test_ardupilot_gets_home_at_seq_0_and_px4_does_not() -> None:
    path = plan(GRID, (0, 0), (7, 3))
    mission = fire_response_mission(GRID, path, fire=(7, 3)).mission
    ap = wire_items(mission, MissionType.MISSION, autopilot="ardupilot")
    px4 = wire_items(mission, MissionType.MISSION, autopilot="px4")
    assert len(ap) == len(px4) + 1
    assert ap[0].command == Cmd.NAV_WAYPOINT
    assert ap[0].frame == Frame.GLOBAL
    assert ap[1:] == px4 == list(mission.items)
    assert mission_from_wire(ap, autopilot="ardupilot") == mission
    assert mission_from_wire(px4, autopilot="px4", home=mission.home) == mission
    built = fire_response_mission(GRID, path, fire=(7, 3), profile=VehicleProfile(autopilot="px4"))
    assert built.upload_items() == px4
    assert fire_response_mission(GRID, path, fire=(7, 3)).upload_items() == ap


def test_do_jump_targets_move_down_one_for_px4() -> None:
    from missions import Home, Mission, MissionItem

    jump = MissionItem(command=Cmd.DO_JUMP, frame=Frame.MISSION, param1=1.0, param2=3.0)
    m = Mission(
        home=Home(lat_deg=1.0, lon_deg=2.0),
        items=(MissionItem(command=Cmd.NAV_WAYPOINT, lat_deg=1.0, lon_deg=2.0), jump),
    )
    px4 = wire_items(m, MissionType.MISSION, autopilot="px4")
    assert px4[1].param1 == 0.0
    assert mission_from_wire(px4, autopilot="px4", home=m.home) == m


def test_every_coordinate_reads_back_from_the_wire_unchanged() -> None:
    path = plan(GRID, (0, 0), (7, 3))
    mission = fire_response_mission(GRID, path, fire=(7, 3), fence="polygon", rally=True).mission
    for kind in MissionType:
        sent = wire_items(mission, kind, autopilot="ardupilot")
        assert sent
        assert [from_item_int(to_item_int(i, n)) for n, i in enumerate(sent)] == sent


def test_a_fire_out_of_the_pumps_reach_is_refused() -> None:
    path = plan(GRID, (0, 0), (6, 3))
    with pytest.raises(MissionBuildError, match=r"5\.0 m from the fire"):
        fire_response_mission(GRID, path, fire=(7, 3))
    reach = VehicleProfile(pump_reach_m=5.0)
    assert fire_response_mission(GRID, path, fire=(7, 3), profile=reach).fire == (7, 3)
    with pytest.raises(MissionBuildError, match="outside"):
        fire_response_mission(GRID, path, fire=(70, 3), profile=reach)


def test_the_planners_diagonal_rule_is_passed_through() -> None:
    grid = Grid.from_ascii(
        """
..#
.#.
...
""",
        georef=GEOREF,
    )
    path = plan(grid, (0, 2), (2, 0), corner_cutting=True)
    with pytest.raises(MissionBuildError, match="not legal"):
        fire_response_mission(grid, path, fire=(2, 0))
    built = fire_response_mission(grid, path, fire=(2, 0), moves=Moves(corner_cutting=True))
    assert built.simplified.path_cells == len(path.cells)


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: VehicleProfile(speed_m_s=0.0), "speed_m_s"),
        (lambda: VehicleProfile(speed_m_s=math.nan), "speed_m_s"),
        (lambda: VehicleProfile(extinguish_time_s=2.5), "extinguish_time_s"),
        (lambda: VehicleProfile(extinguish_time_s=0), "extinguish_time_s"),
        (lambda: VehicleProfile(acceptance_radius_m=-1.0), "acceptance_radius_m"),
        (lambda: VehicleProfile(pump_reach_m=-1.0), "pump_reach_m"),
        (lambda: VehicleProfile(autopilot="inav"), "autopilot"),  # type: ignore[arg-type]
        (lambda: RelayPump(relay=16), "relay"),
        (lambda: ServoPump(servo=0), "servo"),
        (lambda: ServoPump(on_pwm_us=3000), "on_pwm_us"),
    ],
)
def test_bad_profiles_name_the_field(make, field: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ProfileError) as err:
        make()
    assert err.value.field == field


def test_fence_and_rally_come_with_the_mission_when_asked() -> None:
    path = plan(GRID, (0, 0), (7, 3))
    built = fire_response_mission(GRID, path, fire=(7, 3), fence="circle", rally=True)
    assert built.mission.fence.polygons[0].inclusion
    assert len(built.mission.fence.circles) == 3  # three obstacle clusters
    (rally,) = built.mission.rally
    home = built.mission.home
    assert home is not None
    assert (rally.lat_deg, rally.lon_deg) == (home.lat_deg, home.lon_deg)
    plain = fire_response_mission(GRID, path, fire=(7, 3))
    assert plain.mission.fence.empty
    assert plain.mission.rally == ()
    assert dataclasses.replace(built.mission, fence=plain.mission.fence, rally=()) == plain.mission
