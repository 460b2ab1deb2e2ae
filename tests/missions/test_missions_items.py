"""Mission items: the catalogue against pymavlink's, degE7 encoding, real MISSION_ITEM_INT bytes."""

from __future__ import annotations

import dataclasses
import math
import os
import subprocess
import sys

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from missions import (
    RAW_XY,
    Cmd,
    Frame,
    ItemInt,
    MissionItem,
    MissionItemError,
    MissionType,
    from_item_int,
    quantize_deg,
    to_item_int,
)


@pytest.fixture
def mavlink2(monkeypatch: pytest.MonkeyPatch):  # type: ignore[no-untyped-def]
    """pymavlink's ardupilotmega dialect, MAVLink 2 (test-only: missions never imports it)."""
    monkeypatch.setenv("MAVLINK20", "1")
    from pymavlink import mavutil

    mavutil.set_dialect("ardupilotmega")
    return mavutil.mavlink


@pytest.mark.parametrize(
    ("enum", "prefix", "name"),
    [
        (Cmd, "MAV_CMD_", "MAV_CMD"),
        (Frame, "MAV_FRAME_", "MAV_FRAME"),
        (MissionType, "MAV_MISSION_TYPE_", "MAV_MISSION_TYPE"),
    ],
)
def test_every_number_is_mavlinks(mavlink2, enum, prefix, name) -> None:  # type: ignore[no-untyped-def]
    table = mavlink2.enums[name]
    for member in enum:
        assert member.value in table, member
        assert table[member.value].name == prefix + member.name


def test_item_int_has_exactly_the_message_fields(mavlink2) -> None:  # type: ignore[no-untyped-def]
    ours = {f.name for f in dataclasses.fields(ItemInt)}
    theirs = set(mavlink2.MAVLink_mission_item_int_message.fieldnames)
    assert ours | {"target_system", "target_component"} == theirs


def test_an_encoded_item_survives_real_mavlink_bytes(mavlink2) -> None:  # type: ignore[no-untyped-def]
    item = MissionItem(
        command=Cmd.NAV_LOITER_TIME,
        param1=30.0,
        lat_deg=-35.3632621,
        lon_deg=149.1652374,
        alt_m=0.0,
    )
    wire = to_item_int(item, 7)
    mav = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
    msg = mavlink2.MAVLink_mission_item_int_message(
        1, 1, **{f.name: getattr(wire, f.name) for f in dataclasses.fields(ItemInt)}
    )
    data = msg.pack(mav)
    back = mav.parse_char(data)
    got = ItemInt(**{f.name: getattr(back, f.name) for f in dataclasses.fields(ItemInt)})
    assert got == wire
    assert from_item_int(got) == item


def test_negative_coordinates_are_rounded_not_truncated() -> None:
    it = to_item_int(
        MissionItem(command=Cmd.NAV_WAYPOINT, lat_deg=-35.36326219, lon_deg=-0.00000009), 1
    )
    assert (it.x, it.y) == (-353632622, -1)


def test_float_frames_go_out_as_int_frames_and_come_back() -> None:
    for frame, wire in [
        (Frame.GLOBAL, 5),
        (Frame.GLOBAL_RELATIVE_ALT, 6),
        (Frame.GLOBAL_TERRAIN_ALT, 11),
        (Frame.MISSION, 2),
    ]:
        item = MissionItem(command=Cmd.NAV_WAYPOINT, frame=frame, lat_deg=1.0, lon_deg=2.0)
        encoded = to_item_int(item, 0)
        assert encoded.frame == wire
        assert from_item_int(encoded).frame == frame


def test_raw_xy_commands_keep_their_integers() -> None:
    item = MissionItem(
        command=Cmd.DO_DIGICAM_CONTROL, frame=Frame.MISSION, lat_deg=1.0, lon_deg=300.0
    )
    it = to_item_int(item, 2)
    assert (it.x, it.y) == (1, 300)
    assert from_item_int(it) == item
    with pytest.raises(MissionItemError, match="32-bit integer"):
        to_item_int(dataclasses.replace(item, lat_deg=1.5), 2)


@pytest.mark.parametrize(
    ("changes", "reason"),
    [
        ({"lat_deg": 90.5}, "latitude"),
        ({"lon_deg": -180.01}, "longitude"),
        ({"lat_deg": math.nan}, "latitude"),
        ({"param1": math.inf}, "param1 is infinite"),
    ],
)
def test_bad_values_are_refused_with_the_item_number(changes: dict, reason: str) -> None:  # type: ignore[type-arg]
    item = dataclasses.replace(MissionItem(command=Cmd.NAV_WAYPOINT), **changes)
    with pytest.raises(MissionItemError, match=reason) as err:
        to_item_int(item, 4)
    assert err.value.seq == 4


def test_unknown_mission_type_on_the_wire_is_refused() -> None:
    wire = dataclasses.replace(
        to_item_int(MissionItem(command=Cmd.NAV_WAYPOINT), 0), mission_type=9
    )
    with pytest.raises(MissionItemError, match="mission_type 9"):
        from_item_int(wire)


positional = st.sampled_from([c for c in Cmd if c not in RAW_XY])


@settings(max_examples=300, deadline=None)
@given(
    command=positional,
    x=st.integers(-900_000_000, 900_000_000),
    y=st.integers(-1_800_000_000, 1_800_000_000),
    z=st.floats(-1000, 10000),
    p=st.floats(-1e6, 1e6, width=32),
    mission_type=st.sampled_from(list(MissionType)),
)
def test_wire_items_decode_and_encode_back_exactly(command, x, y, z, p, mission_type) -> None:  # type: ignore[no-untyped-def]
    wire = ItemInt(
        seq=3,
        frame=6,
        command=int(command),
        current=0,
        autocontinue=1,
        param1=p,
        param2=0.0,
        param3=-1.0,
        param4=math.nan,
        x=x,
        y=y,
        z=z,
        mission_type=int(mission_type),
    )
    back = to_item_int(from_item_int(wire), 3)
    assert dataclasses.replace(back, param4=0.0) == dataclasses.replace(wire, param4=0.0)
    assert math.isnan(back.param4)


@settings(max_examples=200, deadline=None)
@given(lat=st.floats(-90, 90), lon=st.floats(-180, 180))
def test_quantized_items_come_back_from_the_wire_unchanged(lat: float, lon: float) -> None:
    item = MissionItem(
        command=Cmd.NAV_WAYPOINT, lat_deg=quantize_deg(lat), lon_deg=quantize_deg(lon)
    )
    assert from_item_int(to_item_int(item, 1)) == item


def test_the_package_never_imports_pymavlink() -> None:
    code = "import sys, missions; sys.exit('pymavlink' in sys.modules)"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    assert subprocess.run([sys.executable, "-c", code], env=env, check=False).returncode == 0
