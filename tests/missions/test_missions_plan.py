"""QGroundControl .plan: the golden file, exact round trips with fence and rally, bad files."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from missions import (
    Cmd,
    Fence,
    FenceCircle,
    FencePolygon,
    Frame,
    Home,
    Mission,
    MissionFileError,
    MissionItem,
    RallyPoint,
    format_plan,
    parse_plan,
    read_mission,
    write_mission,
)
from tests.missions.missions_golden import DATA, assert_same_mission, expected, mission_json


def test_the_golden_plan_reads_as_its_expected_items() -> None:
    mission = read_mission(DATA / "qgc_rover.plan")
    assert mission_json(mission) == expected("qgc_rover")
    assert math.isnan(mission.items[1].param4)  # QGroundControl's null yaw


MISSION = Mission(
    home=Home(lat_deg=-35.3632621, lon_deg=149.1652374, alt_m=584.09),
    items=(
        MissionItem(
            command=Cmd.DO_CHANGE_SPEED, frame=Frame.MISSION, param1=1, param2=2.5, param3=-1
        ),
        MissionItem(
            command=Cmd.NAV_WAYPOINT,
            param2=2.5,
            param4=math.nan,
            lat_deg=-35.36288131234567,
            lon_deg=149.16522189,
            alt_m=0.0,
        ),
        MissionItem(command=Cmd.DO_JUMP, frame=Frame.MISSION, param1=2, param2=3),
        MissionItem(
            command=Cmd.NAV_LOITER_TIME,
            param1=30,
            lat_deg=-35.36,
            lon_deg=149.16,
            autocontinue=False,
        ),
        MissionItem(command=Cmd.NAV_RETURN_TO_LAUNCH, frame=Frame.MISSION),
    ),
    fence=Fence(
        polygons=(
            FencePolygon(
                vertices=((-35.364, 149.164), (-35.364, 149.167), (-35.362, 149.167)),
                inclusion=True,
            ),
        ),
        circles=(FenceCircle(lat_deg=-35.363, lon_deg=149.1655, radius_m=12.5, inclusion=False),),
        return_point=Home(lat_deg=-35.3631, lon_deg=149.1651, alt_m=0.0),
    ),
    rally=(RallyPoint(lat_deg=-35.3631, lon_deg=149.1651, alt_m=0.0),),
)


def test_a_plan_round_trips_exactly_fence_and_rally_included(tmp_path: Path) -> None:
    path = tmp_path / "m.plan"
    write_mission(path, MISSION)
    assert_same_mission(read_mission(path), MISSION)


def test_the_written_plan_is_what_qgroundcontrol_expects() -> None:
    doc = json.loads(format_plan(MISSION, autopilot="px4"))
    assert doc["fileType"] == "Plan"
    assert doc["version"] == 1
    m = doc["mission"]
    assert (m["version"], m["firmwareType"], m["vehicleType"]) == (2, 12, 10)
    assert m["plannedHomePosition"] == [-35.3632621, 149.1652374, 584.09]
    wp = m["items"][1]
    assert wp["type"] == "SimpleItem"
    assert wp["params"][3] is None
    assert (wp["doJumpId"], wp["AltitudeMode"], wp["Altitude"]) == (2, 1, 0.0)
    assert m["items"][2]["params"][0] == 2  # the DO_JUMP names doJumpId 2
    assert doc["geoFence"]["version"] == 2
    assert doc["geoFence"]["circles"][0]["circle"] == {
        "center": [-35.363, 149.1655],
        "radius": 12.5,
    }
    assert doc["rallyPoints"] == {"points": [[-35.3631, 149.1651, 0.0]], "version": 2}


def _plan_with(item: dict) -> str:  # type: ignore[type-arg]
    doc = json.loads(format_plan(MISSION))
    doc["mission"]["items"].insert(2, item)
    return json.dumps(doc, indent=4)


SIMPLE = {
    "type": "SimpleItem",
    "command": 16,
    "frame": 3,
    "doJumpId": 99,
    "autoContinue": True,
    "params": [0, 0, 0, 0, -35.36, 149.16, 0],
}


@pytest.mark.parametrize(
    ("change", "reason"),
    [
        ({"command": 4242}, "unknown command 4242"),
        ({"frame": 77}, "unknown frame 77"),
        ({"params": [0, 0, 0, 0, 95.0, 149.16, 0]}, "latitude 95.0 is out of range"),
        ({"params": [0, 0, 0]}, "params has 3 values"),
        ({"params": [0, 0, "x", 0, 1, 2, 0]}, "expected a number"),
        ({"type": "ComplexItem", "complexItemType": "survey"}, "complex item 'survey'"),
        ({"autoContinue": 1}, "autoContinue"),
    ],
)
def test_bad_items_are_refused_with_the_line_the_item_starts_on(change: dict, reason: str) -> None:  # type: ignore[type-arg]
    text = _plan_with({**SIMPLE, **change})
    with pytest.raises(MissionFileError) as err:
        parse_plan(text, source="bad.plan")
    assert reason in err.value.reason
    assert "mission.items[2]" in err.value.reason
    assert err.value.line is not None
    start = text.splitlines()[err.value.line - 1]
    assert start.strip() == "{"
    following = "\n".join(text.splitlines()[err.value.line - 1 : err.value.line + 12])
    assert '"doJumpId": 99' in following


def test_a_do_jump_to_no_item_is_refused() -> None:
    text = _plan_with({**SIMPLE, "command": 177, "frame": 2, "params": [77, 1, 0, 0, 0, 0, 0]})
    with pytest.raises(MissionFileError, match="doJumpId 77: no such item"):
        parse_plan(text)


@pytest.mark.parametrize(
    ("text", "line", "reason"),
    [
        ('{\n  "fileType": "Plan",\n  "mission": {\n    "items": [,]\n  }\n}', 4, "not JSON"),
        ('{"fileType": "Mission"}', 1, "not 'Plan'"),
        ('{"fileType": "Plan", "mission": {"plannedHomePosition": [91, 0, 0]}}', 1, "latitude"),
        (
            '{"fileType": "Plan", "geoFence": {"polygons": [{"inclusion": true, '
            '"polygon": [[1, 2], [1, 3]]}]}}',
            1,
            "at least 3 vertices",
        ),
        (
            '{"fileType": "Plan", "geoFence": {"circles": [{"inclusion": true, '
            '"circle": {"center": [1, 2], "radius": 0}}]}}',
            1,
            "radius",
        ),
        ('{"fileType": "Plan", "rallyPoints": {"points": [[1, 2]]}}', 1, "expected 3 numbers"),
        (
            '{"fileType": "Plan", "mission": {"items": [{"type": "SimpleItem", "command": 16, '
            '"frame": 3, "params": [NaN, 0, 0, 0, 1, 2, 0]}]}}',
            None,
            "NaN",
        ),
    ],
)
def test_bad_plans_are_refused(text: str, line: int | None, reason: str) -> None:
    with pytest.raises(MissionFileError) as err:
        parse_plan(text)
    assert reason in str(err.value)
    assert err.value.line == line


def test_convert_between_formats_keeps_every_item(tmp_path: Path) -> None:
    write_mission(tmp_path / "a.waypoints", MISSION)
    wpl = read_mission(tmp_path / "a.waypoints")
    write_mission(tmp_path / "b.plan", wpl)
    assert_same_mission(read_mission(tmp_path / "b.plan"), MISSION)
