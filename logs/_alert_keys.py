"""Per-node alert keys on the wire: the MAC a sensor node puts in its alert's ``signature``
field, and the keys file that both the nodes (the simulator, a gateway) and ground control read.

The MAC is HMAC-SHA256 (RFC 2104, FIPS 198-1) over the alert without its ``signature`` field, in
canonical JSON (keys sorted, no spaces: ``json.dumps(obj, sort_keys=True, separators=(",",
":"))``), so it covers the cell, the stamp and the sequence number; a replayed signed alert is
then refused as stale or duplicate like any other.

The keys file is JSON: ``{"<key_id>": "<64 hex characters>", ...}``. A key whose id is a cell,
``"x,y"``, signs only that node's alerts; any other id (``"site"``, ``"cluster-3"``) is a key
shared by every node that holds it. Like a MAVLink key file, it must be readable by its owner
only (mode 0600).
"""

from __future__ import annotations

import hashlib
import hmac
import json
import re
import stat
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from logs._errors import KeyFileError

_HEX64 = re.compile(r"^[0-9a-fA-F]{64}$")
CELL_KEY_ID = re.compile(r"^(\d+),(\d+)$")


def canonical(obj: Mapping[str, Any]) -> bytes:
    """The bytes a signature covers: the alert without ``signature``, in canonical JSON.

    >>> canonical({"y": 1, "x": 2, "signature": {"key_id": "site"}})
    b'{"x":2,"y":1}'
    """
    body = {k: v for k, v in obj.items() if k != "signature"}
    return json.dumps(body, sort_keys=True, separators=(",", ":"), allow_nan=False).encode()


def alert_mac(obj: Mapping[str, Any], secret: bytes) -> str:
    """The hex HMAC-SHA256 of ``canonical(obj)`` under ``secret``."""
    return hmac.new(secret, canonical(obj), hashlib.sha256).hexdigest()


def sign_alert(obj: Mapping[str, Any], *, key_id: str, secret: bytes) -> dict[str, Any]:
    """The alert with its ``signature`` (what a sensor node sends).

    >>> sign_alert({"x": 3, "y": 4}, key_id="3,4", secret=bytes(32))["signature"]["key_id"]
    '3,4'
    """
    return {**obj, "signature": {"key_id": key_id, "mac": alert_mac(obj, secret)}}


def read_alert_keys(path: str | Path) -> dict[str, bytes]:
    """The keys of an alert keys file, by key id.

    Raises
    ------
    KeyFileError
        When the file is missing, readable by others, not JSON, empty, or holds a key that is
        not 64 hex digits.
    """
    p = Path(path)
    try:
        mode = p.stat().st_mode
        raw = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise KeyFileError(path=str(p), reason="no such file") from None
    except json.JSONDecodeError as exc:
        raise KeyFileError(path=str(p), reason=f"not JSON ({exc})") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise KeyFileError(path=str(p), reason=f"cannot read: {exc}") from None
    if not isinstance(raw, dict) or not raw:
        raise KeyFileError(path=str(p), reason="expected an object of key id -> 64 hex")
    keys = {}
    for key_id, secret in raw.items():
        if not isinstance(secret, str) or not _HEX64.match(secret):
            raise KeyFileError(path=str(p), reason=f"key {key_id!r} is not 64 hex characters")
        keys[str(key_id)] = bytes.fromhex(secret)
    # Checked last: a malformed file is reported as such whatever its mode.
    if mode & (stat.S_IRWXG | stat.S_IRWXO):
        raise KeyFileError(
            path=str(p), reason=f"mode {stat.S_IMODE(mode):o} lets others read it; chmod 600"
        )
    return keys


class AlertSigner:
    """Signs each node's alerts with its own key (id ``"x,y"``) or, failing that, with the
    first shared key in the file; a node with neither sends its alerts unsigned (a node not
    provisioned: ground control with keys will refuse it, which is what it should see).

    >>> signer = AlertSigner({"site": bytes(32)})
    >>> signer({"x": 1, "y": 2})["signature"]["key_id"]
    'site'
    """

    def __init__(self, keys: Mapping[str, bytes]) -> None:
        self._cells = {}
        self._shared: tuple[str, bytes] | None = None
        for key_id, secret in keys.items():
            bound = CELL_KEY_ID.match(key_id)
            if bound:
                self._cells[(int(bound[1]), int(bound[2]))] = (key_id, secret)
            elif self._shared is None:
                self._shared = (key_id, secret)

    def __call__(self, alert: Mapping[str, Any]) -> dict[str, Any]:
        found = self._cells.get((int(alert["x"]), int(alert["y"]))) or self._shared
        if found is None:
            return dict(alert)
        return sign_alert(alert, key_id=found[0], secret=found[1])
