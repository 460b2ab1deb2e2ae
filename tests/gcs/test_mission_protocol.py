"""The mission-protocol state machines, driven directly: no I/O, a clock the test controls."""

from __future__ import annotations

import heapq
import itertools
import random

import pytest

from gcs._errors import MissionTransferError
from gcs.link import (
    Clear,
    Download,
    GotAck,
    GotCount,
    GotCurrent,
    GotItem,
    GotRequest,
    MissionResult,
    Phase,
    RttEstimator,
    SendAck,
    SendClearAll,
    SendCount,
    SendItem,
    SendRequest,
    SendRequestList,
    SendSetCurrent,
    SetCurrent,
    Upload,
)
from missions import Cmd, ItemInt, MissionItem, MissionType, to_item_int

MISSION = MissionType.MISSION


def wire(n: int, kind: MissionType = MISSION) -> list[ItemInt]:
    return [
        to_item_int(
            MissionItem(
                command=Cmd.NAV_WAYPOINT, lat_deg=-35.0 + i * 1e-5, lon_deg=149.0, mission_type=kind
            ),
            i,
        )
        for i in range(n)
    ]


def req(seq: int, kind: MissionType = MISSION, legacy: bool = True) -> GotRequest:
    return GotRequest(seq=seq, mission_type=kind, legacy=legacy)


def ack(result: MissionResult = MissionResult.ACCEPTED, kind: MissionType = MISSION) -> GotAck:
    return GotAck(result=result, mission_type=kind)


# -- upload ------------------------------------------------------------------------------------


def test_upload_answers_legacy_requests_and_is_done_only_on_the_ack() -> None:
    items = wire(3)
    up = Upload(items, MISSION)
    assert up.start(0.0) == [SendCount(count=3, mission_type=MISSION)]
    assert up.on_message(req(0), 0.01) == [SendItem(item=items[0])]
    assert up.on_message(req(1, legacy=False), 0.02) == [SendItem(item=items[1])]
    assert up.on_message(req(2), 0.03) == [SendItem(item=items[2])]
    # The last item went out: MAVProxy would call this done. It is not, until the ACK.
    assert up.phase is Phase.AWAIT_ACK
    assert not up.finished
    assert up.on_message(ack(), 0.04) == []
    assert up.phase is Phase.DONE
    assert up.error is None


def test_upload_answers_duplicated_and_reordered_requests() -> None:
    items = wire(4)
    up = Upload(items, MISSION)
    up.start(0.0)
    sent = []
    for seq in (0, 0, 1, 2, 1, 3, 2):  # duplicates, and a stale request arriving late
        sent += up.on_message(req(seq), 0.1)
    assert [o.item.seq for o in sent if isinstance(o, SendItem)] == [0, 0, 1, 2, 1, 3, 2]
    assert up.phase is Phase.AWAIT_ACK
    up.on_message(ack(), 0.2)
    assert up.phase is Phase.DONE


def test_invalid_sequence_is_not_final() -> None:
    up = Upload(wire(2), MISSION)
    up.start(0.0)
    up.on_message(req(0), 0.0)
    assert up.on_message(ack(MissionResult.INVALID_SEQUENCE), 0.0) == []
    assert not up.finished
    up.on_message(req(1), 0.0)
    up.on_message(ack(), 0.0)
    assert up.phase is Phase.DONE


def test_a_stale_accepted_ack_before_the_last_item_is_ignored() -> None:
    up = Upload(wire(3), MISSION)
    up.start(0.0)
    up.on_message(req(0), 0.0)
    up.on_message(ack(), 0.0)  # a late duplicate of the previous upload's ACK
    assert up.phase is Phase.SENDING_ITEMS


