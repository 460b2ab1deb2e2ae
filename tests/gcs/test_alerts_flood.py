"""Alert intake under a flood (issue 12, forest scale): the inbox Zenoh's thread fills is bounded
and loses no fire, repeats of reported cells cost no parsing, refusals are logged in bursts,
and a real ground control under thousands of repeats over Zenoh still files a new fire."""

from __future__ import annotations

import asyncio
import json
import logging
import threading
import time

import pytest

from gcs._alerts import LOG_BURST, LOG_WINDOW_S, Alert, AlertInbox, AlertIntake, Refused, Rejection
from planners import Georef, Grid
from tests.gcs._gcscore_harness import alert_payload, running_gcs
from tests.gcs._gcscore_rover import FakeRover

NOW = 1_700_000_000_000_000_000


def body(x: int = 3, y: int = 4, **changes: object) -> bytes:
    obj = {"version": 1, "x": x, "y": y, "seq": 0, "stamp_ns": NOW - 10**9, "sim_s": 1.0,
           "temperature_c": 90.0, "rule": "threshold", **changes}  # fmt: skip
    return json.dumps(obj).encode()


# -- the inbox ---------------------------------------------------------------------------------


def test_the_inbox_keeps_the_first_payloads_and_the_newest_per_key() -> None:
    inbox = AlertInbox(per_key=3)
    woke = [inbox.offer("k/a", bytes([i]), i) for i in range(6)]
    assert woke == [True, False, False, False, False, False]  # wake once, when it was empty
    inbox.offer("k/b", b"b", 9)
    assert len(inbox) == 4 and inbox.peak == 4
    taken = inbox.take()
    # a's first two and its newest (5); 2, 3 and 4 were replaced in the last place.
    assert taken.payloads == [("k/a", b"\x00", 0), ("k/a", b"\x01", 1), ("k/a", b"\x05", 5),
                              ("k/b", b"b", 9)]  # fmt: skip
    assert (taken.coalesced, taken.shed, len(inbox)) == (3, 0, 0)
    # Emptied: the next payload wakes the loop again, and the counts start over.
    assert inbox.offer("k/a", b"x", 10)
    assert inbox.take().coalesced == 0


def test_the_inbox_sheds_new_keys_beyond_its_bound_and_says_so() -> None:
    inbox = AlertInbox(per_key=2, max_keys=2)
    for k in ("a", "b", "c", "d"):
        inbox.offer(k, b"p", 0)
    inbox.offer("a", b"q", 1)  # a key it holds still takes payloads
    taken = inbox.take()
    assert [(k, p) for k, p, _ in taken.payloads] == [("a", b"p"), ("a", b"q"), ("b", b"p")]
    assert taken.shed == 2
    with pytest.raises(ValueError, match="at least two"):
        AlertInbox(per_key=1)


def test_the_inbox_loses_nothing_under_concurrent_offers() -> None:
    inbox = AlertInbox(per_key=10**6)
    got: list[tuple[str, bytes, int]] = []
    stop = threading.Event()

    def offer(name: str) -> None:
        for i in range(5000):
            inbox.offer(f"{name}/{i % 7}", str(i).encode(), i)

    def drain() -> None:
        while not stop.is_set():
            got.extend(inbox.take().payloads)

    threads = [threading.Thread(target=offer, args=(n,)) for n in "xyz"]
    drainer = threading.Thread(target=drain)
    drainer.start()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    stop.set()
    drainer.join()
    got.extend(inbox.take().payloads)
    assert len(got) == 15000
    for name in "xyz":  # each key's payloads in the order they were offered
        for k in range(7):
            seq = [int(p) for key, p, _ in got if key == f"{name}/{k}"]
            assert seq == sorted(seq) and len(seq) == len(range(k, 5000, 7))


# -- the fast path for repeats -----------------------------------------------------------------


