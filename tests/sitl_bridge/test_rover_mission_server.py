"""The mission-protocol state machine alone: an injected clock, no sockets."""

from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mav

from missions import ItemInt, MissionItem, MissionType, to_item_int
from sitl_bridge import MissionResult, MissionServer
from sitl_bridge._mission_server import (
    AckIn,
    AckOut,
    ClearAllIn,
    CountIn,
    CountOut,
    ItemIn,
    ItemOut,
    Peer,
    RequestIn,
    RequestListIn,
    RequestOut,
    State,
    Stored,
)

GCS = Peer(link=0, sysid=255, compid=190)
OTHER = Peer(link=1, sysid=250, compid=190)


def wp(seq: int, mission_type: MissionType = MissionType.MISSION) -> ItemInt:
    command = {0: 16, 1: 5001, 2: 5100}[int(mission_type)]
    item = MissionItem(
        command=command, lat_deg=-35.0 + seq * 1e-4, lon_deg=149.0, mission_type=mission_type
    )
    return to_item_int(item, seq)


def upload(server: MissionServer, items: list[ItemInt], now: float = 0.0) -> list[object]:
    mt = items[0].mission_type if items else 0
    out: list[object] = list(
        server.on_message(CountIn(src=GCS, count=len(items), mission_type=mt), now_s=now)
    )
    for it in items:
        out += server.on_message(ItemIn(src=GCS, item=it), now_s=now)
    return out


def test_results_are_mavlinks_numbers() -> None:
    for result in MissionResult:
        assert getattr(mav, f"MAV_MISSION_{result.name}") == result.value


def test_rerequest_every_second_and_cancel_after_eight() -> None:
    s = MissionServer()
    assert s.on_message(CountIn(src=GCS, count=3, mission_type=0), now_s=100.0) == [
        RequestOut(dst=GCS, seq=0, mission_type=0, use_int=False)
    ]
    assert s.on_timeout(now_s=101.0) == []  # not more than 1 s yet
    assert s.on_timeout(now_s=101.01) == [RequestOut(dst=GCS, seq=0, mission_type=0, use_int=False)]
    assert s.on_timeout(now_s=101.5) == []
    out = s.on_message(ItemIn(src=GCS, item=wp(0)), now_s=105.0)
    assert out == [RequestOut(dst=GCS, seq=1, mission_type=0, use_int=False)]
    # Silence is counted from the last accepted item, not from the COUNT.
    assert all(isinstance(o, RequestOut) for o in s.on_timeout(now_s=113.0))
    assert s.on_timeout(now_s=113.01) == [
        AckOut(dst=GCS, result=MissionResult.OPERATION_CANCELLED, mission_type=0)
    ]
    assert s.state(MissionType.MISSION) == State.IDLE
    assert s.count(MissionType.MISSION) == 1  # the old mission (home) is untouched


def test_same_sender_may_restart_another_is_denied() -> None:
    s = MissionServer(request_int=True)
    s.on_message(CountIn(src=GCS, count=3, mission_type=0), now_s=0)
    s.on_message(ItemIn(src=GCS, item=wp(0)), now_s=0)
    assert s.on_message(CountIn(src=OTHER, count=2, mission_type=0), now_s=0) == [
        AckOut(dst=OTHER, result=MissionResult.DENIED, mission_type=0)
    ]
    # An item from the other station, even with the right sequence, is denied too.
    assert s.on_message(ItemIn(src=OTHER, item=wp(1)), now_s=0)[0].result == MissionResult.DENIED
    assert s.on_message(CountIn(src=GCS, count=2, mission_type=0), now_s=0) == [
        RequestOut(dst=GCS, seq=0, mission_type=0, use_int=True)
    ]


def test_each_mission_type_has_its_own_transfer() -> None:
    s = MissionServer()
    s.on_message(CountIn(src=GCS, count=2, mission_type=0), now_s=0)
    out = upload(s, [wp(0, MissionType.RALLY)])
    assert AckOut(dst=GCS, result=MissionResult.ACCEPTED, mission_type=2) in out
    assert Stored(mission_type=MissionType.RALLY) in out
    assert s.state(MissionType.MISSION) == State.RECEIVING


def test_download_item_zero_is_home_and_current_flag_is_cleared() -> None:
    s = MissionServer()
    s.set_home(lat_e7=-353632621, lon_e7=1491652374, alt_m=584.0)
    items = [wp(0), wp(1), wp(2)]
    items[1] = ItemInt(**{**{f: getattr(items[1], f) for f in items[1].__slots__}, "current": 1})
    upload(s, items)
    got = s.items(MissionType.MISSION)
    assert (got[0].x, got[0].y, got[0].z) == (-353632621, 1491652374, 584.0)
    assert [g.current for g in got] == [0, 0, 0]
    out = s.on_message(RequestIn(src=GCS, seq=2, mission_type=0, legacy=True), now_s=0)
    assert isinstance(out[0], ItemOut)
    assert out[0].legacy
    assert out[0].item.x == items[2].x


def test_download_list_count_and_ack_keep_no_state() -> None:
    s = MissionServer()
    upload(s, [wp(0), wp(1)])
    assert s.on_message(RequestListIn(src=GCS, mission_type=0), now_s=0) == [
        CountOut(dst=GCS, count=2, mission_type=0)
    ]
    assert s.on_message(AckIn(src=GCS, result=0, mission_type=0), now_s=0) == []


def test_empty_upload_clears() -> None:
    s = MissionServer()
    upload(s, [wp(0, MissionType.FENCE), wp(1, MissionType.FENCE)])
    assert s.count(MissionType.FENCE) == 2
    out = s.on_message(CountIn(src=GCS, count=0, mission_type=1), now_s=0)
    assert out[0] == AckOut(dst=GCS, result=MissionResult.ACCEPTED, mission_type=1)
    assert s.count(MissionType.FENCE) == 0


def test_clear_all_is_denied_during_an_upload() -> None:
    s = MissionServer()
    s.on_message(CountIn(src=GCS, count=2, mission_type=0), now_s=0)
    out = s.on_message(ClearAllIn(src=GCS, mission_type=0), now_s=0)
    assert out == [AckOut(dst=GCS, result=MissionResult.DENIED, mission_type=0)]


@pytest.mark.parametrize("mission_type", [3, 255])
def test_unknown_mission_type_is_unsupported(mission_type: int) -> None:
    s = MissionServer()
    out = s.on_message(CountIn(src=GCS, count=1, mission_type=mission_type), now_s=0)
    assert out == [AckOut(dst=GCS, result=MissionResult.UNSUPPORTED, mission_type=mission_type)]


def test_capacity_is_per_type() -> None:
    s = MissionServer()
    assert s.capacity[MissionType.MISSION] == 655
    out = s.on_message(
        CountIn(src=GCS, count=s.capacity[MissionType.RALLY] + 1, mission_type=2), now_s=0
    )
    assert out[0].result == MissionResult.NO_SPACE  # type: ignore[union-attr]