@pytest.mark.parametrize(
    ("result", "name"),
    [
        (MissionResult.NO_SPACE, "NO_SPACE"),
        (MissionResult.DENIED, "DENIED"),
        (MissionResult.UNSUPPORTED_FRAME, "UNSUPPORTED_FRAME"),
        (MissionResult.OPERATION_CANCELLED, "OPERATION_CANCELLED"),
    ],
)
def test_a_refusal_fails_with_the_ack_result_by_name(result: MissionResult, name: str) -> None:
    up = Upload(wire(5), MISSION)
    up.start(0.0)
    up.on_message(ack(result), 0.1)
    assert up.phase is Phase.FAILED
    assert isinstance(up.error, MissionTransferError)
    assert up.error.result == name
    assert up.error.operation == "upload"
    assert name in str(up.error)


def test_messages_of_another_mission_type_are_ignored() -> None:
    items = wire(2, MissionType.FENCE)
    up = Upload(items, MissionType.FENCE)
    up.start(0.0)
    assert up.on_message(req(0, MISSION), 0.0) == []
    assert up.on_message(ack(MissionResult.NO_SPACE, MISSION), 0.0) == []
    assert up.on_message(req(0, MissionType.FENCE), 0.0) == [SendItem(item=items[0])]


def test_timeouts_resend_and_progress_resets_the_retry_count() -> None:
    items = wire(3)
    up = Upload(items, MISSION, rtt=RttEstimator(initial_rto_s=1.0), max_retries=2)
    up.start(0.0)
    assert up.deadline == pytest.approx(1.0)
    assert up.on_timeout(0.5) == []  # too early: nothing happens
    assert up.on_timeout(1.0) == [SendCount(count=3, mission_type=MISSION)]
    assert up.on_timeout(2.0) == [SendCount(count=3, mission_type=MISSION)]
    assert up.retries == 2
    up.on_message(req(0), 2.5)  # progress
    assert up.retries == 0
    assert up.on_timeout(10.0) == [SendItem(item=items[0]), SendItem(item=items[1])]
    up.on_timeout(20.0)
    up.on_timeout(30.0)
    assert up.phase is Phase.FAILED
    assert up.error is not None
    assert up.error.result == "TIMEOUT"


def test_the_timeout_follows_the_measured_round_trip() -> None:
    rtt = RttEstimator(min_rto_s=0.05)
    items = wire(50)
    down = Download(MISSION, rtt=rtt, window=1)
    down.start(0.0)
    assert down.deadline == pytest.approx(1.5)  # the spec's default before any measurement
    now = 0.02
    down.on_message(GotCount(count=50, mission_type=MISSION), now)
    for item in items[:-1]:
        now += 0.02  # the vehicle answers every request in 20 ms
        down.on_message(GotItem(item=item), now)
    assert rtt.samples == 50
    assert rtt.srtt_s == pytest.approx(0.02, rel=0.05)
    assert down.deadline == pytest.approx(now + rtt.rto_s)
    assert 0.05 <= rtt.rto_s < 0.2
    # The upload that follows uses it.
    up = Upload(wire(3), MISSION, rtt=rtt)
    up.start(now)
    assert up.deadline == pytest.approx(now + rtt.rto_s)


def test_an_unmeasured_upload_uses_the_spec_timeouts_and_times_items_not_the_count() -> None:
    rtt = RttEstimator()
    up = Upload(wire(3), MISSION, rtt=rtt)
    up.start(0.0)
    assert up.deadline == pytest.approx(1.5)  # MISSION_COUNT
    up.on_message(req(0), 1.01)  # maybe the vehicle's 1 s re-request: not a sample
    assert rtt.samples == 0
    assert up.deadline == pytest.approx(1.01 + 0.25)  # per item, under ArduPilot's 1 s timer
    up.on_message(req(1), 1.03)
    assert rtt.samples == 1
    assert rtt.srtt_s == pytest.approx(0.02)


