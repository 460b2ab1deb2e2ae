"""The mission protocol at 20 % packet loss in both directions (the rover's seeded impairment).

The uploader is a small GCS that follows the MAVLink mission spec's retries: it answers every
request (re-requests included), resends its last item when nothing arrives for a while, starts
over after OPERATION_CANCELLED, and trusts only a download to know what the vehicle holds.
"""

from __future__ import annotations

import itertools
import time
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mav

from logs import SimClock
from sitl_bridge import Impairment, RoverConfig, running_rover
from tests.sitl_bridge.rover_client import Client, waypoint

# Fast enough that the rover's 1 s re-requests come every 33 ms of wall time.
SPEEDUP = 30.0
RETRY_S = 0.025


def upload_with_retries(gcs: Client, items: list[Any], *, deadline_s: float) -> int:
    """Upload; return how many times it had to start over."""
    restarts = 0
    end = time.monotonic() + deadline_s
    while time.monotonic() < end:
        gcs.send(mav.MAVLink_mission_count_message(1, 1, len(items), 0))
        last_sent: Any | None = None
        quiet_since = time.monotonic()
        while time.monotonic() < end:
            msg = gcs.recv(["MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK"], timeout=0.02)
            if msg is None:
                if time.monotonic() - quiet_since > RETRY_S:
                    quiet_since = time.monotonic()
                    if last_sent is None:
                        gcs.send(mav.MAVLink_mission_count_message(1, 1, len(items), 0))
                    else:
                        gcs.send(last_sent)
                continue
            quiet_since = time.monotonic()
            if msg.get_type() == "MISSION_ACK":
                if msg.type == mav.MAV_MISSION_ACCEPTED:
                    return restarts
                if msg.type == mav.MAV_MISSION_INVALID_SEQUENCE:
                    continue
                if msg.type == mav.MAV_MISSION_ERROR and last_sent is items[-1]:
                    # The final ACK was lost and the repeat of the last item found the
                    # vehicle done: the download below tells whether it stored everything.
                    return restarts
                break  # cancelled (or refused): start over
            last_sent = items[msg.seq]
            gcs.send(last_sent)
        restarts += 1
    raise TimeoutError("upload did not finish")


def download_with_retries(gcs: Client, *, deadline_s: float) -> list[Any]:
    end = time.monotonic() + deadline_s
    count = None
    while count is None and time.monotonic() < end:
        gcs.send(mav.MAVLink_mission_request_list_message(1, 1, 0))
        count = gcs.recv("MISSION_COUNT", timeout=RETRY_S)
    assert count is not None
    out = []
    for seq in range(count.count):
        got = None
        while got is None and time.monotonic() < end:
            gcs.send(mav.MAVLink_mission_request_int_message(1, 1, seq, 0))
            got = gcs.recv("MISSION_ITEM_INT", timeout=RETRY_S, where=lambda m, s=seq: m.seq == s)
        assert got is not None, f"item {seq} never came"
        out.append(got)
    gcs.send(mav.MAVLink_mission_ack_message(1, 1, 0, 0))
    return out


def test_200_items_upload_intact_at_20_percent_loss_both_ways() -> None:
    impairment = Impairment(drop=0.2, seed=7)
    config = RoverConfig(port=0, arming_delay_s=0.5, impairment=impairment)
    with running_rover(config, SimClock(speedup=SPEEDUP)) as sim, Client(sim.port) as gcs:
        gcs.wait_ready()
        items = [
            waypoint(i, -35.36 + 1e-5 * i, 149.16 + 2e-5 * (i % 17), radius_m=float(i % 5))
            for i in range(200)
        ]
        upload_with_retries(gcs, items, deadline_s=60)
        # The final ACK may have been lost after the vehicle stored everything: check by
        # reading the mission back, as a careful GCS does.
        back = download_with_retries(gcs, deadline_s=60)
    assert len(back) == 200
    fields = ("seq", "frame", "command", "param2", "x", "y", "z", "mission_type")
    for sent, got in zip(items[1:], back[1:], strict=True):
        assert [getattr(got, f) for f in fields] == [getattr(sent, f) for f in fields]


def test_impaired_link_really_drops_and_duplicates() -> None:
    impairment = Impairment(drop=0.3, duplicate=0.2, seed=1)
    config = RoverConfig(port=0, impairment=impairment)
    with running_rover(config, SimClock(speedup=SPEEDUP)) as sim, Client(sim.port) as gcs:
        gcs.collect("HEARTBEAT", 0.2)
        beats = gcs.collect("HEARTBEAT", 4.0)
    seqs = [b.get_seq() for b in beats]
    # A duplicate arrives right behind its original, with the same frame sequence number.
    duplicates = sum(1 for a, b in itertools.pairwise(seqs) if a == b)
    # 1 Hz of heartbeats at 30x for 4 s: 120 sent; about 30 % lost, about 20 % of the rest
    # twice. (A loaded machine delays the rover's beats, so the lower bound is loose.)
    assert 30 <= len(seqs) - duplicates <= 108
    assert duplicates >= 3
