"""Connection strings, as MAVProxy and pymavlink spell them.

``tcp:HOST:PORT`` connects to a vehicle listening on TCP (ArduPilot SITL: 5760 + 10 i);
``udp:HOST:PORT`` and ``udpin:HOST:PORT`` listen for a vehicle that sends to that port;
``udpout:HOST:PORT`` sends to a vehicle listening there; ``serial:DEVICE[:BAUD]`` (or a bare
``/dev/...`` path) opens a serial port, 57600 baud unless given.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from gcs._errors import LinkError

Kind = Literal["tcp", "udpin", "udpout", "serial"]
DEFAULT_BAUD = 57600


@dataclass(frozen=True, slots=True, kw_only=True)
class Connection:
    """A parsed connection string. ``host``/``port`` for sockets, ``device``/``baud`` for
    serial."""

    text: str
    kind: Kind
    host: str = ""
    port: int = 0
    device: str = ""
    baud: int = DEFAULT_BAUD


def parse_connection(text: str) -> Connection:
    """Parse a connection string; :class:`LinkError` names what is wrong with it.

    >>> parse_connection("tcp:127.0.0.1:5760").port
    5760
    >>> parse_connection("udp:127.0.0.1:14550").kind
    'udpin'
    >>> parse_connection("/dev/ttyUSB0:115200").baud
    115200
    """
    scheme, _, rest = text.partition(":")
    if text.startswith("/dev/") or scheme == "serial":
        device, baud = (rest if scheme == "serial" else text), DEFAULT_BAUD
        head, sep, tail = device.rpartition(":")
        if sep and tail.isdigit():
            device, baud = head, int(tail)
        if not device:
            raise LinkError(connection=text, reason="no serial device given")
        return Connection(text=text, kind="serial", device=device, baud=baud)
    kinds: dict[str, Kind] = {"tcp": "tcp", "udp": "udpin", "udpin": "udpin", "udpout": "udpout"}
    if scheme not in kinds:
        raise LinkError(
            connection=text,
            reason="expected tcp:HOST:PORT, udp:/udpin:/udpout:HOST:PORT or serial:DEVICE[:BAUD]",
        )
    host, sep, port_text = rest.rpartition(":")
    if not sep or not host or not port_text.isdigit() or not 0 < int(port_text) < 65536:
        raise LinkError(connection=text, reason="expected HOST:PORT with a port in 1..65535")
    return Connection(text=text, kind=kinds[scheme], host=host, port=int(port_text))
