"""The vehicle side of the MAVLink mission protocol, as an I/O-free state machine.

Source: the MAVLink mission protocol (https://mavlink.io/en/services/mission.html) and what
ArduPilot Rover 4.7 SITL does where the two differ or the spec is silent (ArduPilot's
``libraries/GCS_MAVLink/MissionItemProtocol.cpp``):

- an upload (``MISSION_COUNT``) is answered by requesting item after item, with the legacy
  ``MISSION_REQUEST`` unless ``request_int`` is set; each item is requested as soon as the
  previous one arrived;
- an item with the wrong sequence number gets ``INVALID_SEQUENCE`` and the upload goes on (the
  expected item is asked for again on the next re-request);
- the current request is repeated every second without an answer, and after 8 s without an
  accepted item the upload ends with ``OPERATION_CANCELLED``;
- a ``MISSION_COUNT`` from another system or component mid-upload gets ``DENIED``; the same
  sender may restart; downloads and clears are ``DENIED`` while an upload runs;
- more items than the store holds get ``NO_SPACE``; an unknown command ``UNSUPPORTED``; a frame
  the rover cannot fly ``UNSUPPORTED_FRAME``; a latitude or longitude off the Earth
  ``INVALID_PARAM5_X`` / ``INVALID_PARAM6_Y``; each ends the upload, as on ArduPilot;
- mission item 0 is home: whatever was uploaded there, a download returns the current home;
  the stored mission therefore always holds at least item 0.

One deliberate difference: ArduPilot writes each item into its store as it arrives, so a
cancelled upload leaves a mixture of old and new items; here the store changes only when an
upload completes (the GCS must treat a cancelled upload as failed either way).

The machine never reads a clock: every call takes ``now_s`` (the vehicle's clock, which under
SITL's speed-up runs faster than the wall, as ArduPilot's does).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from enum import Enum, IntEnum

from missions import Cmd, Frame, ItemInt, MissionType
from sitl_bridge._rover_errors import ProtocolStateError

RE_REQUEST_S = 1.0
UPLOAD_TIMEOUT_S = 8.0
# ArduPilot Rover SITL's store (measured: 655 items there); fence and rally are ours.
CAPACITY = {MissionType.MISSION: 655, MissionType.FENCE: 100, MissionType.RALLY: 20}


class MissionResult(IntEnum):
    """MAV_MISSION_RESULT (common.xml)."""

    ACCEPTED = 0
    ERROR = 1
    UNSUPPORTED_FRAME = 2
    UNSUPPORTED = 3
    NO_SPACE = 4
    INVALID = 5
    INVALID_PARAM5_X = 10
    INVALID_PARAM6_Y = 11
    INVALID_SEQUENCE = 13
    DENIED = 14
    OPERATION_CANCELLED = 15


@dataclass(frozen=True, slots=True, kw_only=True)
class Peer:
    """Who sent a message and on which of the vehicle's links."""

    link: int
    sysid: int
    compid: int


# ---- what arrives -------------------------------------------------------------------------


@dataclass(frozen=True, slots=True, kw_only=True)
class CountIn:
    src: Peer
    count: int
    mission_type: int


@dataclass(frozen=True, slots=True, kw_only=True)
class ItemIn:
    """``MISSION_ITEM_INT``, or the legacy ``MISSION_ITEM`` already converted (``legacy``)."""

    src: Peer
    item: ItemInt
    legacy: bool = False


@dataclass(frozen=True, slots=True, kw_only=True)
class RequestListIn:
    src: Peer
    mission_type: int


@dataclass(frozen=True, slots=True, kw_only=True)
class RequestIn:
    """``MISSION_REQUEST_INT`` (or legacy ``MISSION_REQUEST``: answer with ``MISSION_ITEM``)."""

    src: Peer
    seq: int
    mission_type: int
    legacy: bool = False


@dataclass(frozen=True, slots=True, kw_only=True)
class AckIn:
    src: Peer
    result: int
    mission_type: int


@dataclass(frozen=True, slots=True, kw_only=True)
class ClearAllIn:
    src: Peer
    mission_type: int


Incoming = CountIn | ItemIn | RequestListIn | RequestIn | AckIn | ClearAllIn

# ---- what goes out ------------------------------------------------------------------------


@dataclass(frozen=True, slots=True, kw_only=True)
class RequestOut:
    dst: Peer
    seq: int
    mission_type: int
    use_int: bool


@dataclass(frozen=True, slots=True, kw_only=True)
class AckOut:
    dst: Peer
    result: MissionResult
    mission_type: int


