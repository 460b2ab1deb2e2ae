"""Per-node alert authentication: an HMAC-SHA256 in the alert's ``signature`` field.

A forged alert could send a vehicle into a trap, so a site may require every alert to be signed
with a key ground control knows. The MAC covers the alert without its ``signature`` field, in
canonical JSON (keys sorted, no spaces: ``json.dumps(obj, sort_keys=True, separators=(",",
":"))``), so it covers the cell, the stamp and the sequence number; a replayed signed alert is
then refused as stale or duplicate like any other.

The keys file is JSON: ``{"<key_id>": "<64 hex characters>", ...}``. A key whose id is a cell,
``"x,y"``, signs only that node's alerts; any other id (``"site"``, ``"cluster-3"``) is a key
shared by every node that holds it.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

_HEX64 = re.compile(r"^[0-9a-fA-F]{64}$")
_CELL_ID = re.compile(r"^(\d+),(\d+)$")


def canonical(obj: Mapping[str, Any]) -> bytes:
    """The bytes a signature covers: the alert without ``signature``, in canonical JSON."""
    body = {k: v for k, v in obj.items() if k != "signature"}
    return json.dumps(body, sort_keys=True, separators=(",", ":"), allow_nan=False).encode()


def sign_alert(obj: Mapping[str, Any], *, key_id: str, secret: bytes) -> dict[str, Any]:
    """The alert with its ``signature`` (what a sensor node sends).

    >>> a = sign_alert({"version": 1, "x": 3, "y": 4}, key_id="3,4", secret=bytes(32))
    >>> NodeKeys({"3,4": bytes(32)})(a) is None
    True
    >>> NodeKeys({"3,4": bytes(32)})({**a, "x": 5})
    'key 3,4 signs only the node at 3,4, not 5,4'
    """
    mac = hmac.new(secret, canonical(obj), hashlib.sha256).hexdigest()
    return {**obj, "signature": {"key_id": key_id, "mac": mac}}


class NodeKeys:
    """Checks alert signatures; an instance is an ``AlertIntake`` verifier."""

    def __init__(self, keys: Mapping[str, bytes]) -> None:
        self.keys = dict(keys)

    @classmethod
    def from_file(cls, path: str) -> NodeKeys:
        """Read a keys file; ``ValueError`` names what is wrong with it."""
        try:
            raw = json.loads(Path(path).read_text(encoding="utf-8"))
        except json.JSONDecodeError as exc:
            raise ValueError(f"alert keys {path}: not JSON ({exc})") from None
        if not isinstance(raw, dict) or not raw:
            raise ValueError(f"alert keys {path}: expected an object of key id -> 64 hex")
        keys = {}
        for key_id, secret in raw.items():
            if not isinstance(secret, str) or not _HEX64.match(secret):
                raise ValueError(f"alert keys {path}: key {key_id!r} is not 64 hex characters")
            keys[str(key_id)] = bytes.fromhex(secret)
        return cls(keys)

    def __call__(self, obj: Mapping[str, Any]) -> str | None:
        signature = obj.get("signature")
        if not isinstance(signature, Mapping):
            return "the alert is not signed and this site requires signed alerts"
        key_id = str(signature.get("key_id"))
        secret = self.keys.get(key_id)
        if secret is None:
            return f"unknown key {key_id!r}"
        bound = _CELL_ID.match(key_id)
        if bound and (int(bound[1]), int(bound[2])) != (obj.get("x"), obj.get("y")):
            return (
                f"key {key_id} signs only the node at {key_id}, not {obj.get('x')},{obj.get('y')}"
            )
        want = hmac.new(secret, canonical(obj), hashlib.sha256).hexdigest()
        if not hmac.compare_digest(want, str(signature.get("mac"))):
            return "bad signature"
        return None