def test_karn_a_resent_request_gives_no_sample() -> None:
    rtt = RttEstimator()
    clear = Clear(MISSION, rtt=rtt)
    clear.start(0.0)
    clear.on_timeout(1.5)  # CLEAR_ALL resent: the ACK cannot be matched to one copy
    clear.on_message(ack(), 1.6)
    assert rtt.samples == 0
    again = Clear(MISSION, rtt=rtt)
    again.start(2.0)
    again.on_message(ack(), 2.1)
    assert rtt.samples == 1


def test_a_timeout_sends_the_requested_item_and_the_next() -> None:
    items = wire(4)
    up = Upload(items, MISSION, rtt=RttEstimator(initial_rto_s=1.0))
    up.start(0.0)
    up.on_message(req(0), 0.1)
    up.on_message(req(1), 0.2)
    # The request for item 2 is lost: item 1 again, and item 2 unasked.
    assert up.on_timeout(5.0) == [SendItem(item=items[1]), SendItem(item=items[2])]
    assert up.on_message(ack(MissionResult.INVALID_SEQUENCE), 5.1) == []
    assert up.on_message(req(3), 5.2) == [SendItem(item=items[3])]
    up.on_message(ack(), 5.3)
    assert up.confirmed


def test_error_for_a_repeated_last_item_means_the_ack_was_lost() -> None:
    items = wire(2)
    up = Upload(items, MISSION, rtt=RttEstimator(initial_rto_s=1.0))
    up.start(0.0)
    up.on_message(req(0), 0.1)
    up.on_message(req(1), 0.2)  # last item out; the ACCEPTED that follows is lost
    assert up.on_timeout(5.0) == [SendItem(item=items[1])]
    up.on_message(ack(MissionResult.ERROR), 5.1)  # ArduPilot: "not receiving"
    assert up.phase is Phase.DONE
    assert not up.confirmed
    fresh = Upload(items, MISSION)
    fresh.start(0.0)
    fresh.on_message(req(0), 0.1)
    fresh.on_message(ack(MissionResult.ERROR), 0.2)  # a real refusal
    assert fresh.error is not None
    assert fresh.error.result == "ERROR"


def test_an_empty_upload_is_done_on_the_ack() -> None:
    up = Upload([], MISSION)
    assert up.start(0.0) == [SendCount(count=0, mission_type=MISSION)]
    up.on_message(ack(), 0.1)
    assert up.phase is Phase.DONE


def test_illegal_moves_raise() -> None:
    up = Upload(wire(1), MISSION)
    with pytest.raises(RuntimeError, match="IDLE"):
        up.on_message(req(0), 0.0)
    up.start(0.0)
    with pytest.raises(RuntimeError, match="cannot start"):
        up.start(0.0)
    up.on_message(req(0), 0.0)
    up.on_message(ack(), 0.0)
    with pytest.raises(RuntimeError, match="DONE"):
        up.on_message(req(0), 0.0)
    with pytest.raises(ValueError, match="numbered"):
        Upload(wire(3)[1:], MISSION)
    with pytest.raises(ValueError, match="FENCE"):
        Upload(wire(2), MissionType.FENCE)


# -- download ----------------------------------------------------------------------------------


def test_download_requests_a_window_and_takes_items_in_any_order() -> None:
    items = wire(5)
    down = Download(MISSION, window=3)
    assert down.start(0.0) == [SendRequestList(mission_type=MISSION)]
    out = down.on_message(GotCount(count=5, mission_type=MISSION), 0.0)
    assert out == [SendRequest(seq=s, mission_type=MISSION) for s in (0, 1, 2)]
    assert down.on_message(GotItem(item=items[2]), 0.0) == [
        SendRequest(seq=3, mission_type=MISSION)
    ]
    assert down.on_message(GotItem(item=items[2]), 0.0) == []  # duplicate
    down.on_message(GotItem(item=items[0]), 0.0)
    down.on_message(GotItem(item=items[3]), 0.0)
    down.on_message(GotItem(item=items[4]), 0.0)
    assert not down.finished
    assert down.on_message(GotItem(item=items[1]), 0.0) == [
        SendAck(result=MissionResult.ACCEPTED, mission_type=MISSION)
    ]
    assert down.phase is Phase.DONE
    assert down.items == items


