"""The rover's kinematics, modes and mission execution, on the vehicle model itself."""

from __future__ import annotations

import itertools
import math

import pytest

from missions import Cmd, ItemInt, MissionItem, grid_m_to_latlon, to_item_int
from planners import Georef, Grid
from sitl_bridge import (
    ACKERMANN,
    SKID_STEER,
    Mode,
    Obstacles,
    Rover,
    RoverConfigError,
    RoverProfile,
)
from sitl_bridge._rover import Reached, Text

DT = 0.05
GEO = Georef(origin_lat_deg=-35.0, origin_lon_deg=149.0, cell_size_m=5.0)


def armed_rover(profile: RoverProfile = SKID_STEER, **kw: object) -> Rover:
    r = Rover(georef=GEO, profile=profile, arming_delay_s=0.0, **kw)  # type: ignore[arg-type]
    r.step(now_s=0.0)
    assert r.arm(now_s=0.0) == (True, "")
    r.events()
    return r


Trace = list[tuple[float, float, float, float]]


def run(r: Rover, seconds: float, trace: Trace | None = None) -> list[object]:
    events: list[object] = []
    assert r.last_s is not None
    start = r.last_s
    for i in range(1, round(seconds / DT) + 1):
        events += r.step(now_s=start + i * DT)
        if trace is not None:
            trace.append((r.speed_m_s, r.heading_deg, r.x_m, r.y_m))
    return events


def goto(r: Rover, x: float, y: float) -> None:
    if r.mode != Mode.GUIDED:
        assert r.set_mode(Mode.GUIDED)
    r.set_guided_target(*grid_m_to_latlon(GEO, x, y))


def wp(seq: int, x: float, y: float, *, radius_m: float = 0.0, hold_s: float = 0.0) -> ItemInt:
    lat, lon = grid_m_to_latlon(GEO, x, y)
    item = MissionItem(
        command=Cmd.NAV_WAYPOINT, lat_deg=lat, lon_deg=lon, param1=hold_s, param2=radius_m
    )
    return to_item_int(item, seq)


def do(seq: int, command: int, *params: float) -> ItemInt:
    p = [*params, 0.0, 0.0, 0.0, 0.0]
    item = MissionItem(command=command, frame=2, param1=p[0], param2=p[1])
    return to_item_int(item, seq)


def test_speed_and_acceleration_stay_within_the_profile() -> None:
    r = armed_rover()
    goto(r, 0.0, 60.0)
    trace: Trace = []
    run(r, 40.0, trace)
    speeds = [t[0] for t in trace]
    assert max(speeds) == pytest.approx(SKID_STEER.cruise_speed_m_s, abs=1e-9)
    accel = [abs(b - a) / DT for a, b in itertools.pairwise(speeds)]
    assert max(accel) <= SKID_STEER.accel_m_s2 + 1e-9
    # 60 m at 2 m/s with 1 m/s^2 up and down: about 32 s, and it stops at the target.
    assert r.y_m == pytest.approx(60.0, abs=0.6)
    assert r.speed_m_s < 0.2


def test_change_speed_is_capped_at_the_maximum() -> None:
    r = armed_rover()
    r.set_speed(10.0)
    goto(r, 0.0, 200.0)
    trace: Trace = []
    run(r, 20.0, trace)
    assert max(t[0] for t in trace) == pytest.approx(SKID_STEER.max_speed_m_s)
    r.set_speed(-1.0)  # "no change"
    assert r.speed_override_m_s == SKID_STEER.max_speed_m_s


def test_skid_steer_turns_on_the_spot_within_its_turn_rate() -> None:
    r = armed_rover()
    goto(r, 0.0, -30.0)  # straight behind
    trace: Trace = []
    run(r, 1.5, trace)
    rates = [abs(((b[1] - a[1] + 180) % 360) - 180) / DT for a, b in itertools.pairwise(trace)]
    assert max(rates) <= SKID_STEER.max_turn_rate_deg_s + 1e-6
    # Still pivoting: it has not moved while facing away from the target.
    assert math.hypot(r.x_m, r.y_m) < 0.05
    run(r, 30.0)
    assert r.y_m == pytest.approx(-30.0, abs=0.6)


