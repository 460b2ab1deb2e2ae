"""MAVLink 2 message signing on a pymavlink ``MAVLink`` object: one setup for ground control
and the simulated vehicles.

The MAVLink signing specification (https://mavlink.io/en/guide/message_signing.html): a signed
frame carries a link id, a 48-bit timestamp in units of 10 us since 2015-01-01 00:00 UTC, and
the first 6 bytes of SHA-256(secret + header + payload + CRC + link id + timestamp). A receiver
accepts a frame when the signature matches and its timestamp is greater than the last one seen
on the same stream ``(link id, system, component)``; a stream it has not seen yet must not be
more than one minute behind the receiver's own timestamp. Unsigned frames are refused.

pymavlink implements this in ``MAVLink.check_signature``, with one flaw this module corrects:
it records a stream's timestamp *before* checking the signature, so a single forged frame with a
far-future timestamp would make every genuine frame after it look like a replay (a denial of
service from anyone who can inject a frame). :func:`enable_signing` installs a check that
verifies the signature first (in constant time) and only then applies the timestamp rule.
Frames that fail are dropped by pymavlink's parser (``BAD_DATA`` with ``robust_parsing``) and
reported to ``on_reject`` with a reason: ``"unsigned"``, ``"bad signature"`` or ``"replayed"``.
"""

from __future__ import annotations

import hashlib
import hmac
import struct
import time
import types
from collections.abc import Callable
from typing import Any

# The signing epoch, 2015-01-01 00:00:00 UTC, in Unix seconds.
SIGNING_EPOCH_S = 1420070400
# A new stream may lag the receiver's clock by at most this (the spec's one minute).
NEW_STREAM_LAG_TICKS = 60 * 100_000

RejectCallback = Callable[[str], None]


def signing_timestamp(unix_s: float | None = None) -> int:
    """The signing timestamp for a wall-clock time: 10 us units since 2015-01-01.

    >>> signing_timestamp(SIGNING_EPOCH_S + 1.5)
    150000
    """
    now = time.time() if unix_s is None else unix_s
    return int((now - SIGNING_EPOCH_S) * 100_000)


def enable_signing(
    mav: Any,
    key: bytes,
    *,
    link_id: int = 0,
    streams: dict[tuple[int, int, int], int] | None = None,
    on_reject: RejectCallback | None = None,
) -> None:
    """Sign everything ``mav`` packs and accept only correctly signed, fresh frames.

    Parameters
    ----------
    mav
        A pymavlink ``MAVLink`` object (MAVLink 2 dialect).
    key
        The 32-byte secret (:func:`logs.read_key_file`).
    link_id
        The link id written into outgoing signatures (0..255).
    streams
        The last accepted timestamp per stream. Pass one dict to every channel of a process
        so that a frame replayed on a new connection is still seen as old.
    on_reject
        Called with the reason of every refused frame.

    >>> from pymavlink.dialects.v20 import ardupilotmega as m
    >>> a, b = m.MAVLink(None, 255, 190), m.MAVLink(None, 1, 1)
    >>> enable_signing(a, bytes(32)); enable_signing(b, bytes(32))
    >>> frame = bytes(m.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3).pack(a))
    >>> [x.get_type() for x in b.parse_buffer(frame)]
    ['HEARTBEAT']
    """
    if len(key) != 32:
        raise ValueError(f"a MAVLink signing key is 32 bytes, got {len(key)}")
    if not 0 <= link_id <= 255:
        raise ValueError(f"link_id must be 0..255, got {link_id}")
    signing = mav.signing
    signing.secret_key = key
    signing.link_id = link_id
    signing.sign_outgoing = True
    signing.timestamp = max(signing.timestamp, signing_timestamp())
    if streams is not None:
        signing.stream_timestamps = streams
    # pymavlink asks this callback after a failed check too; the check reports its own
    # reason first and sets the flag so the callback does not count the frame twice.
    reported = [False]

    def report(reason: str) -> None:
        reported[0] = True
        if on_reject is not None:
            on_reject(reason)

    def unsigned(_mav: Any, _msg_id: int) -> bool:
        if reported[0]:
            reported[0] = False
        elif on_reject is not None:
            on_reject("unsigned")
        return False

    def check_signature(self: Any, msgbuf: bytearray, system: int, component: int) -> bool:
        reported[0] = False
        mac = hashlib.sha256(self.signing.secret_key + bytes(msgbuf[:-6])).digest()[:6]
        if not hmac.compare_digest(mac, bytes(msgbuf[-6:])):
            report("bad signature")
            return False
        link = msgbuf[-13]
        low, high = struct.unpack("<IH", bytes(msgbuf[-12:-6]))
        stamp = low + (high << 32)
        stream = (link, system, component)
        last = self.signing.stream_timestamps.get(stream)
        if (last is not None and stamp <= last) or (
            last is None and stamp + NEW_STREAM_LAG_TICKS < self.signing.timestamp
        ):
            report("replayed")
            return False
        self.signing.stream_timestamps[stream] = stamp
        self.signing.timestamp = max(self.signing.timestamp, stamp)
        return True

    signing.allow_unsigned_callback = unsigned
    # An instance attribute: pymavlink's decode calls self.check_signature.
    mav.check_signature = types.MethodType(check_signature, mav)


def refresh_signing_clock(mav: Any) -> None:
    """Move ``mav``'s signing timestamp up to the wall clock before sending.

    pymavlink only adds one tick per signed frame, so a long-running sender falls behind real
    time and a receiver that meets it as a new stream would refuse it as a minute late.
    """
    if mav.signing.secret_key is not None:
        mav.signing.timestamp = max(mav.signing.timestamp, signing_timestamp())