def test_download_timeout_asks_again_for_every_outstanding_item() -> None:
    items = wire(4)
    down = Download(MISSION, window=2, rtt=RttEstimator(initial_rto_s=1.0))
    down.start(0.0)
    assert down.on_timeout(1.0) == [SendRequestList(mission_type=MISSION)]
    down.on_message(GotCount(count=4, mission_type=MISSION), 1.1)
    down.on_message(GotItem(item=items[1]), 1.2)
    assert down.on_timeout(5.0) == [
        SendRequest(seq=0, mission_type=MISSION),
        SendRequest(seq=2, mission_type=MISSION),
    ]


def test_download_of_nothing_acks_at_once() -> None:
    down = Download(MissionType.RALLY)
    down.start(0.0)
    out = down.on_message(GotCount(count=0, mission_type=MissionType.RALLY), 0.0)
    assert out == [SendAck(result=MissionResult.ACCEPTED, mission_type=MissionType.RALLY)]
    assert down.items == []


def test_download_fails_when_the_vehicle_cancels() -> None:
    down = Download(MISSION)
    down.start(0.0)
    down.on_message(GotCount(count=3, mission_type=MISSION), 0.0)
    down.on_message(ack(MissionResult.OPERATION_CANCELLED), 0.0)
    assert down.error is not None
    assert down.error.result == "OPERATION_CANCELLED"
    with pytest.raises(RuntimeError):
        _ = down.items


# -- clear and set current ---------------------------------------------------------------------


def test_clear_resends_until_acked_and_reports_a_refusal() -> None:
    clear = Clear(MissionType.FENCE, rtt=RttEstimator(initial_rto_s=1.0))
    assert clear.start(0.0) == [SendClearAll(mission_type=MissionType.FENCE)]
    assert clear.on_timeout(1.0) == [SendClearAll(mission_type=MissionType.FENCE)]
    clear.on_message(ack(MissionResult.ACCEPTED, MissionType.FENCE), 1.1)
    assert clear.phase is Phase.DONE
    refused = Clear(MISSION)
    refused.start(0.0)
    refused.on_message(ack(MissionResult.DENIED), 0.0)
    assert refused.error is not None
    assert refused.error.result == "DENIED"
    assert refused.error.operation == "clear"


def test_set_current_is_confirmed_by_mission_current() -> None:
    sc = SetCurrent(4)
    assert sc.start(0.0) == [SendSetCurrent(seq=4)]
    sc.on_message(GotCurrent(seq=3), 0.1)  # the periodic report of the old item
    assert not sc.finished
    sc.on_message(GotCurrent(seq=4), 0.2)
    assert sc.phase is Phase.DONE


# -- a lossy link, simulated in virtual time ---------------------------------------------------


class _VirtualVehicle:
    """The vehicle side as ArduPilot does it (MissionItemProtocol.cpp), for an event
    simulation: re-requests after 1 s, cancels after 8 s without an item, takes any item whose
    seq it expects, answers others with INVALID_SEQUENCE, and answers an item after the upload
    ended with ERROR."""

    def __init__(self) -> None:
        self.expect = 0
        self.count = 0
        self.items: list[ItemInt] = []
        self.receiving = False
        self.last_item_s = 0.0

    def on(self, out: object, kind: MissionType, now: float) -> list[object]:
        if isinstance(out, SendCount):
            self.count, self.expect, self.items = out.count, 0, []
            self.receiving, self.last_item_s = True, now
            return [req(0, kind)]
        if isinstance(out, SendItem):
            if not self.receiving:
                return [ack(MissionResult.ERROR, kind)]
            if out.item.seq != self.expect:
                return [ack(MissionResult.INVALID_SEQUENCE, kind)]
            self.items.append(out.item)
            self.expect += 1
            self.last_item_s = now
            if self.expect == self.count:
                self.receiving = False
                return [ack(MissionResult.ACCEPTED, kind)]
            return [req(self.expect, kind)]
        return []