def test_a_payload_on_a_reported_cell_is_a_duplicate_whatever_it_holds() -> None:
    intake = AlertIntake(width=10, height=10, verify=lambda obj: None)
    assert isinstance(intake.accept("wsan/alerts/3/4", body(), now_ns=NOW), Alert)
    # Each of these would be refused under its own reason on a cell not yet reported; on a
    # reported one it is counted a duplicate without being parsed, and none is accepted.
    for payload in (b"{not json", body(x=5), body(stamp_ns=0), body(stamp_ns=NOW * 2),
                    body(extra=1), body(seq=9)):  # fmt: skip
        got = intake.accept("wsan/alerts/3/4", payload, now_ns=NOW)
        assert isinstance(got, Refused)
        assert got.reason is Rejection.DUPLICATE
        assert got.error.key == "wsan/alerts/3/4"
    assert intake.counts == {"accepted": 1, "duplicate": 6}
    # Once the fire is out, the cell's payloads are checked in full again.
    intake.close([(3, 4)], out_ns=NOW)
    bad = intake.accept("wsan/alerts/3/4", b"{not json", now_ns=NOW)
    assert isinstance(bad, Refused) and bad.reason is Rejection.MALFORMED
    late = intake.accept("wsan/alerts/3/4", body(), now_ns=NOW)
    assert isinstance(late, Refused) and late.reason is Rejection.DUPLICATE
    # A key that is not a cell's, or another cell's, is never taken for a reported cell.
    other = intake.accept("wsan/alerts/3/5", body(), now_ns=NOW)
    assert isinstance(other, Refused) and other.reason is Rejection.KEY_MISMATCH


def test_refusals_are_logged_in_bursts_and_counted_after(caplog: pytest.LogCaptureFixture) -> None:
    intake = AlertIntake(width=10, height=10)
    caplog.set_level(logging.DEBUG, logger="gcs.alerts")
    for i in range(LOG_BURST + 30):
        intake.accept("wsan/alerts/3/4", b"{bad", now_ns=NOW + i)
    warnings = [r for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == LOG_BURST
    assert all("malformed" in r.getMessage() for r in warnings)
    assert intake.counts["malformed"] == LOG_BURST + 30  # every one counted
    caplog.clear()
    # The next window opens with the count of what was not logged.
    later = NOW + round(LOG_WINDOW_S * 1e9) + 1
    intake.accept("wsan/alerts/3/4", b"{bad", now_ns=later)
    messages = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert messages[0].startswith("30 more malformed alerts in the last")
    assert "rejected" in messages[1]


# -- a real ground control under a flood -------------------------------------------------------


def test_a_flood_of_repeats_over_zenoh_does_not_hide_a_new_fire() -> None:
    grid = Grid.from_ascii("\n".join(["." * 60] * 60), georef=Georef(cell_size_m=2.0))
    front = [(x, y) for x in range(10, 50) for y in (20, 21)]  # 80 burning cells, one fire

    async def scenario() -> None:
        rover = FakeRover(sysid=1, grid=grid, cell=(0, 0))
        async with running_gcs({"fake:1": rover}, grid) as h:
            sent = 0
            began = time.monotonic()
            # Every node of the front repeats 40 times, as fast as Zenoh takes it: 3,200
            # alerts, with a new fire far from the front in the middle of them.
            for k in range(40):
                for x, y in front:
                    h.put(f"wsan/alerts/{x}/{y}", alert_payload(x, y, seq=k))
                    sent += 1
                if k == 20:
                    h.alert(55, 55)
                    sent += 1
            fire = await h.until(lambda: h.gcs.book.at((55, 55)))
            assert fire.cells == ((55, 55),)

            def all_counted() -> bool:
                return sum(h.gcs.intake.counts.values()) == sent

            await h.until(all_counted, timeout_s=60)
            counts = h.gcs.intake.counts
            assert counts["accepted"] == len(front) + 1
            assert counts["duplicate"] + counts["coalesced"] == sent - len(front) - 1
            assert "shed" not in counts
            # Never more waiting than a few payloads per cell, however long the flood.
            assert h.gcs.inbox.peak <= (len(front) + 1) * h.gcs.inbox.per_key
            # The front became one incident holding every cell it reported.
            front_fire = h.gcs.book.at(front[0])
            assert front_fire is not None and set(front_fire.cells) == set(front)
            assert time.monotonic() - began < 60

    asyncio.run(scenario())
