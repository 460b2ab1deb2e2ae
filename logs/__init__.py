"""The wire layer and the record: Zenoh configuration and payload schemas, MCAP recording,
inspection and replay.

``logs`` depends on nothing but the wire formats, so every other package may use its catalogue
of keys and schemas.
"""

from logs._clock import SimClock
from logs._errors import KeyFileError, LogError, PayloadError, RecordingError
from logs._keys import KEY_BYTES, generate_key_file, read_key_file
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
    "KEY_BYTES",
    "MAX_PAYLOAD_BYTES",
    "PREFIX",
    "KeyFileError",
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
    "generate_key_file",
    "key",
    "make_config",
    "open_session",
    "options_from_args",
    "read_key_file",
    "schema_for",
    "suffix_of",
]
