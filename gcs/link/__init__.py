"""The MAVLink vehicle link: transports, the mission protocol client, commands, tracking.

``connect("tcp:127.0.0.1:5760")`` opens a :class:`MavlinkVehicle` (a
:class:`gcs.VehicleControl`); the mission protocol machines (:class:`Upload`,
:class:`Download`, :class:`Clear`, :class:`SetCurrent`) are usable on their own, without I/O.
"""

from gcs.link._codec import GCS_COMPONENT_ID, GCS_SYSTEM_ID
from gcs.link._connection import Connection, parse_connection
from gcs.link._frames import RawFrame
from gcs.link._link import FakeLink, Link, MavlinkLink, Tap
from gcs.link._mavsdk import MavsdkMissionRaw, mavsdk_url
from gcs.link._messages import (
    GotAck,
    GotCount,
    GotCurrent,
    GotItem,
    GotRequest,
    Incoming,
    MissionResult,
    Outgoing,
    SendAck,
    SendClearAll,
    SendCount,
    SendItem,
    SendRequest,
    SendRequestList,
    SendSetCurrent,
)
from gcs.link._mirror import ZenohMirror, vehicle_payload
from gcs.link._mission_protocol import Clear, Download, Phase, SetCurrent, Transfer, Upload
from gcs.link._modes import ROVER_MODES, mode_name, mode_number
from gcs.link._rtt import RttEstimator, RttStats
from gcs.link._sequence import ResponseReport, last_driven, respond_to_fire
from gcs.link._vehicle_link import (
    FrameCallback,
    MavlinkVehicle,
    compare_items,
    connect,
)

__all__ = [
    "GCS_COMPONENT_ID",
    "GCS_SYSTEM_ID",
    "ROVER_MODES",
    "Clear",
    "Connection",
    "Download",
    "FakeLink",
    "FrameCallback",
    "GotAck",
    "GotCount",
    "GotCurrent",
    "GotItem",
    "GotRequest",
    "Incoming",
    "Link",
    "MavlinkLink",
    "MavlinkVehicle",
    "MavsdkMissionRaw",
    "MissionResult",
    "Outgoing",
    "Phase",
    "RawFrame",
    "ResponseReport",
    "RttEstimator",
    "RttStats",
    "SendAck",
    "SendClearAll",
    "SendCount",
    "SendItem",
    "SendRequest",
    "SendRequestList",
    "SendSetCurrent",
    "SetCurrent",
    "Tap",
    "Transfer",
    "Upload",
    "ZenohMirror",
    "compare_items",
    "connect",
    "last_driven",
    "mavsdk_url",
    "mode_name",
    "mode_number",
    "parse_connection",
    "respond_to_fire",
    "vehicle_payload",
]
