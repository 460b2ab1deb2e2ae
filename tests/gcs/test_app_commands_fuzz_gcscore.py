"""Every operator request, however malformed, gets a reply that matches its schema."""

from __future__ import annotations

import asyncio
import json

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gcs._app import VERBS, GcsConfig, GroundControl
from gcs._commands import handle
from logs import ZenohOptions, decode, free_tcp_endpoint, open_session
from planners import Grid

FIELDS = st.sampled_from(["version", "vehicle", "incident", "cell", "planner", "blocked", "x"])
VALUES = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(-5, 300), st.floats(), st.text(max_size=8)),
    lambda inner: st.lists(inner, max_size=3),
    max_leaves=6,
)
PAYLOADS = st.one_of(
    st.binary(max_size=64),
    st.dictionaries(FIELDS, VALUES, max_size=4).map(lambda d: json.dumps(d).encode()),
    st.dictionaries(FIELDS, VALUES, max_size=4).map(
        lambda d: json.dumps({"version": 1, **d}).encode()
    ),
)


def test_no_request_breaks_a_command() -> None:
    grid = Grid.from_ascii("\n".join(["." * 8] * 8))
    options = ZenohOptions(site="fuzz", listen=(free_tcp_endpoint(),))
    with open_session(options) as session:
        config = GcsConfig(grid=grid, connections=("none",), zenoh=options)

        @settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
        @given(verb=st.one_of(st.sampled_from(VERBS), st.text(max_size=6)), payload=PAYLOADS)
        def check(verb: str, payload: bytes) -> None:
            verb = verb.replace("/", "_") or "status"

            async def ask() -> dict[str, object]:
                gcs = GroundControl(config, session)
                return await handle(gcs, verb, payload)

            reply = asyncio.run(ask())
            decode(f"gcs/cmd/{verb}/reply", json.dumps(reply).encode())
            if not reply["ok"]:
                assert reply["error"]["code"] != "internal", reply

        check()