@dataclass(frozen=True, slots=True, kw_only=True)
class CountOut:
    dst: Peer
    count: int
    mission_type: int


@dataclass(frozen=True, slots=True, kw_only=True)
class ItemOut:
    dst: Peer
    item: ItemInt
    legacy: bool


@dataclass(frozen=True, slots=True, kw_only=True)
class Stored:
    """Not a message: the store of ``mission_type`` changed (the vehicle reloads it)."""

    mission_type: MissionType


Outgoing = RequestOut | AckOut | CountOut | ItemOut | Stored


class State(Enum):
    IDLE = "idle"
    RECEIVING = "receiving"


# Commands ArduPilot's AP_Mission stores for a rover (others: UNSUPPORTED).
_MISSION_COMMANDS = frozenset(
    {
        16,  # NAV_WAYPOINT
        17,  # NAV_LOITER_UNLIM
        18,  # NAV_LOITER_TURNS
        19,  # NAV_LOITER_TIME
        20,  # NAV_RETURN_TO_LAUNCH
        21,  # NAV_LAND
        22,  # NAV_TAKEOFF
        93,  # NAV_DELAY
        112,  # CONDITION_DELAY
        114,  # CONDITION_DISTANCE
        115,  # CONDITION_YAW
        177,  # DO_JUMP
        178,  # DO_CHANGE_SPEED
        179,  # DO_SET_HOME
        181,  # DO_SET_RELAY
        182,  # DO_REPEAT_RELAY
        183,  # DO_SET_SERVO
        184,  # DO_REPEAT_SERVO
        194,  # DO_SET_REVERSE
        201,  # DO_SET_ROI
        206,  # DO_SET_CAM_TRIGG_DIST
        215,  # DO_SET_RESUME_REPEAT_DIST
        216,  # DO_SPRAYER
        218,  # DO_AUX_FUNCTION
        222,  # DO_GUIDED_LIMITS
        600,  # JUMP_TAG
        601,  # DO_JUMP_TAG
    }
)
_COMMANDS = {
    MissionType.MISSION: _MISSION_COMMANDS,
    MissionType.FENCE: frozenset(
        {
            Cmd.NAV_FENCE_RETURN_POINT,
            Cmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION,
            Cmd.NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
            Cmd.NAV_FENCE_CIRCLE_INCLUSION,
            Cmd.NAV_FENCE_CIRCLE_EXCLUSION,
        }
    ),
    MissionType.RALLY: frozenset({Cmd.NAV_RALLY_POINT}),
}
_GLOBAL_FRAMES = frozenset(
    {
        Frame.GLOBAL,
        Frame.GLOBAL_RELATIVE_ALT,
        Frame.GLOBAL_TERRAIN_ALT,
        Frame.GLOBAL_INT,
        Frame.GLOBAL_RELATIVE_ALT_INT,
        Frame.GLOBAL_TERRAIN_ALT_INT,
    }
)
# Commands with a position in x/y: they need a global frame (MISSION for "no position" too).
POSITIONAL_COMMANDS = frozenset(
    {16, 17, 18, 19, 21, 22, 179, 201, 5000, 5001, 5002, 5003, 5004, 5100}
)


def check_item(item: ItemInt, mission_type: MissionType) -> MissionResult:
    """Whether the rover can store and fly ``item``, as ArduPilot's item conversion decides.

    >>> from missions import MissionItem, to_item_int
    >>> wp = to_item_int(MissionItem(command=16, lat_deg=-35.36, lon_deg=149.16), 1)
    >>> check_item(wp, MissionType.MISSION).name
    'ACCEPTED'
    >>> check_item(wp, MissionType.RALLY).name
    'UNSUPPORTED'
    """
    if item.command not in _COMMANDS[mission_type]:
        return MissionResult.UNSUPPORTED
    if item.command in POSITIONAL_COMMANDS:
        if item.frame not in _GLOBAL_FRAMES and item.frame != Frame.MISSION:
            return MissionResult.UNSUPPORTED_FRAME
        if not -900_000_000 <= item.x <= 900_000_000:
            return MissionResult.INVALID_PARAM5_X
        if not -1_800_000_000 <= item.y <= 1_800_000_000:
            return MissionResult.INVALID_PARAM6_Y
    elif item.frame not in _GLOBAL_FRAMES and item.frame != Frame.MISSION:
        return MissionResult.UNSUPPORTED_FRAME
    return MissionResult.ACCEPTED


