"""The missions package's fire response, driven by the rover model: the pump runs for the wait.

The rover runs DO items the way ArduPilot's AP_Mission does (those after a NAV item start with
it), so this checks the mission's item order against the vehicle's semantics, not against a
list written in the test.
"""

from __future__ import annotations

import pytest

from missions import Cmd, RelayPump, ServoPump, VehicleProfile, fire_response_mission, to_item_int
from planners import Georef, Grid, plan
from sitl_bridge import Mode, Rover

DT = 0.2
GEO = Georef(origin_lat_deg=-35.0, origin_lon_deg=149.0, cell_size_m=5.0)
GRID = Grid.from_ascii(
    """
..........
..........
....###...
..........
""",
    georef=GEO,
)


@pytest.mark.parametrize(
    "pump", [RelayPump(relay=0), ServoPump(servo=9, on_pwm_us=1900, off_pwm_us=1100)]
)
@pytest.mark.parametrize("return_along_path", [True, False])
def test_the_pump_runs_during_the_wait_and_only_then(
    pump: RelayPump | ServoPump, return_along_path: bool
) -> None:
    path = plan(GRID, (0, 0), (8, 3))
    profile = VehicleProfile(
        speed_m_s=4.0,
        extinguish_time_s=5,
        pump=pump,
        return_along_path=return_along_path,
    )
    items = fire_response_mission(GRID, path, fire=(8, 3), profile=profile).upload_items()
    wait_seq = next(k for k, i in enumerate(items) if i.command == Cmd.NAV_LOITER_TIME)
    r = Rover(georef=GEO, arming_delay_s=0.0, x_m=2.5, y_m=2.5)
    r.step(now_s=0.0)
    r.load_mission([to_item_int(item, seq) for seq, item in enumerate(items)])
    assert r.arm(now_s=0.0) == (True, "")
    assert r.set_mode(Mode.AUTO)
    at_fire = at_fire_pumped = elsewhere_pumped = 0
    for step in range(1, round(60.0 / DT) + 1):
        r.step(now_s=step * DT)
        if r.current_seq == wait_seq:
            at_fire += 1
            at_fire_pumped += r.pump_on
        else:
            elsewhere_pumped += r.pump_on
    assert r.current_seq > wait_seq  # it went on past the fire
    assert at_fire * DT >= 5.0  # the 5 s wait happened (after the drive in)
    assert at_fire_pumped >= at_fire - 1  # the pump ran for all of it (a step of slack)
    assert elsewhere_pumped <= 1  # and not on the way out or back
    assert not r.pump_on