def test_ackermann_turns_with_a_radius() -> None:
    r = armed_rover(ACKERMANN)
    goto(r, 0.0, -30.0)
    trace: Trace = []
    run(r, 60.0, trace)
    for a, b in itertools.pairwise(trace):
        rate = abs(((b[1] - a[1] + 180) % 360) - 180) / DT
        limit = min(ACKERMANN.max_turn_rate_deg_s, math.degrees(a[0] / ACKERMANN.min_turn_radius_m))
        assert rate <= limit + 1e-6
    # Turning round took it sideways: no spot turns.
    assert max(abs(t[2]) for t in trace) > ACKERMANN.min_turn_radius_m
    assert math.hypot(r.x_m, r.y_m + 30.0) < 1.0


def test_waypoint_counts_as_reached_inside_its_acceptance_radius() -> None:
    r = armed_rover()
    r.load_mission([wp(0, 0, 0), wp(1, 0, 40, radius_m=6.0), wp(2, 0, 80)])
    assert r.set_mode(Mode.AUTO)
    reached_at = None
    for _ in range(2000):
        evs = run(r, DT)
        if any(isinstance(e, Reached) and e.seq == 1 for e in evs):
            reached_at = r.y_m
            break
    assert reached_at is not None
    assert 40.0 - 6.0 <= reached_at <= 40.0 - 6.0 + 0.25
    assert r.current_seq == 2


def test_hold_stops_and_stays() -> None:
    r = armed_rover()
    goto(r, 0.0, 100.0)
    run(r, 5.0)
    assert r.speed_m_s > 1.0
    assert r.set_mode(Mode.HOLD)
    run(r, 3.0)
    y = r.y_m
    assert r.speed_m_s == 0.0
    run(r, 5.0)
    assert r.y_m == y


def test_rtl_drives_home_and_says_so() -> None:
    r = armed_rover()
    run(r, 0.1)  # home is set when the estimate is ready
    assert r.home is not None
    goto(r, 20.0, 20.0)
    run(r, 30.0)
    assert math.hypot(r.x_m - 20, r.y_m - 20) < 0.6
    assert r.set_mode(Mode.RTL)
    events = run(r, 40.0)
    assert math.hypot(r.x_m, r.y_m) < 0.6
    assert Text(severity=6, text="Reached destination") in events


def test_disarmed_rover_does_not_move() -> None:
    r = Rover(georef=GEO, arming_delay_s=0.0)
    r.step(now_s=0.0)
    goto(r, 0.0, 50.0)
    run(r, 5.0)
    assert (r.x_m, r.y_m, r.speed_m_s) == (0.0, 0.0, 0.0)


def grid_with_wall() -> Grid:
    # 10 x 10 cells of 5 m; a wall across row 6 (y = 30..35 m).
    rows = ["." * 10] * 10
    rows[10 - 1 - 6] = "#" * 10
    return Grid.from_ascii("\n".join(rows), georef=GEO)


def test_stops_before_an_obstacle_cell_and_says_so() -> None:
    obstacles = Obstacles(grid_with_wall())
    r = armed_rover(obstacles=obstacles, x_m=12.5, y_m=2.5)
    goto(r, 12.5, 47.5)
    events: list[object] = []
    for _ in range(round(60 / DT)):
        events += run(r, DT)
        assert not obstacles.blocked(obstacles.cell_of(r.x_m, r.y_m))
    assert r.blocked
    assert r.speed_m_s == 0.0
    assert 28.0 < r.y_m < 30.0
    texts = [e.text for e in events if isinstance(e, Text)]
    assert texts.count("Obstacle ahead at cell 2,6: stopped") == 1


