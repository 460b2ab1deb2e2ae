"""Alert payloads from outside: anything gives a dict that passed the schema or a
PayloadError naming the reason."""

import json

from hypothesis import given, settings
from hypothesis import strategies as st

from logs import PayloadError, decode

GOOD = {
    "version": 1,
    "x": 3,
    "y": 4,
    "seq": 0,
    "stamp_ns": 1,
    "sim_s": 0.5,
    "temperature_c": 80.0,
    "rule": "threshold",
}
JSON = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=8),
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=4)
    ),
    max_leaves=12,
)


@settings(max_examples=150, deadline=None)
@given(st.binary(max_size=200))
def test_any_bytes(payload):
    try:
        decode("wsan/alerts/3/4", payload)
    except PayloadError as exc:
        assert exc.key == "wsan/alerts/3/4" and exc.reason


@settings(max_examples=150, deadline=None)
@given(st.dictionaries(st.sampled_from([*GOOD, "extra"]), JSON, max_size=10))
def test_any_json_object(obj):
    payload = json.dumps(obj).encode()
    try:
        out = decode("wsan/alerts/3/4", payload)
    except PayloadError:
        return
    assert set(GOOD) <= set(out)


@settings(max_examples=200, deadline=None)
@given(st.sampled_from(sorted(GOOD)), JSON)
def test_one_field_changed(field, value):
    obj = {**GOOD, field: value}
    try:
        decode("wsan/alerts/3/4", json.dumps(obj).encode())
    except PayloadError as exc:
        assert field in exc.reason or "(top level)" in exc.reason


def test_deeply_nested_json_is_refused_not_a_crash():
    deep = b"[" * 100_000 + b"]" * 100_000
    try:
        decode("wsan/alerts/3/4", deep)
    except PayloadError:
        pass
