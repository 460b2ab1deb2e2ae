"""Per-node alert authentication: ground control's check of the HMAC-SHA256 in an alert's
``signature`` field.

The wire format (the canonical JSON the MAC covers, the keys file) lives in ``logs``
(:mod:`logs._alert_keys`), shared with the sensor side that signs: a key whose id is a cell,
``"x,y"``, signs only that node's alerts; any other id is a key shared by every node that holds
it.
"""

from __future__ import annotations

import hmac
from collections.abc import Mapping
from typing import Any

from logs import KeyFileError, alert_mac, read_alert_keys, sign_alert
from logs._alert_keys import CELL_KEY_ID

__all__ = ["NodeKeys", "sign_alert"]


class NodeKeys:
    """Checks alert signatures; an instance is an ``AlertIntake`` verifier.

    >>> a = sign_alert({"version": 1, "x": 3, "y": 4}, key_id="3,4", secret=bytes(32))
    >>> NodeKeys({"3,4": bytes(32)})(a) is None
    True
    >>> NodeKeys({"3,4": bytes(32)})({**a, "x": 5})
    'key 3,4 signs only the node at 3,4, not 5,4'
    """

    def __init__(self, keys: Mapping[str, bytes]) -> None:
        self.keys = dict(keys)

    @classmethod
    def from_file(cls, path: str) -> NodeKeys:
        """Read a keys file (:func:`logs.read_alert_keys`); ``ValueError`` names what is wrong
        with it."""
        try:
            return cls(read_alert_keys(path))
        except KeyFileError as exc:
            raise ValueError(f"alert keys {exc}") from None

    def __call__(self, obj: Mapping[str, Any]) -> str | None:
        signature = obj.get("signature")
        if not isinstance(signature, Mapping):
            return "the alert is not signed and this site requires signed alerts"
        key_id = str(signature.get("key_id"))
        secret = self.keys.get(key_id)
        if secret is None:
            return f"unknown key {key_id!r}"
        bound = CELL_KEY_ID.match(key_id)
        if bound and (int(bound[1]), int(bound[2])) != (obj.get("x"), obj.get("y")):
            return (
                f"key {key_id} signs only the node at {key_id}, not {obj.get('x')},{obj.get('y')}"
            )
        want = alert_mac(obj, secret)
        if not hmac.compare_digest(want, str(signature.get("mac"))):
            return "bad signature"
        return None