def _simulate_upload(n: int, loss: float, seed: int) -> tuple[bool, float, list[ItemInt], Upload]:
    """Upload ``n`` items through ``loss`` each way; returns (ok, seconds, what arrived)."""
    rng = random.Random(seed)
    kind = MISSION
    items = wire(n)
    one_way_s = 0.005
    rtt = RttEstimator(min_rto_s=0.05)
    rtt.sample(2 * one_way_s)  # what the link measured before (a command, a download)
    up = Upload(items, kind, rtt=rtt)
    vehicle = _VirtualVehicle()
    events: list[tuple[float, int, str, object]] = []
    tie = itertools.count()

    def transmit(now: float, outs: list[object], to: str) -> None:
        for out in outs:
            if rng.random() >= loss:
                heapq.heappush(events, (now + one_way_s, next(tie), to, out))

    now = 0.0
    transmit(now, list(up.start(now)), "vehicle")
    last_request_s = now
    while not up.finished and now < 3600:
        next_event = events[0][0] if events else float("inf")
        vehicle_timer = last_request_s + 1.0 if vehicle.receiving else float("inf")
        assert up.deadline is not None
        now = min(next_event, up.deadline, vehicle_timer)
        if now == vehicle_timer:
            last_request_s = now
            if now - vehicle.last_item_s > 8.0:
                vehicle.receiving = False
                transmit(now, [ack(MissionResult.OPERATION_CANCELLED, kind)], "ground")
            else:
                transmit(now, [req(vehicle.expect, kind)], "ground")
        elif now == up.deadline and now < next_event:
            transmit(now, list(up.on_timeout(now)), "vehicle")
        else:
            _, _, to, msg = heapq.heappop(events)
            if to == "vehicle":
                replies = vehicle.on(msg, kind, now)
                if replies and isinstance(replies[0], GotRequest):
                    last_request_s = now
                transmit(now, replies, "ground")
            else:
                assert isinstance(msg, GotRequest | GotAck)
                transmit(now, list(up.on_message(msg, now)), "vehicle")
    return up.phase is Phase.DONE, now, vehicle.items, up


@pytest.mark.parametrize("seed", range(100))
def test_two_hundred_items_arrive_intact_at_thirty_percent_loss_both_ways(seed: int) -> None:
    ok, seconds, arrived, _ = _simulate_upload(200, 0.30, seed)
    assert ok, f"seed {seed}: upload failed after {seconds:.1f} s"
    assert arrived == wire(200)
    assert seconds < 60


def test_a_clean_link_needs_no_retry() -> None:
    ok, seconds, _, up = _simulate_upload(100, 0.0, 0)
    assert ok
    assert up.confirmed
    assert up.timeouts == 0
    assert up.sent == 101  # the count and each item once: nothing speculative on a clean link
    assert seconds == pytest.approx(100 * 2 * 0.005 + 0.005, rel=0.01)


def test_a_late_error_from_the_previous_upload_is_ignored_for_a_moment() -> None:
    down = Download(MISSION, stale_until=1.0)
    down.start(0.5)
    down.on_message(ack(MissionResult.ERROR), 0.6)  # a late item of the upload that just ended
    assert not down.finished
    down.on_message(GotCount(count=0, mission_type=MISSION), 0.7)
    assert down.phase is Phase.DONE
    clear = Clear(MISSION, stale_until=1.0)
    clear.start(2.0)
    clear.on_message(ack(MissionResult.ERROR), 2.1)  # later than that, it is a verdict
    assert clear.error is not None
    assert clear.error.result == "ERROR"
