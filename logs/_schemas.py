"""The catalogue of Zenoh payloads: which key carries which JSON Schema.

Every JSON payload Fireline publishes has a schema here, a ``version`` field, and is validated on
receipt with :func:`decode`. The recorder writes each key to its own MCAP channel with the
schema that matches it (schema encoding ``jsonschema``), so Foxglove can show it.

Each area of the system keeps its payloads in its own module (``_schemas_wsan``, ...); this
module only collects them and matches keys.
"""

from __future__ import annotations

import fnmatch
import json
from dataclasses import dataclass
from functools import cache
from typing import Any

from logs._errors import PayloadError

# Refuse absurd payloads before parsing: the largest legitimate one (a 1000 x 1000 world's
# burning front) is well under this.
MAX_PAYLOAD_BYTES = 8 * 1024 * 1024


@dataclass(frozen=True, slots=True, kw_only=True)
class PayloadSchema:
    """A JSON payload: its name (the MCAP schema name), key pattern and JSON Schema.

    ``pattern`` is matched against the key after ``fireline/<site>/`` with ``*`` standing for
    one chunk (``wsan/alerts/*/*``).
    """

    name: str
    pattern: str
    schema: dict[str, Any]

    def matches(self, suffix: str) -> bool:
        parts, want = suffix.split("/"), self.pattern.split("/")
        # A whole-chunk ``*`` or an equal literal settles a chunk without fnmatch: this runs for
        # every alert of a fire front.
        return len(parts) == len(want) and all(
            w == "*" or p == w or fnmatch.fnmatchcase(p, w)
            for p, w in zip(parts, want, strict=True)
        )


@cache
def catalogue() -> tuple[PayloadSchema, ...]:
    from logs import _schemas_gcs, _schemas_sim, _schemas_wsan

    return (*_schemas_wsan.SCHEMAS, *_schemas_sim.SCHEMAS, *_schemas_gcs.SCHEMAS)


def schema_for(suffix: str) -> PayloadSchema | None:
    """The schema of the payloads on a key (given after ``fireline/<site>/``), if it has one."""
    for entry in catalogue():
        if entry.matches(suffix):
            return entry
    return None


@cache
def _validator(name: str) -> Any:
    import jsonschema

    entry = next(e for e in catalogue() if e.name == name)
    cls = jsonschema.validators.validator_for(entry.schema)
    cls.check_schema(entry.schema)
    return cls(entry.schema)


@cache
def _fast_validator(name: str) -> Any:
    import jsonschema_rs

    return jsonschema_rs.validator_for(next(e for e in catalogue() if e.name == name).schema)


def _fast_ok(name: str, obj: Any) -> bool:
    """jsonschema-rs's verdict, or False when it cannot read the value (NaN, a huge integer)."""
    try:
        return bool(_fast_validator(name).is_valid(obj))
    except (ValueError, OverflowError):
        return False


def decode(suffix: str, payload: bytes) -> dict[str, Any]:
    """Parse and validate a payload received on ``suffix``.

    Raises
    ------
    PayloadError
        When the key has no schema, the bytes are not JSON, or the JSON breaks the schema; the
        reason names the field.
    """
    entry = schema_for(suffix)
    if entry is None:
        raise PayloadError(key=suffix, reason="no schema is registered for this key")
    if len(payload) > MAX_PAYLOAD_BYTES:
        raise PayloadError(key=suffix, reason=f"{len(payload)} bytes exceeds {MAX_PAYLOAD_BYTES}")
    try:
        obj = json.loads(payload)
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise PayloadError(key=suffix, reason=f"not JSON: {exc}") from None
    if _fast_ok(entry.name, obj):
        # jsonschema-rs (under 1 us an alert, against about 70 us for python-jsonschema: a
        # fire front offers thousands a second, and a forest's incident lists are large).
        # A payload it refuses goes on to python-jsonschema, whose message names the field; on
        # a corner where the two disagree (tests/logs/test_schemas_agree.py looks for one),
        # python-jsonschema has the last word only on what it refuses.
        out_fast: dict[str, Any] = obj
        return out_fast
    errors = sorted(_validator(entry.name).iter_errors(obj), key=lambda e: list(e.path))
    if errors:
        first = errors[0]
        where = "/".join(str(p) for p in first.path) or "(top level)"
        raise PayloadError(key=suffix, reason=f"{where}: {first.message}")
    out: dict[str, Any] = obj
    return out


def encode(suffix: str, obj: dict[str, Any], *, validate: bool = True) -> bytes:
    """Serialise a payload for ``suffix``, checking it against its schema first."""
    data = json.dumps(obj, separators=(",", ":"), allow_nan=False).encode()
    if validate:
        decode(suffix, data)
    return data