def test_an_obstacle_added_by_the_world_stops_the_rover() -> None:
    grid = Grid.from_ascii("\n".join(["." * 10] * 10), georef=GEO)
    obstacles = Obstacles(grid)
    r = armed_rover(obstacles=obstacles, x_m=2.5, y_m=2.5)
    r.load_mission([wp(0, 2.5, 2.5), wp(1, 2.5, 47.5)])
    assert r.set_mode(Mode.AUTO)
    run(r, 5.0)
    obstacles.add([(0, 5)])
    run(r, 40.0)
    assert r.blocked
    assert r.y_m < 25.0
    assert not r.mission_complete


def test_leaving_the_map_counts_as_an_obstacle() -> None:
    obstacles = Obstacles(Grid.from_ascii("\n".join(["." * 4] * 4), georef=GEO))
    r = armed_rover(obstacles=obstacles, x_m=2.5, y_m=2.5)
    goto(r, -30.0, 2.5)
    run(r, 20.0)
    assert r.blocked
    assert 0.0 <= r.x_m < 2.5


def test_do_commands_run_while_driving_to_the_waypoint_before_them() -> None:
    # ArduPilot's order: the DO items after waypoint 1 start as soon as waypoint 1 does.
    r = armed_rover()
    r.load_mission([wp(0, 0, 0), wp(1, 0, 30), do(2, Cmd.DO_SET_RELAY, 0, 1), wp(3, 0, 60)])
    assert r.set_mode(Mode.AUTO)
    run(r, 1.0)
    assert r.pump_on
    assert r.y_m < 5.0


def test_pump_servo_and_relay() -> None:
    r = armed_rover()
    r.set_servo(9, 1900)
    assert r.pump_on
    r.set_servo(9, 1100)
    assert not r.pump_on
    r.set_servo(3, 1900)  # another output: not the pump
    assert not r.pump_on
    r.set_relay(0, True)
    assert r.pump_on
    assert [e.text for e in r.events() if isinstance(e, Text)] == ["Pump on", "Pump off", "Pump on"]


def test_do_jump_repeats_a_leg() -> None:
    r = armed_rover()
    r.load_mission([wp(0, 0, 0), wp(1, 0, 10), wp(2, 0, 0), do(3, Cmd.DO_JUMP, 1, 2)])
    assert r.set_mode(Mode.AUTO)
    events = run(r, 120.0)
    reached = [e.seq for e in events if isinstance(e, Reached)]
    assert reached == [1, 2, 1, 2, 1, 2]
    assert r.mission_complete


def test_loiter_time_waits_at_the_waypoint() -> None:
    r = armed_rover()
    r.load_mission([wp(0, 0, 0), wp(1, 0, 10, hold_s=5.0), wp(2, 0, 20)])
    assert r.set_mode(Mode.AUTO)
    t_reached: dict[int, float] = {}
    for i in range(round(60 / DT)):
        for e in run(r, DT):
            if isinstance(e, Reached):
                t_reached[e.seq] = i * DT
    # The item counts as reached when its delay is over; waypoint 2 follows.
    assert set(t_reached) == {1, 2}
    assert t_reached[2] - t_reached[1] > 5.0


def test_auto_needs_a_mission() -> None:
    r = armed_rover()
    assert not r.set_mode(Mode.AUTO)
    assert r.mode == Mode.HOLD
    assert not r.set_mode(99)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"max_speed_m_s": 0.0},
        {"accel_m_s2": -1.0},
        {"max_turn_rate_deg_s": float("nan")},
        {"steering": "ackermann", "min_turn_radius_m": 0.0},
    ],
)
def test_a_profile_that_cannot_drive_is_refused(kwargs: dict[str, object]) -> None:
    with pytest.raises(RoverConfigError):
        RoverProfile(**kwargs)  # type: ignore[arg-type]