@dataclass(slots=True)
class _Upload:
    src: Peer
    count: int
    request_i: int
    received: list[ItemInt]
    last_receive_s: float
    last_request_s: float


@dataclass(slots=True)
class _Home:
    lat_e7: int = 0
    lon_e7: int = 0
    alt_m: float = 0.0


@dataclass(slots=True)
class MissionServer:
    """The stores of MISSION, FENCE and RALLY items and the uploads in progress.

    Feed it with :meth:`on_message` for every mission-protocol message and call
    :meth:`on_timeout` regularly (ArduPilot checks at its loop rate); send what they return.

    >>> from missions import MissionItem, to_item_int
    >>> server = MissionServer()
    >>> gcs = Peer(link=0, sysid=255, compid=190)
    >>> out = server.on_message(CountIn(src=gcs, count=2, mission_type=0), now_s=0.0)
    >>> [(type(o).__name__, o.seq, o.use_int) for o in out]
    [('RequestOut', 0, False)]
    >>> server.state(MissionType.MISSION).name
    'RECEIVING'
    >>> out = server.on_timeout(now_s=8.5)
    >>> out[0].result.name, server.state(MissionType.MISSION).name
    ('OPERATION_CANCELLED', 'IDLE')
    """

    request_int: bool = False
    capacity: dict[MissionType, int] = field(default_factory=lambda: dict(CAPACITY))
    _stores: dict[MissionType, list[ItemInt]] = field(default_factory=dict)
    _uploads: dict[MissionType, _Upload] = field(default_factory=dict)
    _home: _Home = field(default_factory=_Home)

    # ---- the store ---------------------------------------------------------------------

    def set_home(self, *, lat_e7: int, lon_e7: int, alt_m: float) -> None:
        """Home is mission item 0, as on ArduPilot."""
        self._home = _Home(lat_e7=lat_e7, lon_e7=lon_e7, alt_m=alt_m)

    def items(self, mission_type: MissionType) -> list[ItemInt]:
        """The stored items, item 0 of a MISSION being home."""
        if mission_type == MissionType.MISSION:
            rest = self._stores.get(mission_type, [])[1:]
            return [self._home_item(), *rest]
        return list(self._stores.get(mission_type, []))

    def count(self, mission_type: MissionType) -> int:
        return len(self.items(mission_type))

    def state(self, mission_type: MissionType) -> State:
        return State.RECEIVING if mission_type in self._uploads else State.IDLE

    def _home_item(self) -> ItemInt:
        return ItemInt(
            seq=0,
            frame=int(Frame.GLOBAL),
            command=int(Cmd.NAV_WAYPOINT),
            current=0,
            autocontinue=1,
            param1=0.0,
            param2=0.0,
            param3=0.0,
            param4=0.0,
            x=self._home.lat_e7,
            y=self._home.lon_e7,
            z=self._home.alt_m,
            mission_type=int(MissionType.MISSION),
        )

    # ---- the protocol -------------------------------------------------------------------

    def on_message(self, msg: Incoming, *, now_s: float) -> list[Outgoing]:
        """Handle one mission-protocol message; return what to send (and ``Stored`` events)."""
        try:
            mission_type = MissionType(
                msg.item.mission_type if isinstance(msg, ItemIn) else msg.mission_type
            )
        except ValueError:
            return [AckOut(dst=msg.src, result=MissionResult.UNSUPPORTED, mission_type=_mt(msg))]
        if isinstance(msg, CountIn):
            return self._on_count(msg, mission_type, now_s)
        if isinstance(msg, ItemIn):
            return self._on_item(msg, mission_type, now_s)
        if isinstance(msg, RequestListIn):
            if mission_type in self._uploads:
                return [AckOut(dst=msg.src, result=MissionResult.DENIED, mission_type=mission_type)]
            return [
                CountOut(dst=msg.src, count=self.count(mission_type), mission_type=mission_type)
            ]
        if isinstance(msg, RequestIn):
            return self._on_request(msg, mission_type)
        if isinstance(msg, ClearAllIn):
            if mission_type in self._uploads:
                return [AckOut(dst=msg.src, result=MissionResult.DENIED, mission_type=mission_type)]
            self._stores[mission_type] = []
            return [
                AckOut(dst=msg.src, result=MissionResult.ACCEPTED, mission_type=mission_type),
                Stored(mission_type=mission_type),
            ]
        # A MISSION_ACK ends a download on the GCS side; the vehicle keeps no download state.
        return []

    def on_timeout(self, *, now_s: float) -> list[Outgoing]:
        """Re-request a lost item after 1 s; cancel an upload after 8 s of silence."""
        out: list[Outgoing] = []
        for mission_type, up in list(self._uploads.items()):
            if now_s - up.last_receive_s > UPLOAD_TIMEOUT_S:
                del self._uploads[mission_type]
                out.append(
                    AckOut(
                        dst=up.src,
                        result=MissionResult.OPERATION_CANCELLED,
                        mission_type=mission_type,
                    )
                )
            elif now_s - up.last_request_s > RE_REQUEST_S:
                up.last_request_s = now_s
                out.append(self._request(up, mission_type))
        return out

    def _request(self, up: _Upload, mission_type: MissionType) -> RequestOut:
        return RequestOut(
            dst=up.src, seq=up.request_i, mission_type=mission_type, use_int=self.request_int
        )

    def _on_count(self, msg: CountIn, mission_type: MissionType, now_s: float) -> list[Outgoing]:
        up = self._uploads.get(mission_type)
        if up is not None:
            if (up.src.sysid, up.src.compid) != (msg.src.sysid, msg.src.compid):
                return [AckOut(dst=msg.src, result=MissionResult.DENIED, mission_type=mission_type)]
            # The uploader starts again (its count may have changed).
            del self._uploads[mission_type]
        if msg.count > self.capacity[mission_type]:
            return [AckOut(dst=msg.src, result=MissionResult.NO_SPACE, mission_type=mission_type)]
        if msg.count == 0:
            self._stores[mission_type] = []
            return [
                AckOut(dst=msg.src, result=MissionResult.ACCEPTED, mission_type=mission_type),
                Stored(mission_type=mission_type),
            ]
        up = _Upload(
            src=msg.src,
            count=msg.count,
            request_i=0,
            received=[],
            last_receive_s=now_s,
            last_request_s=now_s,
        )
        self._uploads[mission_type] = up
        return [self._request(up, mission_type)]

    def _on_item(self, msg: ItemIn, mission_type: MissionType, now_s: float) -> list[Outgoing]:
        up = self._uploads.get(mission_type)
        if up is None:
            # Not uploading: a late duplicate, or an item nobody asked for.
            return [AckOut(dst=msg.src, result=MissionResult.ERROR, mission_type=mission_type)]
        if msg.item.seq != up.request_i:
            return [
                AckOut(
                    dst=msg.src, result=MissionResult.INVALID_SEQUENCE, mission_type=mission_type
                )
            ]
        if (msg.src.sysid, msg.src.compid) != (up.src.sysid, up.src.compid):
            return [AckOut(dst=msg.src, result=MissionResult.DENIED, mission_type=mission_type)]
        result = check_item(msg.item, mission_type)
        if result != MissionResult.ACCEPTED:
            del self._uploads[mission_type]
            return [AckOut(dst=msg.src, result=result, mission_type=mission_type)]
        up.received.append(msg.item)
        up.last_receive_s = now_s
        up.request_i += 1
        if up.request_i < up.count:
            up.last_request_s = now_s
            return [self._request(up, mission_type)]
        self._complete(mission_type)
        return [
            AckOut(dst=up.src, result=MissionResult.ACCEPTED, mission_type=mission_type),
            Stored(mission_type=mission_type),
        ]

    def _complete(self, mission_type: MissionType) -> None:
        up = self._uploads.pop(mission_type, None)
        if up is None or len(up.received) != up.count:
            raise ProtocolStateError(state=self.state(mission_type).name, operation="complete")
        # current=0 everywhere: the vehicle, not the file, says which item runs.
        self._stores[mission_type] = [_with(it, current=0) for it in up.received]

    def _on_request(self, msg: RequestIn, mission_type: MissionType) -> list[Outgoing]:
        if mission_type in self._uploads:
            return [AckOut(dst=msg.src, result=MissionResult.DENIED, mission_type=mission_type)]
        items = self.items(mission_type)
        if not 0 <= msg.seq < len(items):
            # ArduPilot tells the GCS the real size first, then refuses.
            return [
                CountOut(dst=msg.src, count=len(items), mission_type=mission_type),
                AckOut(
                    dst=msg.src, result=MissionResult.INVALID_SEQUENCE, mission_type=mission_type
                ),
            ]
        return [ItemOut(dst=msg.src, item=_with(items[msg.seq], seq=msg.seq), legacy=msg.legacy)]


def _mt(msg: Incoming) -> int:
    return msg.item.mission_type if isinstance(msg, ItemIn) else msg.mission_type


def _with(item: ItemInt, **changes: int) -> ItemInt:
    return replace(item, **changes)
