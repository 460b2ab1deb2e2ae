"""The wire layer and the record: Zenoh configuration and payload schemas, MCAP recording,
inspection and replay.

``logs`` depends on nothing but the wire formats, so every other package may use its catalogue
of keys and schemas.
"""

from logs._clock import SimClock
from logs._errors import LogError, PayloadError, RecordingError
from logs._schemas import MAX_PAYLOAD_BYTES, PayloadSchema, catalogue, decode, encode, schema_for
from logs._zenoh import (
    DEFAULT_ENDPOINT,
    DEFAULT_PORT,
    DEFAULT_SITE,
    PREFIX,
    ZenohOptions,
    add_zenoh_arguments,
    check_site,
    config_json,
    free_tcp_endpoint,
    key,
    make_config,
    open_session,
    options_from_args,
    suffix_of,
)

__all__ = [
    "DEFAULT_ENDPOINT",
    "DEFAULT_PORT",
    "DEFAULT_SITE",
    "MAX_PAYLOAD_BYTES",
    "PREFIX",
    "LogError",
    "PayloadError",
    "PayloadSchema",
    "RecordingError",
    "SimClock",
    "ZenohOptions",
    "add_zenoh_arguments",
    "catalogue",
    "check_site",
    "config_json",
    "decode",
    "encode",
    "free_tcp_endpoint",
    "key",
    "make_config",
    "open_session",
    "options_from_args",
    "schema_for",
    "suffix_of",
]
