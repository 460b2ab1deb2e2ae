"""Alert intake: every bad payload is refused, counted under its reason, and none stops ground
control (checked through a real Zenoh session)."""

from __future__ import annotations

import asyncio
import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs._alerts import Alert, AlertIntake, Refused, Rejection
from planners import Georef, Grid
from tests.gcs._gcscore_harness import alert_payload, running_gcs
from tests.gcs._gcscore_rover import FakeRover

NOW = 1_700_000_000_000_000_000
GOOD = {
    "version": 1,
    "x": 3,
    "y": 4,
    "seq": 7,
    "stamp_ns": NOW - 1_000_000_000,
    "sim_s": 12.5,
    "temperature_c": 91.0,
    "rule": "threshold",
}


def body(**changes: object) -> bytes:
    obj = {**GOOD, **changes}
    return json.dumps({k: v for k, v in obj.items() if v is not None}).encode()


def test_a_good_alert_is_accepted_with_its_fields() -> None:
    intake = AlertIntake(width=10, height=10)
    got = intake.accept("wsan/alerts/3/4", body(relay={"via": "cluster_head"}), now_ns=NOW)
    assert isinstance(got, Alert)
    assert (got.cell, got.seq, got.via, got.received_ns) == ((3, 4), 7, "cluster_head", NOW)
    assert intake.counts == {"accepted": 1}


@pytest.mark.parametrize(
    ("suffix", "payload", "reason", "says"),
    [
        ("wsan/alerts/3/4", b"{not json", Rejection.MALFORMED, "not JSON"),
        ("wsan/alerts/3/4", b"\xff\xfe", Rejection.MALFORMED, "not JSON"),
        ("wsan/alerts/3/4", body(seq=None), Rejection.MALFORMED, "'seq' is a required"),
        ("wsan/alerts/3/4", body(x="3"), Rejection.MALFORMED, "x:"),
        ("wsan/alerts/3/4", body(extra=1), Rejection.MALFORMED, "extra"),
        ("wsan/alerts/3/5", body(), Rejection.KEY_MISMATCH, "names cell 3,4"),
        ("wsan/alerts/a/b", body(), Rejection.MALFORMED, "wsan/alerts/<x>/<y>"),
        ("wsan/alerts/30/4", body(x=30), Rejection.OUTSIDE_GRID, "outside the 10 x 10 grid"),
        ("wsan/alerts/3/4", body(stamp_ns=NOW - 400 * 10**9), Rejection.STALE, "400.0 s ago"),
        ("wsan/alerts/3/4", body(stamp_ns=NOW + 60 * 10**9), Rejection.FUTURE, "60.0 s in the"),
    ],
)
def test_each_bad_alert_is_refused_with_its_reason(
    suffix: str, payload: bytes, reason: Rejection, says: str
) -> None:
    intake = AlertIntake(width=10, height=10)
    got = intake.accept(suffix, payload, now_ns=NOW)
    assert isinstance(got, Refused)
    assert got.reason is reason
    assert says in str(got.error)
    assert intake.counts == {reason.value: 1}
    # The intake goes on: the next good alert is taken.
    assert isinstance(intake.accept("wsan/alerts/3/4", body(), now_ns=NOW), Alert)


def test_duplicates_first_report_wins_until_the_fire_is_out() -> None:
    intake = AlertIntake(width=10, height=10)
    first = intake.accept("wsan/alerts/3/4", body(), now_ns=NOW)
    assert isinstance(first, Alert)
    relayed = intake.accept("wsan/alerts/3/4", body(relay={"via": "corner"}), now_ns=NOW)
    repeated = intake.accept("wsan/alerts/3/4", body(seq=8), now_ns=NOW)
    assert isinstance(relayed, Refused)
    assert isinstance(repeated, Refused)
    assert relayed.reason is repeated.reason is Rejection.DUPLICATE
    intake.close([(3, 4)], out_ns=NOW)
    # A late repeat of the old fire is still a duplicate; a fire sensed after it was out is new.
    late = intake.accept("wsan/alerts/3/4", body(seq=9), now_ns=NOW + 10**9)
    assert isinstance(late, Refused)
    assert late.reason is Rejection.DUPLICATE
    again = intake.accept("wsan/alerts/3/4", body(stamp_ns=NOW + 10**9), now_ns=NOW + 10**9)
    assert isinstance(again, Alert)
    assert intake.counts == {"accepted": 2, "duplicate": 3}


def test_a_verifier_refuses_forged_alerts() -> None:
    intake = AlertIntake(width=10, height=10, verify=lambda obj: "no signature")
    got = intake.accept("wsan/alerts/3/4", body(), now_ns=NOW)
    assert isinstance(got, Refused)
    assert got.reason is Rejection.FORGED


@settings(max_examples=300, deadline=None)
@given(
    payload=st.one_of(
        st.binary(max_size=200),
        st.dictionaries(
            st.sampled_from([*GOOD, "relay", "signature", "junk"]),
            st.one_of(st.integers(), st.floats(), st.text(max_size=5), st.none(), st.booleans()),
        ).map(lambda d: json.dumps({**GOOD, **d}).encode()),
    ),
    x=st.integers(-2, 12),
)
def test_no_payload_makes_the_intake_raise(payload: bytes, x: int) -> None:
    intake = AlertIntake(width=10, height=10)
    got = intake.accept(f"wsan/alerts/{x}/4", payload, now_ns=NOW)
    assert isinstance(got, Alert | Refused)
    assert sum(intake.counts.values()) == 1


def test_bad_alerts_over_zenoh_are_counted_and_ground_control_goes_on() -> None:
    grid = Grid.from_ascii("\n".join(["." * 12] * 12), georef=Georef(cell_size_m=2.0))

    async def scenario() -> None:
        rover = FakeRover(sysid=1, grid=grid, cell=(0, 0))
        async with running_gcs({"fake:1": rover}, grid) as h:
            now = h.gcs.clock_ns()
            h.put("wsan/alerts/5/5", b"{malformed")
            h.put("wsan/alerts/5/5", json.dumps({"version": 1, "x": 5, "y": 5}).encode())
            h.put("wsan/alerts/50/5", alert_payload(50, 5))
            h.put("wsan/alerts/6/5", alert_payload(5, 5))
            h.alert(5, 5, stamp_ns=now - 3600 * 10**9)
            h.alert(5, 5, stamp_ns=now + 3600 * 10**9)
            h.alert(8, 8)
            h.alert(8, 8, seq=1)
            h.alert(8, 8, seq=2)

            def counted() -> dict[str, int] | None:
                alerts = h.gcs.intake.counts
                return dict(alerts) if sum(alerts.values()) == 9 else None

            await h.until(counted)
            await h.until(lambda: h.gcs.book.get("F1").state.value != "new")  # dispatched
            status = await h.query("status")
            assert status["ok"]
            assert status["result"]["alerts"] == {
                "accepted": 1,
                "duplicate": 2,
                "future": 1,
                "key_mismatch": 1,
                "malformed": 2,
                "outside_grid": 1,
                "stale": 1,
            }
            states = status["result"]["incidents"]
            assert sum(states.values()) == 1  # the one good alert, dispatched at once
            assert set(states) <= {"assigned", "en_route", "extinguishing", "out"}
            # Still serving: a new, good alert becomes a second incident.
            h.alert(1, 10)
            await h.until(lambda: h.incident("F2"))
            assert h.incident("F2")["cells"] == [[1, 10]]

    asyncio.run(scenario())
