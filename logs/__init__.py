"""The wire layer and the record: Zenoh configuration and payload schemas, MCAP recording,
inspection and replay.

``logs`` depends on nothing but the wire formats, so every other package may use its catalogue
of keys and schemas.
"""

from logs._alert_keys import AlertSigner, alert_mac, canonical, read_alert_keys, sign_alert
from logs._clock import SimClock
from logs._errors import KeyFileError, LogError, PayloadError, RecordingError
from logs._inspect import LogInfo, TimelineEvent, cat, export_tlog, info, message_count
from logs._keys import KEY_BYTES, generate_key_file, read_key_file
from logs._live import FoxgloveLive
from logs._mavlink_decode import DecodedFrame, MavlinkStream
from logs._mavlink_signing import enable_signing, refresh_signing_clock, signing_timestamp
from logs._read import ChannelInfo, RecordedMessage, ordered_messages, read_messages
from logs._record_process import Capture, RecordingReport, record, recording_metadata
from logs._recorder import ChannelSpec, Recorder
from logs._recover import RecoverResult, recover
from logs._replay import ReplayReport, replay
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
    "AlertSigner",
    "Capture",
    "ChannelInfo",
    "ChannelSpec",
    "DecodedFrame",
    "FoxgloveLive",
    "KeyFileError",
    "LogError",
    "LogInfo",
    "MavlinkStream",
    "PayloadError",
    "PayloadSchema",
    "RecordedMessage",
    "Recorder",
    "RecordingError",
    "RecordingReport",
    "RecoverResult",
    "ReplayReport",
    "SimClock",
    "TimelineEvent",
    "ZenohOptions",
    "add_zenoh_arguments",
    "alert_mac",
    "canonical",
    "cat",
    "catalogue",
    "check_site",
    "config_json",
    "decode",
    "enable_signing",
    "encode",
    "export_tlog",
    "free_tcp_endpoint",
    "generate_key_file",
    "info",
    "key",
    "make_config",
    "message_count",
    "open_session",
    "options_from_args",
    "ordered_messages",
    "read_alert_keys",
    "read_key_file",
    "read_messages",
    "record",
    "recording_metadata",
    "recover",
    "refresh_signing_clock",
    "replay",
    "schema_for",
    "sign_alert",
    "signing_timestamp",
    "suffix_of",
]
