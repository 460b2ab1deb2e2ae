"""The ground-control process: alerts in, decisions, missions out, vehicles watched.

One event loop, one :class:`asyncio.TaskGroup`. Zenoh delivers samples and queries on its own
threads; each callback only hands the object to the loop (``loop.call_soon_threadsafe``), so
all state is the loop's and no thread shares it. Planning is pure and CPU-bound: a decision
round plans on a worker thread (``asyncio.to_thread``) over frozen grids and checks, back on
the loop, that what it decided still holds; ``decision_lock`` keeps a round and an operator
command that changes assignments from interleaving across those awaits.

Tasks: alert intake, the decision loop (woken by any change, and once a second for the
timers), the operator queryables under ``gcs/cmd/``, one link task per vehicle (open, watch its
events, reopen with back-off), and one short task per upload or pump command. A vehicle's
failure is caught in its own task and becomes an incident state with a reason; nothing a
vehicle or a payload does ends the process.
"""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import json
import logging
import math
import time
from collections import deque
from collections.abc import AsyncIterator, Callable, Sequence
from contextlib import AbstractAsyncContextManager, AsyncExitStack
from dataclasses import dataclass, field
from typing import Any

from gcs._alerts import (
    MAX_AGE_S,
    MAX_SKEW_S,
    Alert,
    AlertInbox,
    AlertIntake,
    Refused,
    Rejection,
    Verifier,
)
from gcs._dispatch import (
    NEAR_FIRE_COST,
    AssignmentRule,
    Busy,
    FireMap,
    NoApproach,
    approach_or_reason,
    dispatch,
    nearest_by_path_cost,
    region_labels,
    spacing_cells,
    vehicles_wanted,
)
from gcs._errors import GcsError, OperatorError
from gcs._fire_mission import (
    MissionBuilder,
    PlannedMission,
    fire_response_builder,
    turning_points,
)
from gcs._incidents import (
    ALERT_REACH_CELLS,
    LIVE,
    WITH_VEHICLE,
    Incident,
    IncidentBook,
    IncidentState,
)
from gcs._replan import cell_ahead, path_cut, progress_index, reported_cell, reports_blocked
from gcs._state import SavedState, StateWriter, load_state, save_state
from gcs._vehicle import ItemReached, StateChanged, StatusText, VehicleControl, VehicleState
from gcs._watchdog import LoopWatchdog
from logs import PayloadError, ZenohOptions, encode, key, open_session, suffix_of
from missions import (
    Cmd,
    Frame,
    MissionError,
    MissionItem,
    MissionType,
    cell_to_latlon,
    latlon_to_cell,
)
from planners import PLANNERS, Grid, Path, PlanningError, UnsupportedGridError, plan

log = logging.getLogger("gcs")
Cell = tuple[int, int]
VehicleFactory = Callable[[str], AbstractAsyncContextManager[VehicleControl]]
"""Opens the link named by a connection string (``tcp:127.0.0.1:5760``) as a context manager.
The CLI passes ``gcs.link``'s; tests pass an in-process vehicle."""

S = IncidentState
# Alerts checked between two turns of the loop (a few milliseconds of work).
INTAKE_SLICE = 500
# How long the intake waits, after filing a new fire, for the decision round that answers it
# (seconds): the round runs first; a round that cannot (an operator command holds the lock)
# does not hold the alerts up for longer.
URGENT_WAIT_S = 1.0
# A large incident list goes out at most this often (seconds): a fire front changes it with
# every alert, and at forest scale each copy is hundreds of kilobytes for every receiver to
# check. A list under INCIDENTS_BIG_BYTES goes out on every change, so a watcher sees every state.
INCIDENTS_MIN_S = 0.2
INCIDENTS_BIG_BYTES = 64 * 1024
# And a large one no faster than this many bytes a second: at 50,000 burning cells the list is a
# megabyte, and each copy costs every receiver (simulator, drill, recorder) ~0.1 s to check.
INCIDENTS_BYTES_PER_S = 1024 * 1024
# The interpreter's GIL switch interval for a ground-control process (seconds; Python's default
# is 0.005): the planning thread's searches release the GIL, and between two of them it waits
# for the loop to hand the GIL back. At 1 ms a decision's round to upload went from 16.1-17.8 ms
# to 13.6-14.8 at the median and 26.2-47.3 to 24.6-27.8 ms at p99 with the loop busy half the
# time (benchmarks/decision_path.py --loop-load 0.5 --switch-interval S, three alternated
# pairs). Set by the process that runs ground control (``fireline gcs``, the drill lab), not by
# this module: it is global.
SWITCH_INTERVAL_S = 0.001
# A path cut more than this many cells ahead of the vehicle is replanned only once the vehicle
# is that close: the fire that cut it is still spreading (at forest scale it cut the last cells
# of every path to a growing fire with each alert burst, and each replan is a new mission
# upload: the drill lab's links filled with cancelled uploads).
REPLAN_AHEAD_CELLS = 25
# A vehicle's state whose link, mode, mission progress and assignment are unchanged goes out at
# most this often (seconds): its position alone changes with every telemetry message.
VEHICLE_PUBLISH_S = 0.2
# The state file is written at once when an assignment changes, otherwise at most this often
# (seconds): see GroundControl._save_soon.
SAVE_EVERY_S = 1.0
VERBS = ("status", "incidents", "vehicles", "dispatch", "recall", "hold", "resume", "replan",
         "planner")  # fmt: skip


@dataclass(frozen=True, slots=True, kw_only=True)
class GcsConfig:
    """Everything ``fireline gcs`` is told. ``grid`` carries the georeference."""

    grid: Grid
    connections: tuple[str, ...]
    zenoh: ZenohOptions = field(default_factory=ZenohOptions)
    planner: str = "auto"
    state_file: str | None = None
    extinguish_s: float = 30.0
    max_alert_age_s: float = MAX_AGE_S
    max_alert_skew_s: float = MAX_SKEW_S
    near_fire_cost: float = NEAR_FIRE_COST
    lost_grace_s: float = 30.0
    # The incident list is also republished this often: a sensor node or a watcher that joins
    # late (or missed a sample) learns it without waiting for the next change.
    incidents_period_s: float = 5.0
    reconnect_s: float = 1.0
    # After a vehicle has pumped, this long (seconds) without a fresh report from the fire's
    # cells means it is out; a node repeats an unacknowledged alert every 10 s of its time.
    check_s: float = 25.0
    # A vehicle whose mission to an incident broke in transfer is not offered that incident
    # again for this long, doubled for each further failure (up to REFUSE_MAX_S).
    refuse_s: float = 5.0
    # A fire takes one vehicle per this many burning cells (gcs._dispatch.vehicles_wanted):
    # about what a pump reaching 3.5 cells wets from the fire's edge (half a disc, pi r^2 / 2).
    cells_per_vehicle: int = 20
    join_cells: int = 1  # an alert this many cells from a live incident joins it
    # A node alerts to a burning cell within this many cells (Euclidean) of it, so a fire's
    # size is its alert area eroded by that much (gcs._incidents.burning_cells); 0: every
    # alerting cell counts as burning.
    alert_reach_cells: float = ALERT_REACH_CELLS

    def __post_init__(self) -> None:
        for name in ("extinguish_s", "max_alert_age_s", "max_alert_skew_s", "lost_grace_s"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name} must be a number >= 0, got {getattr(self, name)}")
        for name in ("command_timeout_s", "arm_deadline_s", "incidents_period_s", "reconnect_s",
                     "check_s", "refuse_s"):  # fmt: skip
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be a number > 0, got {getattr(self, name)}")
        if not self.near_fire_cost >= 1:
            raise ValueError(f"near_fire_cost must be >= 1, got {self.near_fire_cost}")
        if not (isinstance(self.join_cells, int) and self.join_cells >= 1):
            raise ValueError(f"join_cells must be an integer >= 1, got {self.join_cells!r}")
        if not (
            isinstance(self.alert_reach_cells, int | float)
            and math.isfinite(self.alert_reach_cells)
            and self.alert_reach_cells >= 0
        ):
            raise ValueError(f"alert_reach_cells must be a number >= 0, got "
                             f"{self.alert_reach_cells!r}")  # fmt: skip
        if not (isinstance(self.cells_per_vehicle, int) and self.cells_per_vehicle >= 1):
            raise ValueError(f"cells_per_vehicle must be an integer >= 1, got "
                             f"{self.cells_per_vehicle!r}")  # fmt: skip
        if not self.connections:
            raise ValueError("ground control needs at least one vehicle connection")

    command_timeout_s: float = 20.0
    arm_deadline_s: float = 60.0


@dataclass(frozen=True, slots=True, kw_only=True)
class DecisionTiming:
    """One dispatch, timed: from the alert's arrival to the start of the mission upload.

    ``received_perf_ns`` is the incident's first alert, so a later dispatch to it (a second
    vehicle for a grown fire, a fire sent out again after pumping) counts the whole fight;
    ``ready_perf_ns`` is when this decision could first be taken: the later of the moment the
    fire last came to need a(nother) vehicle (its first alert, the alert that grew it past its
    vehicles or found it still burning, a vehicle leaving it) and the moment the vehicle sent
    last became free. ``first`` marks an incident's first dispatch; ``repointed_from`` the fire
    a re-pointed vehicle left for this one (initial attack: it was busy there, not free, and
    ``ready_perf_ns`` counts from when its mission there started, if later than the need).
    """

    incident: str
    sysid: int
    received_perf_ns: int
    upload_started_perf_ns: int
    plan_s: float
    ready_perf_ns: int = 0
    first: bool = True
    repointed_from: str | None = None
    # The decision path stage by stage (perf ns; 0 when not known): the incident's first alert
    # filed in the book, the decision round began (``_assign``), planning handed to the
    # planning thread, its decision back on the loop, the mission built.
    filed_perf_ns: int = 0
    round_perf_ns: int = 0
    handed_perf_ns: int = 0
    planned_perf_ns: int = 0
    built_perf_ns: int = 0

    def stages_ms(self) -> dict[str, float]:
        """The stages of a first dispatch, in ms: ``intake`` (received to filed), ``wait``
        (filed, or ready if later, to the round), ``prepare`` (the round's work on the loop
        before planning), ``plan`` (handed to the thread until back on the loop; ``plan_s`` is
        the thread's own part), ``build`` (the mission), ``start`` (built to upload start).
        Empty when a stamp is missing."""
        stamps = (self.received_perf_ns, self.filed_perf_ns, self.round_perf_ns,
                  self.handed_perf_ns, self.planned_perf_ns, self.built_perf_ns,
                  self.upload_started_perf_ns)  # fmt: skip
        if not all(stamps):
            return {}
        received, filed, began, handed, planned, built, started = stamps
        return {
            "intake": (filed - received) / 1e6,
            "wait": (began - max(filed, self.ready_perf_ns)) / 1e6,
            "prepare": (handed - began) / 1e6,
            "plan": (planned - handed) / 1e6,
            "build": (built - planned) / 1e6,
            "start": (started - built) / 1e6,
        }

    @property
    def latency_s(self) -> float:
        """From the incident's first alert."""
        return (self.upload_started_perf_ns - self.received_perf_ns) / 1e9

    @property
    def decision_s(self) -> float:
        """Ground control's own time: from when the decision could be taken."""
        began = max(self.ready_perf_ns, self.received_perf_ns)
        return (self.upload_started_perf_ns - began) / 1e9


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionAccepted:
    """A vehicle accepted a fire mission (its MISSION_ACK): ``accepted_perf_ns`` against the
    :class:`DecisionTiming` of the same incident and vehicle gives alert to mission accepted."""

    incident: str
    sysid: int
    items: int
    accepted_perf_ns: int


@dataclass(slots=True)
class _Tracked:
    """What ground control keeps about one vehicle (loop-owned, never shared)."""

    control: VehicleControl
    connection: str
    incident: str | None = None
    mission: PlannedMission | None = None
    task: asyncio.Task[None] | None = None
    held: bool = False
    recalled: bool = False
    needs_home: bool = False
    lost_since_s: float | None = None
    connected: bool = True
    # The first cell it was seen in: where a planned way home leads (its launch point).
    home_cell: Cell | None = None
    pump_by_gcs: bool = False
    # The vehicle flies ``mission`` (uploaded and started): until then its progress reports
    # belong to the mission it flew before, whose item numbers mean other things.
    started: bool = False
    # It reached the approach cell of ``mission`` (and pumps): the incident's state says only
    # how far the furthest of its vehicles got.
    arrived: bool = False
    # Its reported mission progress belongs to ``mission``: a state sent just after the new
    # mission started can still carry the last one's item number, which read against the new
    # mission would say "arrived and done" at once. Fresh once it reports an item at or before
    # the approach waypoint, or any item reached.
    seq_fresh: bool = False
    texts: deque[str] = field(default_factory=lambda: deque(maxlen=10))
    # The last position converted to a cell, and the cell (see GroundControl.vehicle_cell).
    cell_memo: tuple[tuple[float, float], Cell | None] | None = None
    # When its state last went out, what it said that matters at once, and whether a later
    # state waits for its turn (see GroundControl._publish_vehicle).
    published_s: float = -math.inf
    # When it last became free of a fire (perf ns; 0: free from the start).
    idle_perf_ns: int = 0
    # When its current mission started (perf ns): from then it may be re-pointed.
    started_perf_ns: int = 0
    # It was re-pointed to its fire and has not pumped since: not re-pointed again
    # (gcs._dispatch.Busy).
    repointed: bool = False
    published_key: tuple[Any, ...] = ()
    publish_due: bool = False

    @property
    def state(self) -> VehicleState:
        state = self.control.state
        # A closed link is lost whatever the last state it reported said.
        return state if self.connected else dataclasses.replace(state, link="lost")


class GroundControl:
    """The ground-control process over an open Zenoh session and its vehicles.

    Use :func:`run_ground_control` (or ``fireline gcs``); the class is public so tests and the
    benchmark can read its book and timings while it runs.
    """

    def __init__(
        self,
        config: GcsConfig,
        session: Any,
        *,
        rule: AssignmentRule = nearest_by_path_cost,
        builder: MissionBuilder = fire_response_builder,
        verify: Verifier | None = None,
        clock_ns: Callable[[], int] = time.time_ns,
    ) -> None:
        if config.planner not in PLANNERS:
            raise OperatorError(code="unknown_planner", detail=f"no planner {config.planner!r}")
        self.config = config
        self.site = config.zenoh.site
        self.grid = config.grid
        self.session = session
        self.rule = rule
        self.builder = builder
        self.clock_ns = clock_ns
        self.planner = config.planner
        self.intake = AlertIntake(
            width=self.grid.width,
            height=self.grid.height,
            max_age_s=config.max_alert_age_s,
            max_skew_s=config.max_alert_skew_s,
            verify=verify,
        )
        self.book = IncidentBook(join_cells=config.join_cells, reach_cells=config.alert_reach_cells,
                                 size=(self.grid.width, self.grid.height))  # fmt: skip
        self.obstacles: set[Cell] = set()
        self.vehicles: dict[int, _Tracked] = {}
        # The latest dispatches, timed (bounded: a drill of hours must not grow without end).
        self.timings: deque[DecisionTiming] = deque(maxlen=10_000)
        self.acceptances: deque[MissionAccepted] = deque(maxlen=10_000)
        self.auto_held = False
        self.started_s = 0.0
        self._received_perf: dict[str, int] = {}
        self._filed_perf: dict[str, int] = {}  # incident -> its first alert filed (perf ns)
        # incident -> when it last came to need a(nother) vehicle (perf ns; DecisionTiming)
        self._need_perf: dict[str, int] = {}
        self._open: set[str] = set()  # incidents fought that take another vehicle
        self._dispatched: set[str] = set()  # incidents dispatched at least once
        # incident -> vehicle -> the incident's alert cells when the vehicle refused it (or no
        # mission could be built): not offered again until the fire has changed (see _refused_now)
        self._refused: dict[str, dict[int, int]] = {}
        # incident -> vehicle -> loop time it failed that incident's mission (retried later)
        self._failed: dict[str, dict[int, float]] = {}
        self._fail_counts: dict[tuple[str, int], int] = {}
        # incident -> vehicles that pumped it since it last had no vehicle: they wait by it
        # while the others fight, rather than join it again at a part they have just wetted.
        self._pumped: dict[str, set[int]] = {}
        self._unreachable_gen: dict[str, int] = {}
        self._generation = 0
        self._world_dirty = True
        self._dispatch_dirty = True
        self._book_dirty = True
        self._last_ack_s = -math.inf
        self._publish_timer = False
        self._last_incidents_bytes = 0
        self._saved_s = -math.inf
        self._saved_key: tuple[Any, ...] = ()
        self._save_timer = False
        self._writer: StateWriter | None = None  # while running (see run)
        self._wake = asyncio.Event()
        # Alerts wait here, taken all at once by the intake loop (see gcs._alerts.AlertInbox).
        self.inbox = AlertInbox()
        self._inbox_ready = asyncio.Event()
        self._queries: asyncio.Queue[Any] = asyncio.Queue()
        self._tg: asyncio.TaskGroup | None = None
        self._pending_resync: dict[int, dict[str, Any]] = {}
        self.ready = asyncio.Event()
        # Held by a decision round and by the operator commands that change assignments, so
        # the two never plan for the same vehicle at once.
        self.decision_lock = asyncio.Lock()
        self.fire_map = FireMap(self.grid, near_fire_cost=config.near_fire_cost)
        self._fire_map_seen: tuple[int, int] = (-1, -1)
        # The last round that could offer only busy vehicles (see _assign).
        self._repoint_seen: tuple[Any, ...] = ()
        self._stopped = True
        # A new fire was filed: the intake waits for the decision round that answers it
        # (_intake_loop); set by each round once its assignments are made.
        self._urgent = False
        self._assigned = asyncio.Event()
        # A new fire was filed, or the vehicles on offer changed while fires wait (see
        # _offer_changed), since the decision round last looked at the waiting fires: the round
        # decides them before its other work (extra places, replanning).
        self._new_fire = False

    # -- the process -----------------------------------------------------------------------

    async def run(
        self, factory: VehicleFactory, *, on_ready: Callable[[GroundControl], None] | None = None
    ) -> None:
        """Run until cancelled: open every vehicle, subscribe, serve, decide.

        ``on_ready`` is called once every link has had its first try and commands are served.
        """
        loop = asyncio.get_running_loop()
        self.started_s = loop.time()
        self._restore()

        def on_sample(sample: Any) -> None:
            # O(1) on Zenoh's thread, and the loop woken once per take, not once per sample.
            if self.inbox.offer(
                str(sample.key_expr), sample.payload.to_bytes(), time.perf_counter_ns()
            ):
                with contextlib.suppress(RuntimeError):  # the loop closed while Zenoh delivered
                    loop.call_soon_threadsafe(self._inbox_ready.set)

        def on_query(query: Any) -> None:
            with contextlib.suppress(RuntimeError):
                loop.call_soon_threadsafe(self._queries.put_nowait, query)

        async with AsyncExitStack() as stack:
            self._stopped = False
            if self.config.state_file is not None:
                self._writer = StateWriter(self.config.state_file)
                stack.callback(setattr, self, "_writer", None)
                stack.callback(self._writer.close)  # after the last put, below: all on disk
            stack.callback(self._save)  # the latest state, however recent the last write
            stack.callback(setattr, self, "_stopped", True)  # no late timer puts after this
            sub = self.session.declare_subscriber(key(self.site, "wsan/alerts/**"), on_sample)
            stack.callback(sub.undeclare)
            queryable = self.session.declare_queryable(key(self.site, "gcs/cmd/*"), on_query)
            stack.callback(queryable.undeclare)
            # Alerts wait in the inbox meanwhile; the first fire must not pay the load.
            warm_up(self.planner)
            # Nor the planning map's first build (the escape grid's costs checked, the uniform
            # and passable grids): 35-45 ms at a million cells, once.
            self.warm_map()
            async with asyncio.TaskGroup() as tg:
                self._tg = tg
                tg.create_task(self._intake_loop())
                tg.create_task(self._query_loop())
                tg.create_task(self._ticker())
                # Each link opens (and reopens) on its own: a vehicle that is not up yet, or
                # whose link breaks, does not keep ground control or the others down.
                tried = [asyncio.Event() for _ in self.config.connections]
                for connection, first in zip(self.config.connections, tried, strict=True):
                    tg.create_task(self._vehicle_link(connection, factory, first))
                await asyncio.gather(*(first.wait() for first in tried))
                self._publish_incidents()
                self.ready.set()
                if on_ready is not None:
                    on_ready(self)
                log.info(
                    "ground control up: site %s, %d of %d vehicle(s), %d x %d grid, planner %s",
                    self.site,
                    len(self.vehicles),
                    len(self.config.connections),
                    self.grid.width,
                    self.grid.height,
                    self.planner,
                )
                await self._decide_loop()

    def warm_map(self) -> None:
        """Build the planning map's grids for the map as it is now (they are kept until the
        fire changes, and the escape grid until an obstacle is reported)."""
        self._sync_fire_map()
        # The escape map's regions too: every decision asks them (a fire or a vehicle walled
        # off), about 20 ms at a million cells.
        region_labels(self.fire_map.escape())
        self.fire_map.uniform()
        self.fire_map.passable()

    async def _vehicle_link(
        self, connection: str, factory: VehicleFactory, first: asyncio.Event
    ) -> None:
        """Open one vehicle's link, watch it, and reopen it (backing off) when it fails."""
        delay_s = self.config.reconnect_s
        while True:
            sysid: int | None = None
            try:
                async with factory(connection) as control:
                    sysid = control.state.sysid
                    t = self.vehicles.get(sysid)
                    if t is not None and t.connection != connection:
                        log.error("%s and %s are both system %d: ignoring %s", connection,
                                  t.connection, sysid, connection)  # fmt: skip
                        first.set()
                        return
                    if t is None:
                        t = self.vehicles[sysid] = _Tracked(control=control, connection=connection)
                    t.control, t.connected = control, True
                    delay_s = self.config.reconnect_s
                    first.set()
                    self._publish_vehicle(sysid)
                    await self._watch(sysid)
            except (GcsError, OSError) as exc:
                log.warning("vehicle link %s: %s; retrying in %.0f s", connection, exc, delay_s)
            finally:
                first.set()
                mine = self.vehicles.get(sysid) if sysid is not None else None
                if mine is not None and mine.connection == connection:
                    mine.connected = False
                    assert sysid is not None
                    self._note_lost(sysid)
                    self._wake.set()
            await asyncio.sleep(delay_s)
            delay_s = min(delay_s * 2, 30.0)

    async def _ticker(self) -> None:
        loop = asyncio.get_running_loop()
        while True:
            await asyncio.sleep(min(1.0, self.config.incidents_period_s))
            if loop.time() - self._last_ack_s >= self.config.incidents_period_s:
                self._book_dirty = True
            self._wake.set()

    # -- alerts ----------------------------------------------------------------------------

    async def _intake_loop(self) -> None:
        fresh: deque[tuple[str, bytes, int]] = deque()
        known: deque[tuple[str, bytes, int]] = deque()
        while True:
            if not (fresh or known):
                await self._inbox_ready.wait()
            self._inbox_ready.clear()  # before the take: a payload left after it wakes us again
            if len(self.inbox):
                # Taken again between slices, not once a burst is done: a new fire's alert that
                # comes while 100,000 alerts of known fires wait (forest scale) goes first.
                self._take(fresh, known)
            # A burst (a fire front) is filed in slices, so the decision loop runs once a slice
            # rather than once per alert, and the loop serves the vehicle links in between (a
            # vehicle cancels a mission upload whose next item is late).
            now_ns = self.clock_ns()
            for _ in range(INTAKE_SLICE):
                if not (fresh or known):
                    break
                full_key, payload, received_perf = (fresh or known).popleft()
                suffix = suffix_of(self.site, full_key)
                result = self.intake.accept(suffix, payload, now_ns=now_ns)
                if isinstance(result, Refused):
                    if result.reason is Rejection.DUPLICATE:
                        self._reacknowledge()
                    continue
                self._file(result, received_perf)
                if self._urgent and not self.auto_held:
                    break  # a new fire: its decision before the rest of the slice
            if self._urgent:
                # A fire that waits for a vehicle: its decision goes before the rest of the
                # burst.
                self._urgent = False
                self._assigned.clear()
                with contextlib.suppress(TimeoutError):
                    async with asyncio.timeout(URGENT_WAIT_S):
                        await self._assigned.wait()
            else:
                await asyncio.sleep(0)

    def _take(
        self, fresh: deque[tuple[str, bytes, int]], known: deque[tuple[str, bytes, int]]
    ) -> None:
        taken = self.inbox.take()
        self.intake.missed(coalesced=taken.coalesced, shed=taken.shed)
        if taken.coalesced:
            self._reacknowledge()
        new, old = self._split(taken.payloads)
        fresh.extend(new)
        known.extend(old)

    def _split(
        self, payloads: list[tuple[str, bytes, int]]
    ) -> tuple[list[tuple[str, bytes, int]], list[tuple[str, bytes, int]]]:
        """The payloads that may be a new fire (a cell not burning and not next to a burning
        one, as the planning map last saw them), and the others, each part in its order."""
        fresh: list[tuple[str, bytes, int]] = []
        known: list[tuple[str, bytes, int]] = []
        near = self.fire_map.near_fire
        for item in payloads:
            head, _, y = item[0].rpartition("/")  # .../wsan/alerts/<x>/<y>
            try:
                cell = (int(head.rpartition("/")[2]), int(y))
            except ValueError:
                fresh.append(item)  # not an alert key: the intake says why
                continue
            (known if near(cell) else fresh).append(item)
        return fresh, known

    def _file(self, alert: Alert, received_perf: int) -> Incident:
        added = self.book.add(alert)
        incident = added.incident
        # The fire's size takes the new cell now (a few microseconds), not in the next
        # decision: a vehicle leaving a large fire for a new one asked its size there and paid
        # for every cell since the last round (0.3 ms of the `start` stage in
        # benchmarks/decision_path.py).
        self.book.size(incident)
        for other in added.absorbed:
            self._release_absorbed(other, incident)
        if added.created:
            self._urgent = self._new_fire = True
            self._received_perf[incident.id] = received_perf
            self._filed_perf[incident.id] = time.perf_counter_ns()
            self._need_perf[incident.id] = received_perf
            log.info("incident %s: fire at %d,%d", incident.id, *alert.cell)
        elif incident.state is S.UNREACHABLE:
            # The fire grew: a new edge cell may be reachable where the old ones were not.
            incident = self.book.move(incident.id, S.NEW, reason=None)
            self._need_perf[incident.id] = received_perf
        elif (
            incident.state is S.EXTINGUISHING
            and incident.checking_since_ns is not None
            and incident.vehicle is not None
            and self._fighting(incident.vehicle) != incident.id
        ):
            # Pumped, and still reported burning: the fire is not out; send the nearest vehicle
            # (most often the one that has just pumped) straight to what still burns.
            log.info("incident %s still burns at %d,%d after pumping", incident.id, *alert.cell)
            incident = self.book.move(incident.id, S.NEW, reason="still burning after pumping")
            self._need_perf[incident.id] = received_perf
        elif incident.vehicles and incident.id not in self._open and self._takes_another(incident):
            self._open.add(incident.id)  # it grew past its vehicles with this alert
            self._need_perf[incident.id] = received_perf
        self._world_dirty = self._dispatch_dirty = self._book_dirty = True
        self._wake.set()
        return incident

    def _release_absorbed(self, other: Incident, into: Incident) -> None:
        self._received_perf.setdefault(into.id, self._received_perf.pop(other.id, 0))
        self._filed_perf.setdefault(into.id, self._filed_perf.pop(other.id, 0))
        self._need_perf.setdefault(into.id, self._need_perf.pop(other.id, 0))
        if other.vehicle is not None and other.vehicle != into.vehicle:
            t = self.vehicles.get(other.vehicle)
            if t is not None and t.incident == other.id:
                log.info("incident %s merged into %s: vehicle %d freed", other.id, into.id,
                         other.vehicle)  # fmt: skip
                self._free(other.vehicle, needs_home=True)

    def _reacknowledge(self) -> None:
        # A repeated alert means its node missed the incident list: send it again, at most
        # once a second however many nodes repeat.
        now = asyncio.get_running_loop().time()
        if now - self._last_ack_s >= 1.0:
            self._book_dirty = True
            self._wake.set()

    # -- the decision loop -----------------------------------------------------------------

    async def _decide_loop(self) -> None:
        while True:
            await self._wake.wait()
            self._wake.clear()
            try:
                async with self.decision_lock:
                    await self._round()
            except (GcsError, PlanningError, MissionError) as exc:
                # A bad decision input must not stop ground control: the next round retries.
                log.error("decision round failed: %s", exc)
            if self._book_dirty:
                self._publish_incidents()
                self._save_soon()

    def _fighting(self, sysid: int) -> str | None:
        t = self.vehicles.get(sysid)
        return None if t is None else t.incident

    def _end_checks(self) -> None:
        """Close each pumped fire's check whose time is up: out when nothing burns in it."""
        now_ns = self.clock_ns()
        for incident in self.book.checking():
            assert incident.checking_since_ns is not None
            if now_ns - incident.checking_since_ns < self.config.check_s * 1e9:
                continue
            self._book_dirty = self._world_dirty = True
            if incident.cells or incident.state is not S.EXTINGUISHING:
                self.book.end_check(incident.id)
                continue  # it still burns (and is waiting for, or has, a vehicle)
            # Out: it keeps the cells it burnt in, for the record.
            self.book.move(
                incident.id,
                S.OUT,
                out_ns=now_ns,
                cells=incident.suspect,
                reported_by=incident.suspect,
                suspect=(),
                checking_since_ns=None,
            )
            for table in (self._refused, self._failed, self._unreachable_gen, self._received_perf,
                          self._pumped, self._need_perf, self._filed_perf):  # fmt: skip
                table.pop(incident.id, None)
            self._open.discard(incident.id)
            self._dispatched.discard(incident.id)
            for pair in [p for p in self._fail_counts if p[0] == incident.id]:
                del self._fail_counts[pair]
            log.info("incident %s out: no report from its cells for %.0f s", incident.id,
                     self.config.check_s)  # fmt: skip

    def _sync_fire_map(self) -> None:
        # Obstacles are only ever added (a report, an operator's `replan`) or restored at start:
        # their count says whether they changed.
        seen = (self.book.revision, len(self.obstacles))
        if seen != self._fire_map_seen:
            # Blocked: the fire as its alerts show it (the alert area eroded by the sensors'
            # reach); costly: the rest of the alert area, cells about to burn. A spreading fire
            # only adds cells: those alone, not the whole sets (tens of thousands of cells).
            growth = self.book.growth() if seen[1] == self._fire_map_seen[1] else None
            if growth is not None:
                self.fire_map.grow(*growth)
            else:
                self.fire_map.update(self.book.burning(), self.obstacles,
                                     warm=self.book.alerting())  # fmt: skip
                self.book.synced()
            self._fire_map_seen = seen

    def _escape_grid(self) -> Grid:
        """The map without the fire: where a vehicle caught by the fire may still drive out."""
        self._sync_fire_map()
        return self.fire_map.escape()

    def _planning_grid(self, also_burning: frozenset[Cell] = frozenset()) -> Grid:
        # Kept cell by cell (gcs._dispatch.FireMap): rebuilt from every burning cell it cost
        # 0.1-0.4 s a decision on a million-cell map.
        self._sync_fire_map()
        return self.fire_map.grid(also_burning)

    def _next_to(self, cell: Cell, incident: Incident) -> bool:
        """Is ``cell`` next to a burning cell (:meth:`IncidentBook.fire`) of ``incident``?"""
        x, y = cell
        return any(self.book.burns(incident, (x + dx, y + dy))
                   for dx in (-1, 0, 1) for dy in (-1, 0, 1) if dx or dy)  # fmt: skip

    def vehicle_cell(self, sysid: int) -> Cell | None:
        t = self.vehicles[sysid]
        s = t.state
        if s.lat_deg is None or s.lon_deg is None:
            return None
        # Asked many times a round for the same position, and each conversion goes through
        # ECEF (pymap3d): 1.2 ms a call, 6.6 s of a 40 s drill's loop under cProfile.
        if t.cell_memo is not None and t.cell_memo[0] == (s.lat_deg, s.lon_deg):
            return t.cell_memo[1]
        try:
            cell: Cell | None = latlon_to_cell(self.grid.georef, s.lat_deg, s.lon_deg)
        except MissionError:  # a position that is not one (NaN, off the Earth): unknown
            cell = None
        t.cell_memo = ((s.lat_deg, s.lon_deg), cell)
        return cell

    def _available(self, sysid: int) -> bool:
        t = self.vehicles[sysid]
        cell = self.vehicle_cell(sysid)
        return (
            t.incident is None
            and t.task is None
            and not t.held
            and not t.recalled
            and t.state.link == "ok"
            and cell is not None
            and self.grid.in_bounds(cell)
        )

    async def _round(self) -> None:
        now = asyncio.get_running_loop().time()
        self._release_lost(now)
        self._release_orphans()
        self._expire_refusals(now)
        self._end_checks()
        # New fires first: the alert-to-mission time is the one that matters most.
        if self._dispatch_dirty and not self.auto_held:
            self._dispatch_dirty = False
            await self._assign()
            while self._new_fire and not self.auto_held:  # filed while the round planned
                self._new_fire = False
                waiting = self._waiting()
                if waiting:
                    await self._decide(waiting, [])
        self._assigned.set()
        if self._world_dirty:
            self._world_dirty = False
            await self._check_paths()

        # A vehicle whose pumped fire is still being checked, or still fought by others, waits
        # there: if it still burns, it is the nearest vehicle to go back to it.
        checking = {i.vehicle for i in self.book.checking() if i.state is S.EXTINGUISHING}
        checking |= {
            v
            for i in self.book.live()
            if i.state is S.EXTINGUISHING
            for v in self._pumped.get(i.id, ())
        }
        for sysid, t in self.vehicles.items():
            if (
                t.needs_home
                and sysid not in checking
                and self._available(sysid)
                and not (self._waiting())
            ):
                t.needs_home = False
                self._spawn(sysid, self._go_home(sysid))

    def _waiting(self) -> list[Incident]:
        out = []
        for incident in self.book.live():
            if incident.state is S.NEW or (
                incident.state is S.UNREACHABLE
                and self._unreachable_gen.get(incident.id, -1) < self._generation
            ):
                out.append(incident)
        return sorted(out, key=lambda i: (i.first_seen_ns, int(i.id[1:])))

    def wanted(self, incident: Incident) -> int:
        """How many vehicles ``incident`` takes (:func:`gcs._dispatch.vehicles_wanted`) by its
        burning area (:meth:`gcs._incidents.IncidentBook.size`), not its alert area."""
        return vehicles_wanted(self.book.size(incident), self.config.cells_per_vehicle)

    def _takes_another(self, incident: Incident) -> bool:
        """A fire being fought (not checked) that has room for one more vehicle."""
        return (
            incident.state in WITH_VEHICLE
            and bool(incident.vehicles)
            and incident.checking_since_ns is None
            and len(incident.vehicles) < self.wanted(incident)
        )

    def _joinable(self) -> list[Incident]:
        """Fires being fought that take another vehicle (not those being checked)."""
        return [i for i in self.book.live() if i.cells and self._takes_another(i)]

    def held_cells(self, incident: Incident, *, but: int | None = None) -> tuple[Cell, ...]:
        """The approach cells of the vehicles on ``incident`` (other than ``but``)."""
        out = []
        for sysid in incident.vehicles:
            t = self.vehicles.get(sysid)
            mission = None
            if t is not None and t.incident == incident.id:
                mission = t.mission
            elif sysid in self._pending_resync:
                mission = self._pending_resync[sysid]["mission"]
            if sysid != but and mission is not None and mission.cells:
                out.append(mission.cells[-1])
        return tuple(out)

    def spacing(self) -> int:
        return spacing_cells(self.config.cells_per_vehicle)

    def _release_orphans(self) -> None:
        """Free a vehicle whose incident merged into another (it is no longer in the book)."""
        for sysid, t in self.vehicles.items():
            if t.incident is not None and self.book.get(t.incident) is None:
                log.info("vehicle %d: its incident %s merged into another: freed", sysid,
                         t.incident)  # fmt: skip
                if t.task is not None:
                    t.task.cancel()
                self._free(sysid, needs_home=True)

    def _busy(self) -> dict[int, Busy]:
        """The vehicles on their way to a fire that could be sent elsewhere instead: mission
        uploaded and started, not arrived (pumping), link up, not held or recalled."""
        out = {}
        for sysid in sorted(self.vehicles):
            t = self.vehicles[sysid]
            cell = self.vehicle_cell(sysid)
            incident = None if t.incident is None else self.book.get(t.incident)
            if (
                incident is not None
                and incident.state in WITH_VEHICLE
                and sysid in incident.vehicles
                and t.mission is not None
                and t.started
                and t.task is None
                and not (t.arrived or t.held or t.recalled)
                and t.state.link == "ok"
                and cell is not None
                and self.grid.in_bounds(cell)
            ):
                out[sysid] = Busy(incident=incident.id, cell=cell, repointed=t.repointed)
        return out

    async def _assign(self) -> None:
        """Decide the fires that wait for a vehicle, then the open places of fires fought.

        Two questions to the rule, one after the other: first the waiting fires alone (each
        one place; an idle vehicle or, failing that, a re-pointed one), whose missions start
        before the second, the open places of the fires being fought (those just sent a first
        vehicle included) for the idle vehicles left. The default rule fills first vehicles
        before extra ones anyway; asked at once, a new fire's upload waited for the planning of
        every extra place as well (at forest scale up to half the round).
        """
        self._new_fire = False
        waiting = self._waiting()
        if waiting:
            await self._decide(waiting, [])
        joinable = self._joinable()
        if joinable:
            await self._decide([], joinable)

    async def _decide(self, waiting: list[Incident], joinable: list[Incident]) -> None:
        began = time.perf_counter_ns()
        idle = {s: self.vehicle_cell(s) for s in sorted(self.vehicles) if self._available(s)}
        # Initial attack: a fire nobody fights may take a vehicle from another fire
        # (gcs._dispatch.nearest_by_path_cost); the rule says which, the app only who could.
        busy = self._busy() if waiting else {}
        crews = {i.id: len(i.vehicles) for i in self.book.live() if i.vehicles}
        if waiting and not idle:
            # Offered only busy vehicles, the same fires and vehicles as a round that moved
            # none: the answer would be the same (no loop of plans while every fire has one).
            seen = (self._generation, tuple((i.id, len(i.cells)) for i in waiting),
                    tuple((v, b.incident, b.repointed) for v, b in busy.items()),
                    tuple(sorted(crews.items())))  # fmt: skip
            if seen == self._repoint_seen:
                busy = {}
            self._repoint_seen = seen
        if not (waiting or joinable) or not (idle or busy):
            return
        self._sync_fire_map()
        # The costs are built on the planning thread, and only if a pair needs them: most are
        # planned on the uniform grid (gcs._dispatch.dispatch, ``uniform``).
        grid = self.fire_map.grid_later()
        fires = sorted(waiting + joinable, key=lambda i: (i.first_seen_ns, int(i.id[1:])))
        # Each fire's burning cells, where a vehicle goes next to; the rest of its alert area
        # is the way in (gcs._dispatch.open_edge).
        cells = {i.id: self.book.fire(i) for i in fires}
        warm = {i.id: i.cells for i in fires}
        # A waiting fire's first place now; its others with the fires being fought.
        slots = {i.id: 1 for i in waiting}
        slots |= {i.id: self.wanted(i) - len(i.vehicles) for i in joinable}
        held = {i.id: self.held_cells(i) for i in joinable}
        # A vehicle that failed an incident is not offered it again: it would fail again.
        exclude = {(v, i.id) for i in fires for v in self._refused_now(i)}
        # Nor does one that has just pumped a fire join it again while others still fight it.
        exclude |= {(v, i.id) for i in joinable for v in self._pumped.get(i.id, ())}
        later = {(v, i) for i, vs in self._failed.items() for v in vs}
        escape = self._escape_grid()
        vehicles = {s: c for s, c in idle.items() if c is not None}
        handed = time.perf_counter_ns()
        decision = await asyncio.to_thread(
            dispatch,
            grid,
            vehicles,
            cells,
            planner=self.planner,
            rule=self.rule,
            exclude=exclude,
            later=later,
            escape=escape,
            slots=slots,
            held=held,
            spacing=self.spacing(),
            uniform=self.fire_map.uniform(),
            passable=self.fire_map.passable(),
            busy=busy,
            crews=crews,
            warm=warm,
        )
        stages = (began, handed, time.perf_counter_ns())
        for a, path in decision.assignments:
            incident = self.book.get(a.incident)
            if (
                incident is None
                or not self._still_open(incident, a.apart_from)
                or not (
                    self._available(a.sysid)
                    if a.repointed_from is None
                    else self._may_repoint(a.sysid, a.repointed_from)
                )
                or a.sysid in self._refused_now(incident)
                or a.sysid in self._failed.get(a.incident, {})
            ):
                self._dispatch_dirty = True  # the world moved while we planned: decide again
                self._repoint_seen = ()
                continue
            self._start_mission(a.sysid, incident, path, decision.plan_s,
                                repointed_from=a.repointed_from, stages=stages)  # fmt: skip
        for incident_id, reason in decision.unreachable.items():
            incident = self.book.get(incident_id)
            if incident is None or incident.state not in (S.NEW, S.UNREACHABLE):
                continue
            self._unreachable_gen[incident_id] = self._generation
            self._book_dirty = True
            if incident.state is S.NEW:
                self.book.move(incident_id, S.UNREACHABLE, reason=reason)
                log.warning("incident %s unreachable: %s", incident_id, reason)
            else:
                # Looked at again and still so: the reason is updated for the operator's view
                # (`fireline incidents`), not said again in the log (at forest scale, with a
                # vehicle walled in by fire, this was 100 of 346 lines).
                self.book.update(incident_id, reason=reason)
                log.debug("incident %s still unreachable: %s", incident_id, reason)

    def _may_repoint(self, sysid: int, source: str) -> bool:
        """Is ``sysid`` still busy on ``source``, and does ``source`` keep another vehicle?"""
        busy = self._busy().get(sysid)
        fire = self.book.get(source)
        return (
            busy is not None
            and busy.incident == source
            and fire is not None
            and len(fire.vehicles) >= 2
        )

    def _still_open(self, incident: Incident, apart_from: tuple[Cell, ...]) -> bool:
        """Does the decision to send a vehicle to ``incident``, planned clear of
        ``apart_from``, still hold now that the round's earlier assignments are made?"""
        if not incident.vehicles:
            return not apart_from and incident.state in (S.NEW, S.UNREACHABLE)
        return self._takes_another(incident) and set(self.held_cells(incident)) <= set(apart_from)

    def _build(self, sysid: int, incident: Incident, path: Path) -> PlannedMission | None:
        """The builder's mission, or None (logged, the pair not offered again while the fire is
        as it was) when it refuses the path: a builder is another package's code and must not
        stop ground control."""
        try:
            return self.builder(self.grid, path, self._aim(incident, path),
                                self.config.extinguish_s)  # fmt: skip
        except (MissionError, ValueError) as exc:
            log.error("no mission for vehicle %d to %s: %s", sysid, incident.id, exc)
            self._refuse(incident.id, sysid, passing=False)
            self._dispatch_dirty = True
            return None

    def _aim(self, incident: Incident, path: Path) -> Cell:
        """:func:`aim_cell`, looked up around the path's end first: a planned approach cell is
        next to the fire, and the nearest of its cells is then one of its eight neighbours
        (the full scan of a 20,000-cell fire took 3 ms a mission); failing a burning one, an
        alerting one.

        Asked of the fire as the book holds it now: a replan passes the incident it read
        before planning, and alerts filed meanwhile have replaced it; the book answers for
        an incident it no longer holds by rebuilding its whole burning area (2.2 s of the
        loop for a large fire at forest scale)."""
        incident = self.book.get(incident.id) or incident
        x, y = path.goal
        if self.book.burns(incident, path.goal):  # it caught fire since it was planned
            return path.goal
        around = [(x + dx, y + dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if dx or dy]
        near = [c for c in around if self.book.burns(incident, c)]
        if not near:
            # Planned next to the fire as it was then: a young fire's alert area, whose first
            # burning cell has been estimated since, farther on. The pump must reach from
            # where the vehicle stands (the builder refuses it otherwise, and the vehicle is
            # never sent): it aims at the fire's alerting cell beside it.
            near = [c for c in around if self.book.alerts(incident, c)]
        return min(near) if near else aim_cell(self.book.fire(incident), path)

    def _start_mission(
        self,
        sysid: int,
        incident: Incident,
        path: Path,
        plan_s: float,
        *,
        repointed_from: str | None = None,
        stages: tuple[int, int, int] = (0, 0, 0),
    ) -> bool:
        t = self.vehicles[sysid]
        mission = self._build(sysid, incident, path)
        if mission is None:
            return False
        built = time.perf_counter_ns()
        # Could first be taken once the fire needed it and the vehicle was free (a re-pointed
        # one: once its mission to the other fire had started).
        free_since = t.idle_perf_ns if repointed_from is None else t.started_perf_ns
        ready_perf_ns = max(self._need_perf.get(incident.id, 0), free_since)
        if repointed_from is not None:
            # Initial attack: it leaves a fire that keeps its other vehicles (and may take
            # another later); the new mission replaces the old one while it drives.
            log.info("vehicle %d re-pointed from %s to %s, which had no vehicle", sysid,
                     repointed_from, incident.id)  # fmt: skip
            self.leave(repointed_from, sysid, reason=f"vehicle {sysid} re-pointed to {incident.id}")
            t.repointed = True
            incident = self.book.get(incident.id) or incident
        t.incident, t.mission, t.needs_home, t.started = incident.id, mission, False, False
        t.arrived = t.seq_fresh = False
        if not incident.vehicles:
            self._pumped.pop(incident.id, None)  # a new fight
        joined = self.book.join(incident.id, sysid, now_ns=self.clock_ns())
        self._book_dirty = True
        if not self._takes_another(joined):
            self._open.discard(incident.id)
        self.timings.append(
            DecisionTiming(
                incident=incident.id,
                sysid=sysid,
                received_perf_ns=self._received_perf.get(incident.id, 0),
                upload_started_perf_ns=time.perf_counter_ns(),
                plan_s=plan_s,
                ready_perf_ns=ready_perf_ns,
                first=incident.id not in self._dispatched,
                repointed_from=repointed_from,
                filed_perf_ns=self._filed_perf.get(incident.id, 0),
                round_perf_ns=stages[0],
                handed_perf_ns=stages[1],
                planned_perf_ns=stages[2],
                built_perf_ns=built,
            )
        )
        self._dispatched.add(incident.id)
        log.info("incident %s -> vehicle %d (%d cells, cost %.1f; %d vehicle(s) on it)",
                 incident.id, sysid, len(path.cells), path.cost,
                 len(incident.vehicles) + 1)  # fmt: skip
        replace = repointed_from is not None
        self._spawn(sysid, self._fly(sysid, incident.id, mission, replace=replace))
        return True

    def _refused_now(self, incident: Incident) -> set[int]:
        """The vehicles that refused ``incident`` as it is now (see :meth:`_refuse`)."""
        refused = self._refused.get(incident.id)
        if not refused:
            return set()
        cells = len(incident.cells)
        return {sysid for sysid, when in refused.items() if when == cells}

    def _refuse(self, incident_id: str, sysid: int, *, passing: bool) -> None:
        """Do not offer ``incident_id`` to ``sysid`` again while the fire is as it was when the
        vehicle refused it (or no mission could be built for it); when the failure was passing
        (an upload cut short, a lossy moment), not for ``refuse_s``, doubled for each further
        failure up to :data:`REFUSE_MAX_S`, then retry it.

        Passing failures never refuse for good: under load three broken uploads in a row took
        every vehicle off one large fire for the rest of a drill (the outcome benchmark, 30x).
        Nor do refusals: a fire that has grown is another path and another mission (shorter,
        one the vehicle has room for, one the builder takes), and a fire every vehicle had once
        refused would otherwise burn unfought for the rest of the drill.
        """
        if not passing:
            incident = self.book.get(incident_id)
            cells = -1 if incident is None else len(incident.cells)
            self._refused.setdefault(incident_id, {})[sysid] = cells
            return
        count = self._fail_counts[(incident_id, sysid)] = (
            self._fail_counts.get((incident_id, sysid), 0) + 1
        )
        wait_s = min(self.config.refuse_s * 2 ** (count - 1), REFUSE_MAX_S)
        until = asyncio.get_running_loop().time() + wait_s
        self._failed.setdefault(incident_id, {})[sysid] = until

    def _expire_refusals(self, now_s: float) -> None:
        for incident_id in list(self._failed):
            vehicles = self._failed[incident_id]
            for sysid in [v for v, until in vehicles.items() if now_s >= until]:
                del vehicles[sysid]
                self._dispatch_dirty = True
            if not vehicles:
                del self._failed[incident_id]

    def _spawn(self, sysid: int, coro: Any) -> None:
        assert self._tg is not None
        t = self.vehicles[sysid]
        task = self._tg.create_task(coro)
        t.task = task

        def done(_: asyncio.Task[None]) -> None:
            if t.task is task:
                t.task = None
                # Free now, or, its mission started, a vehicle that may be re-pointed.
                self._offer_changed()

        task.add_done_callback(done)

    async def _fly(
        self, sysid: int, incident_id: str, mission: PlannedMission, *, replace: bool
    ) -> None:
        """Upload, then start (or, replacing a mission on a moving vehicle, re-point it)."""
        t = self.vehicles[sysid]
        control = t.control
        try:
            async with asyncio.timeout(self.config.command_timeout_s + self.config.arm_deadline_s):
                await _upload_retrying(control, list(mission.items))
                accepted = MissionAccepted(incident=incident_id, sysid=sysid,
                                           items=len(mission.items),
                                           accepted_perf_ns=time.perf_counter_ns())  # fmt: skip
                self.acceptances.append(accepted)
                if t.incident != incident_id:
                    return
                self.book.update(incident_id, accepted_ns=self.clock_ns())
                if replace and control.state.mode == "AUTO" and control.state.armed:
                    await control.set_current(1)
                else:
                    if control.state.mode != "AUTO":
                        await control.set_mode("AUTO")
                    if not control.state.armed:
                        await control.arm(deadline_s=self.config.arm_deadline_s)
                    await control.start_mission()
                if t.mission is mission:
                    t.started = True
                    t.started_perf_ns = time.perf_counter_ns()
        except (GcsError, TimeoutError) as exc:
            reason = f"vehicle {sysid} failed the mission: {exc or 'timed out'}"
            log.warning("incident %s: %s", incident_id, reason)
            self._refuse(incident_id, sysid, passing=_passing(exc))
            if t.incident == incident_id:
                t.incident, t.mission = None, None
                # Free from now: a fire it is sent to next counts its decision from here (the
                # drill lab filed a 58 s wait for a vehicle under the round's `wait` stage).
                t.idle_perf_ns = time.perf_counter_ns()
                self.leave(incident_id, sysid, reason=reason)
                self._wake.set()
            return
        incident = self.book.get(incident_id)
        if t.incident == incident_id and incident is not None and incident.state is S.ASSIGNED:
            self.book.move(incident_id, S.EN_ROUTE)
            self._book_dirty = True
            self._wake.set()

    async def _go_home(self, sysid: int) -> None:
        """Drive home along a planned path (a waypoint mission); RTL, which drives straight
        at home through whatever stands between, only when no path or mission is had."""
        t = self.vehicles[sysid]
        cell, home = self.vehicle_cell(sysid), t.home_cell
        if cell is not None and home is not None and cell == home:
            return
        mission = None
        if cell is not None and home is not None:
            # The cells of a fire being checked may still burn: not a way home.
            checked = frozenset(c for i in self.book.checking() for c in i.suspect)
            grid = self._planning_grid(also_burning=checked)
            try:
                path = await asyncio.to_thread(
                    _plan_home, grid, self._escape_grid(), cell, home, self.planner
                )
                mission = home_mission(self.grid, path)
            except (PlanningError, MissionError, ValueError) as exc:
                log.warning("vehicle %d: no planned way home (%s): RTL", sysid, exc)
        try:
            async with asyncio.timeout(self.config.command_timeout_s + self.config.arm_deadline_s):
                if mission is not None:
                    if t.incident is not None:
                        return  # a fire took it while the way home was planned
                    await _upload_retrying(t.control, mission)
                    if t.incident is not None:
                        return
                    if t.control.state.mode != "AUTO":
                        await t.control.set_mode("AUTO")
                    if not t.control.state.armed:
                        await t.control.arm(deadline_s=self.config.arm_deadline_s)
                    await t.control.start_mission()
                    log.info("vehicle %d going home by a planned path (%d items)", sysid,
                             len(mission))  # fmt: skip
                    return
                await t.control.return_to_launch()
        except (GcsError, TimeoutError) as exc:
            log.warning("vehicle %d: the way home failed: %s", sysid, exc)
            if mission is not None and t.incident is None:
                with contextlib.suppress(GcsError, TimeoutError):
                    async with asyncio.timeout(self.config.command_timeout_s):
                        await t.control.return_to_launch()

    def leave(self, incident_id: str | None, sysid: int, *, reason: str) -> None:
        """Take vehicle ``sysid`` off ``incident_id`` (the vehicle's own state is the
        caller's). The last vehicle to leave a fire puts it back for dispatch (``new``), or,
        when a vehicle has pumped it meanwhile, starts the check of what still burns."""
        incident = None if incident_id is None else self.book.get(incident_id)
        if incident is None:
            return
        if sysid in incident.vehicles:
            incident = self.book.leave(incident.id, sysid)
        self._book_dirty = self._dispatch_dirty = True
        if incident.vehicles and self._takes_another(incident) and incident.id not in self._open:
            self._open.add(incident.id)  # its place is open from now
            self._need_perf[incident.id] = time.perf_counter_ns()
        if incident.vehicles or incident.state not in WITH_VEHICLE:
            return
        if incident.state is S.EXTINGUISHING and self._pumped.get(incident.id):
            if incident.checking_since_ns is None:
                self._start_check(incident)
        else:
            self.book.move(incident.id, S.NEW, reason=reason)
            self._need_perf[incident.id] = time.perf_counter_ns()

    def _start_check(self, incident: Incident) -> None:
        now_ns = self.clock_ns()
        # Pumped: out only once its cells stop reporting fire (see _end_checks); a cell
        # reported again from now on is this fire still burning.
        self.intake.close([*incident.cells, *incident.reported_by], out_ns=now_ns)
        self.book.start_check(incident.id, now_ns=now_ns)
        self._book_dirty = self._world_dirty = True

    def _free(self, sysid: int, *, needs_home: bool) -> None:
        t = self.vehicles[sysid]
        t.incident, t.mission, t.arrived, t.repointed = None, None, False, False
        t.needs_home = needs_home
        t.idle_perf_ns = time.perf_counter_ns()
        self._offer_changed()

    def _offer_changed(self) -> None:
        """A vehicle came free, or its task ended (an upload and mission start: it may be
        re-pointed from now): the fires that wait get another look, those called unreachable
        too (a fire is called that from the idle vehicles alone, and a busy one whose mission
        had not started could not be offered), before the round's other work.

        In the forest-scale drill lab a fire waiting for a vehicle that came free waited for
        every replan of the round under way (2.2-2.4 s at load 12; BENCHMARKS.md "Forest
        scale"); a fire called unreachable while the only vehicles that could reach it were
        still starting their missions stayed so until it next grew (a test's case; the
        drill's 2.1 s re-pointed wait was a fire walled off from every vehicle).
        """
        self._generation += 1  # a vehicle somewhere new: unreachable fires get another look
        self._dispatch_dirty = True
        if self._waiting():
            self._new_fire = True  # decided before the rest of the round (see _check_paths)
        self._wake.set()

    def _release_lost(self, now_s: float) -> None:
        for sysid, t in self.vehicles.items():
            if t.state.link != "lost":
                t.lost_since_s = None
                continue
            if t.lost_since_s is None:
                t.lost_since_s = now_s
            if t.incident is not None and now_s - t.lost_since_s >= self.config.lost_grace_s:
                reason = f"vehicle {sysid} lost for {now_s - t.lost_since_s:.0f} s"
                self.leave(t.incident, sysid, reason=reason)
                log.warning("%s: its incident %s goes to another vehicle", reason, t.incident)
                self._free(sysid, needs_home=False)

    # -- replanning ------------------------------------------------------------------------

    async def _check_paths(self, force: Sequence[int] = ()) -> list[int]:
        """Replan every vehicle whose remaining path is cut (and those in ``force``)."""
        if not any(
            t.mission is not None and t.incident is not None for t in self.vehicles.values()
        ):
            return []  # nobody on the way: no grid to build (30 ms at a million cells)
        self._sync_fire_map()
        passable = self.fire_map.passable()  # what is blocked: all a cut looks at
        burning = self.fire_map.burning
        replanned = []
        for sysid, t in list(self.vehicles.items()):
            if self._new_fire and not force and not self.auto_held:
                # A new fire waits for its decision: the rest is checked in the next round.
                self._world_dirty = True
                self._wake.set()
                break
            if t.mission is None or t.incident is None:
                continue
            incident = self.book.get(t.incident)
            # A vehicle that arrived is pumping: nothing of its path is left to replan.
            if incident is None or incident.state not in WITH_VEHICLE or t.arrived:
                continue
            cell = self.vehicle_cell(sysid)
            at = progress_index(t.mission.cells, t.mission.waypoint_index,
                                t.state.mission_seq, cell)  # fmt: skip
            cut = path_cut(passable, t.mission.cells, at, burning=burning)
            # Its approach cell no longer next to the fire (looked up around the cell, not
            # over the fire's cells: a large fire has tens of thousands).
            moved_goal = not self._next_to(t.mission.cells[-1], incident)
            if cut is None and not moved_goal and sysid not in force:
                continue
            if cut is not None and cut.index - at > REPLAN_AHEAD_CELLS and sysid not in force:
                continue  # far ahead: replanned once the vehicle is that close
            why = cut.reason if cut else ("operator asked" if sysid in force else "fire moved")
            start = cell if cell is not None else t.mission.cells[at]
            found = await asyncio.to_thread(
                approach_or_reason,
                self._planning_grid(),
                start,
                self.book.fire(incident),
                planner=self.planner,
                escape=self._escape_grid(),
                apart_from=self.held_cells(incident, but=sysid),
                spacing=self.spacing(),
            )
            if isinstance(found, NoApproach):
                reason = f"replanning vehicle {sysid} ({why}): {found.reason}"
                if len(incident.vehicles) > 1 or incident.state is S.EXTINGUISHING:
                    # Others fight it (or have pumped it): this vehicle's part is gone.
                    log.info("incident %s: vehicle %d leaves it: %s", incident.id, sysid, reason)
                    self.leave(incident.id, sysid, reason=reason)
                else:
                    self._unreachable_gen[incident.id] = self._generation
                    self.book.move(incident.id, S.UNREACHABLE, reason=reason)
                    self._book_dirty = True
                    log.warning("incident %s unreachable: %s", incident.id, reason)
                self._free(sysid, needs_home=True)
                continue
            log.info("vehicle %d replanned: %s", sysid, why)
            rebuilt = self._build(sysid, incident, found)
            if rebuilt is None:
                continue  # keep driving the old mission: better than none
            mission = t.mission = rebuilt
            t.started = t.seq_fresh = False
            self._book_dirty = True  # the state file must hold the new mission
            replanned.append(sysid)
            if t.task is not None:
                t.task.cancel()
            self._spawn(sysid, self._fly(sysid, incident.id, mission, replace=True))
        return replanned

    # -- vehicles --------------------------------------------------------------------------

    async def _watch(self, sysid: int) -> None:
        t = self.vehicles[sysid]
        previous_link = t.state.link
        if previous_link == "ok":
            await self._resync(sysid)
        async for event in _events(t.control):
            if isinstance(event, StateChanged):
                link = event.state.link
                if link != previous_link:
                    log.info("vehicle %d link %s", sysid, link)
                    if link == "ok":
                        t.idle_perf_ns = time.perf_counter_ns()  # free from now, if free
                        self._generation += 1
                        self._dispatch_dirty = True
                        await self._resync(sysid)
                    else:
                        self._note_lost(sysid)
                    previous_link = link
                    self._wake.set()
                self._publish_vehicle(sysid, event.state)
                self._note_home(sysid)
                self._catch_up(sysid, event.state)
                if t.incident is None and not self._dispatch_dirty and self._waiting():
                    self._dispatch_dirty = True  # its position became known, say
                    self._wake.set()
            elif isinstance(event, ItemReached):
                t.seq_fresh = t.seq_fresh or t.started
                self._reached(sysid, event.seq)
            elif isinstance(event, StatusText):
                t.texts.append(event.text)
                log.info("vehicle %d says: %s", sysid, event.text)
                if reports_blocked(event.text):
                    self._blocked_report(sysid, reported_cell(event.text))

    def _reached(self, sysid: int, seq: int) -> None:
        t = self.vehicles[sysid]
        if t.mission is None or t.incident is None or not t.started:
            return
        incident = self.book.get(t.incident)
        if incident is None or incident.state not in WITH_VEHICLE:
            return
        if seq == t.mission.arrive_seq and not t.arrived:
            self._arrive(sysid, incident)
            # A mission that switches the pump itself (DO_SET_RELAY / DO_SET_SERVO items) must
            # not have it switched a second time from here.
            if not _switches_pump(t.mission):
                t.pump_by_gcs = True
                self._spawn(sysid, self._pump(sysid, on=True))
            self._wake.set()
        elif seq == t.mission.done_seq and t.arrived and incident.state is S.EXTINGUISHING:
            self._pumped.setdefault(incident.id, set()).add(sysid)
            incident = self.book.leave(incident.id, sysid)
            self._book_dirty = self._world_dirty = True
            if incident.vehicles:
                log.info("incident %s pumped by vehicle %d; %s still on it", incident.id, sysid,
                         ", ".join(map(str, incident.vehicles)))  # fmt: skip
            else:
                self._start_check(incident)
                log.info("incident %s pumped by vehicle %d: checking that it is out",
                         incident.id, sysid)  # fmt: skip
            # A mission that drives the vehicle home by itself after the fire needs no RTL.
            rest = t.mission.items[t.mission.done_seq + 1 :]
            returns = any(i.command in (Cmd.NAV_WAYPOINT, Cmd.NAV_RETURN_TO_LAUNCH) for i in rest)
            self._free(sysid, needs_home=not returns)
            if t.pump_by_gcs:
                t.pump_by_gcs = False
                self._spawn(sysid, self._pump(sysid, on=False))

    def _arrive(self, sysid: int, incident: Incident) -> None:
        """Vehicle ``sysid`` reached its approach cell of ``incident``: on its record, and the
        fire is being put out (if it was not already, by another vehicle)."""
        self.vehicles[sysid].arrived = True
        self.vehicles[sysid].repointed = False
        if incident.state is S.ASSIGNED:
            incident = self.book.move(incident.id, S.EN_ROUTE)
        if incident.state is S.EN_ROUTE:
            arrived_ns = incident.arrived_ns or self.clock_ns()
            incident = self.book.move(incident.id, S.EXTINGUISHING, arrived_ns=arrived_ns)
        self.book.fought(incident.id, sysid)
        self._book_dirty = True

    def _note_home(self, sysid: int) -> None:
        t = self.vehicles[sysid]
        if t.home_cell is None:
            t.home_cell = self.vehicle_cell(sysid)

    def _catch_up(self, sysid: int, state: VehicleState) -> None:
        """Progress told by MISSION_CURRENT when a MISSION_ITEM_REACHED was lost (a lossy
        link, or ground control restarting): past the approach waypoint means arrived; past
        the wait, or at it and stopped (ArduPilot holds at the end of its mission), means
        done."""
        t = self.vehicles[sysid]
        if t.mission is None or t.incident is None or state.mission_seq is None or not t.started:
            return
        if not t.seq_fresh:
            if state.mission_seq > t.mission.arrive_seq:
                return  # maybe the last mission's progress: wait for a report of this one
            t.seq_fresh = True
        incident = self.book.get(t.incident)
        if incident is None:
            return
        if (
            not t.arrived
            and incident.state in WITH_VEHICLE
            and state.mission_seq > t.mission.arrive_seq
        ):
            self._reached(sysid, t.mission.arrive_seq)
        elif (
            t.arrived
            and incident.state is S.EXTINGUISHING
            and not t.held
            and (
                state.mission_seq > t.mission.done_seq
                or (state.mission_seq == t.mission.done_seq and state.mode not in ("AUTO", "RTL"))
            )
        ):
            self._reached(sysid, t.mission.done_seq)

    async def _pump(self, sysid: int, *, on: bool) -> None:
        try:
            async with asyncio.timeout(self.config.command_timeout_s):
                await self.vehicles[sysid].control.set_pump(on)
        except (GcsError, TimeoutError) as exc:
            log.warning("vehicle %d pump %s refused: %s", sysid, "on" if on else "off", exc)

    def _blocked_report(self, sysid: int, named: Cell | None = None) -> None:
        t = self.vehicles[sysid]
        if t.mission is None:
            if t.incident is None and not t.recalled:
                # Stopped on its way home (a cell of a fire being checked still burns, say):
                # plan the way home again from where it stands.
                log.info("vehicle %d blocked on its way home: planning it again", sysid)
                t.needs_home = True
                self._wake.set()
            return
        at = progress_index(t.mission.cells, t.mission.waypoint_index, t.state.mission_seq,
                            self.vehicle_cell(sysid))  # fmt: skip
        # The cell the vehicle names when it names one on the map: ground control's own idea of
        # where it is can be a report or two old, and marking a free cell blocks it for good.
        ahead = named if named is not None and self.grid.in_bounds(named) else None
        ahead = ahead or cell_ahead(t.mission.cells, at)
        if ahead is not None:
            log.info("vehicle %d blocked: cell %d,%d marked as an obstacle", sysid, *ahead)
            self.obstacles.add(ahead)
            self._world_dirty = self._book_dirty = True
            self._wake.set()

    def _note_lost(self, sysid: int) -> None:
        """Remember what a vehicle was doing when it went silent, to check it on return."""
        t = self.vehicles[sysid]
        if t.incident is not None and t.mission is not None:
            self._pending_resync[sysid] = {"incident": t.incident, "mission": t.mission}

    async def _resync(self, sysid: int) -> None:
        """A vehicle (re)joined: it keeps its fire only if it still flies that mission (a
        vehicle that rebooted, or ground control that restarted, cannot tell otherwise)."""
        saved = self._pending_resync.pop(sysid, None)
        if saved is None:
            return
        t = self.vehicles[sysid]
        incident = self.book.get(saved["incident"])
        if incident is None or incident.state not in WITH_VEHICLE or sysid not in incident.vehicles:
            return
        try:
            async with asyncio.timeout(self.config.command_timeout_s):
                onboard = await t.control.download(MissionType.MISSION)
        except (GcsError, TimeoutError) as exc:
            onboard = []
            log.warning("vehicle %d: cannot read its mission back: %s", sysid, exc)
        if onboard and onboard[0].lat_deg and onboard[0].lon_deg:
            # Item 0 is the vehicle's home (ArduPilot returns its current home there): where a
            # vehicle that rejoins goes home to, wherever ground control first saw it.
            with contextlib.suppress(MissionError):
                t.home_cell = latlon_to_cell(self.grid.georef, onboard[0].lat_deg,
                                             onboard[0].lon_deg)  # fmt: skip
        mission: PlannedMission = saved["mission"]
        same = _same_mission(onboard, mission)
        seq = t.state.mission_seq
        if same and t.state.mode == "AUTO" and t.state.armed:
            t.incident, t.mission, t.started, t.arrived = incident.id, mission, True, False
            t.seq_fresh = True  # the mission it reports on is this one
            log.info("vehicle %d still flies incident %s: resumed", sysid, incident.id)
            self._world_dirty = True
            if incident.state is S.ASSIGNED:
                self.book.move(incident.id, S.EN_ROUTE)
            self._catch_up(sysid, t.state)
        elif same and seq is not None and seq >= mission.done_seq:
            # It finished the whole mission while ground control was away.
            t.incident, t.mission, t.started, t.arrived = incident.id, mission, True, False
            self._arrive(sysid, incident)
            self._reached(sysid, mission.done_seq)
            log.info("vehicle %d finished incident %s while ground control was away", sysid,
                     incident.id)  # fmt: skip
        else:
            self.leave(incident.id, sysid, reason=f"vehicle {sysid} lost its mission")
            log.info("vehicle %d no longer flies incident %s: re-dispatching", sysid, incident.id)
            if t.incident == incident.id:
                self._free(sysid, needs_home=False)
        self._book_dirty = self._dispatch_dirty = True

    # -- publishing and the durable state --------------------------------------------------

    def _publish_incidents(self) -> None:
        loop = asyncio.get_running_loop()
        # A large list waits its share of INCIDENTS_BYTES_PER_S (and at least INCIDENTS_MIN_S).
        gap_s = max(INCIDENTS_MIN_S, self._last_incidents_bytes / INCIDENTS_BYTES_PER_S)
        wait_s = self._last_ack_s + gap_s - loop.time()
        if wait_s > 0 and self._last_incidents_bytes >= INCIDENTS_BIG_BYTES:
            # Published a moment ago: this change goes out with the next one, at most gap_s
            # later (the book stays dirty; the timer wakes the decision loop).
            if not self._publish_timer:
                self._publish_timer = True
                loop.call_later(wait_s, self._publish_due)
            return
        self._book_dirty = False
        self._last_ack_s = loop.time()
        suffix = "gcs/incidents"
        # Not validated here: at forest scale the list names 12,000 cells twice and jsonschema
        # took a second of the loop for it; the book builds it to the schema (a test holds it
        # to that), and every receiver validates it.
        payload = self.book.payload_bytes(self.clock_ns())
        self._last_incidents_bytes = len(payload)
        self.session.put(key(self.site, suffix), payload)

    def _publish_due(self) -> None:
        self._publish_timer = False
        self._book_dirty = True
        self._wake.set()

    def vehicle_json(self, sysid: int, state: VehicleState | None = None) -> dict[str, Any]:
        t = self.vehicles[sysid]
        s = state or t.state
        cell = self.vehicle_cell(sysid)
        return {
            "version": 1,
            "sysid": sysid,
            "stamp_ns": self.clock_ns(),
            "link": s.link,
            "mode": s.mode,
            "armed": s.armed,
            "lat_deg": s.lat_deg,
            "lon_deg": s.lon_deg,
            "heading_deg": s.heading_deg,
            "speed_m_s": s.speed_m_s,
            "battery_pct": s.battery_pct,
            "mission_seq": s.mission_seq,
            "mission_total": s.mission_total,
            "incident": t.incident,
            "cell": None if cell is None else list(cell),
            "connection": t.connection,
            "held": t.held,
            "recalled": t.recalled,
            # The legs' ends, not every cell: this goes out with every state change.
            "path": None
            if t.mission is None
            else [list(t.mission.cells[i]) for i in dict.fromkeys(t.mission.waypoint_index)],
            "status_texts": list(t.texts),
        }

    def _publish_vehicle(self, sysid: int, state: VehicleState | None = None) -> None:
        # A rover's telemetry changes its state tens of times a second; each copy cost 0.7 ms
        # to put and 1 ms to build (a third of the loop for 4 rovers at 10x). A change that
        # matters goes out at once; position and speed alone at most every VEHICLE_PUBLISH_S,
        # the latest state last.
        t = self.vehicles[sysid]
        s = state or t.state
        now = asyncio.get_running_loop().time()
        matters = (s.link, s.mode, s.armed, s.mission_seq, s.mission_total, t.incident,
                   t.held, t.recalled, tuple(t.texts), t.mission is None)  # fmt: skip
        wait_s = t.published_s + VEHICLE_PUBLISH_S - now
        if matters == t.published_key and wait_s > 0:
            if not t.publish_due:
                t.publish_due = True
                asyncio.get_running_loop().call_later(wait_s, self._publish_vehicle_due, sysid)
            return
        t.published_s, t.published_key = now, matters
        suffix = f"gcs/vehicles/{sysid}"
        try:
            payload = encode(suffix, self.vehicle_json(sysid, state))
        except (PayloadError, ValueError) as exc:  # a vehicle reporting NaN, say: log, go on
            log.warning("vehicle %d state not published: %s", sysid, exc)
            return
        self.session.put(key(self.site, suffix), payload)

    def _publish_vehicle_due(self, sysid: int) -> None:
        t = self.vehicles.get(sysid)
        if t is not None and t.publish_due and not self._stopped:
            t.publish_due = False
            self._publish_vehicle(sysid)  # the latest state, or later if one went out since

    def _save_soon(self) -> None:
        """Write the state file now when an assignment changed (what a restart must follow),
        otherwise at most every :data:`SAVE_EVERY_S` (a timer writes the latest).

        At forest scale every alert slice changes the book, and each write of 20,000 cells
        took 16-21 ms of the loop: a new fire's alert filed meanwhile waited that long."""
        if self.config.state_file is None:
            return
        loop = asyncio.get_running_loop()
        key_ = self._save_key()
        if key_ != self._saved_key or loop.time() - self._saved_s >= SAVE_EVERY_S:
            self._save()
        elif not self._save_timer:
            self._save_timer = True
            loop.call_later(self._saved_s + SAVE_EVERY_S - loop.time(), self._save_due)

    def _save_key(self) -> tuple[Any, ...]:
        # What a restart acts on: who flies which mission to which fire, in which state.
        return (
            self.auto_held,
            len(self.obstacles),
            tuple((s, t.incident, id(t.mission)) for s, t in self.vehicles.items()),
            tuple((i.id, i.state, i.vehicles) for i in self.book.live()),
        )

    def _save_due(self) -> None:
        self._save_timer = False
        if not self._stopped:
            self._save()

    def _save(self) -> None:
        if self.config.state_file is None:
            return
        with contextlib.suppress(RuntimeError):  # no loop: a final write at stop
            self._saved_s = asyncio.get_running_loop().time()
        self._saved_key = self._save_key()
        state = SavedState(
            site=self.site,
            planner=self.planner,
            auto_held=self.auto_held,
            next_number=self.book.next_number,
            incidents=tuple(self.book.all()),
            obstacles=tuple(sorted(self.obstacles)),
            missions={
                sysid: (t.incident, t.mission)
                for sysid, t in self.vehicles.items()
                if t.incident is not None and t.mission is not None
            },
        )
        if self._writer is not None:
            self._writer.put(state)  # written off the loop
        else:
            save_state(self.config.state_file, state)

    def _restore(self) -> None:
        if self.config.state_file is None:
            return
        saved = load_state(self.config.state_file, site=self.site)
        if saved is None:
            return
        self.book.restore(saved.incidents, saved.next_number)
        self.planner = saved.planner if saved.planner in PLANNERS else self.planner
        self.auto_held = saved.auto_held
        self.obstacles = set(saved.obstacles)
        for incident in saved.incidents:
            if incident.state in LIVE:
                self.intake.restore(list(incident.cells), stamp_ns=incident.first_seen_ns)
        for sysid, (incident_id, mission) in saved.missions.items():
            self._pending_resync[sysid] = {"incident": incident_id, "mission": mission}
        # A saved commitment whose vehicle does not come back goes to another vehicle after
        # the lost grace period; one whose vehicle returns is checked by _resync.
        for incident in saved.incidents:
            if incident.state not in WITH_VEHICLE:
                continue
            back = tuple(v for v in incident.vehicles if v in self._pending_resync)
            if not back:
                self.book.move(incident.id, S.NEW, reason="ground control restarted")
            elif back != incident.vehicles:
                self.book.update(incident.id, vehicles=back, vehicle=back[0])
        log.info("restored %d incident(s) from %s", len(saved.incidents), self.config.state_file)

    # -- operator commands -----------------------------------------------------------------

    async def _query_loop(self) -> None:
        assert self._tg is not None
        while True:
            query = await self._queries.get()
            self._tg.create_task(self._answer(query))

    async def _answer(self, query: Any) -> None:
        from gcs._commands import handle

        verb = str(query.key_expr).rsplit("/", 1)[-1]
        payload = query.payload.to_bytes() if query.payload is not None else b""
        reply = await handle(self, verb, payload)
        try:
            query.reply(query.key_expr, json.dumps(reply, separators=(",", ":")).encode())
        except Exception as exc:  # a wildcard query cannot be answered; it must not stop us
            log.warning("cannot reply to a query on %s: %s", query.key_expr, exc)
        finally:
            query.drop()

    # Used by gcs._commands: the operator's view of changes.
    def touch(self, *, world: bool = False, dispatch_: bool = False, book: bool = False) -> None:
        self._world_dirty |= world
        self._dispatch_dirty |= dispatch_
        self._book_dirty |= book
        self._wake.set()

    def bump_generation(self) -> None:
        self._generation += 1


def warm_up(planner: str) -> float:
    """Plan once on a small uniform and a small weighted grid; the seconds it took.

    The compiled planners load (or, with an empty numba cache, compile) on their first call:
    measured 2.0-2.5 s of wall time at ground control's first decision, 40-75 s of drill time
    at 20x before the first vehicle left. Paid here, before ground control reports itself up.

    >>> warm_up("auto") >= 0.0
    True
    """
    began = time.perf_counter()
    uniform = Grid.from_ascii("\n".join(["." * 8] * 8))
    # Dispatch plans on costs (near a fire), which takes the weighted kernels.
    weighted = uniform.with_cost([[1.0 + (x + y) % 2 for x in range(8)] for y in range(8)])
    # ``auto`` answers a uniform grid's second query by JPS+, which compiles a kernel of its own.
    for grid in (uniform, uniform, weighted):
        # A planner that cannot serve this grid (a thesis planner's own limits) says so when
        # it is used for real; warming it is best effort.
        with contextlib.suppress(PlanningError):
            plan(grid, (0, 0), (7, 7), planner=planner)
    took = time.perf_counter() - began
    log.info("planner %s warmed up in %.2f s", planner, took)
    return took


def aim_cell(fire: Sequence[Cell], path: Path) -> Cell:
    """The burning cell the pump aims at from the path's end: the nearest of the fire's."""
    end = path.goal
    return min(fire, key=lambda c: (max(abs(c[0] - end[0]), abs(c[1] - end[1])), c))


UPLOAD_TRIES = 3
# Results that say the transfer broke, not that the vehicle refuses the mission: a vehicle
# cancels an upload whose next item is late (8 s of its clock, a quarter second under a 30x
# SITL speed-up), a download cut short by a new upload ends in ERROR, a lost reply times out.
PASSING = frozenset({"OPERATION_CANCELLED", "ERROR", "TIMEOUT"})
# The longest a vehicle whose missions to an incident keep breaking in transfer waits before it
# is offered that incident again (loop seconds).
REFUSE_MAX_S = 60.0


def _passing(exc: BaseException) -> bool:
    return isinstance(exc, TimeoutError) or getattr(exc, "result", None) in PASSING


async def _upload_retrying(control: VehicleControl, items: list[MissionItem]) -> None:
    """Upload, trying again at once when the transfer broke (:data:`PASSING`); a refusal by
    result (no space, a bad item) would fail the same way again and is the caller's."""
    for attempt in range(UPLOAD_TRIES):
        try:
            await control.upload(items, MissionType.MISSION)
            return
        except GcsError as exc:
            if attempt == UPLOAD_TRIES - 1 or not _passing(exc):
                raise
            log.info("upload failed (%s): trying again", exc)


def _switches_pump(mission: PlannedMission) -> bool:
    return any(i.command in (Cmd.DO_SET_RELAY, Cmd.DO_SET_SERVO) for i in mission.items)


def _plan_home(grid: Grid, escape: Grid, start: Cell, home: Cell, planner: str) -> Path:
    from gcs._dispatch import free_start

    grid = free_start(grid, start, escape=escape)
    grid = free_start(grid, home)
    try:
        return plan(grid, start, home, planner=planner)
    except UnsupportedGridError:
        return plan(grid.with_cost(None), start, home, planner=planner)


def home_mission(grid: Grid, path: Path) -> list[MissionItem]:
    """Waypoints along ``path`` (its turning points), ending on its goal, the vehicle's home.

    >>> from planners import Grid, plan
    >>> g = Grid.from_ascii(".....")
    >>> [int(i.command) for i in home_mission(g, plan(g, (4, 0), (0, 0)))]
    [16, 16]
    """
    index = turning_points(path.cells)
    if len(index) == 1:
        index = [0, 0]
    items = []
    for i in index:
        lat, lon = cell_to_latlon(grid.georef, path.cells[i])
        items.append(
            MissionItem(
                command=Cmd.NAV_WAYPOINT,
                frame=Frame.GLOBAL_RELATIVE_ALT,
                lat_deg=lat,
                lon_deg=lon,
                alt_m=0.0,
            )
        )
    return items


def _same_mission(onboard: Sequence[Any], mission: PlannedMission) -> bool:
    if len(onboard) != len(mission.items):
        return False
    for seq, (got, want) in enumerate(zip(onboard, mission.items, strict=True)):
        if got.command != want.command or abs(got.param1 - want.param1) > 1e-3:
            return False
        # Item 0 is home on ArduPilot, rewritten by the vehicle: only the rest must match.
        if seq > 0 and (
            abs(got.lat_deg - want.lat_deg) > 1e-6 or abs(got.lon_deg - want.lon_deg) > 1e-6
        ):
            return False
    return True


async def _events(control: VehicleControl) -> AsyncIterator[Any]:
    stream = control.events()
    try:
        async for event in stream:
            yield event
    finally:
        aclose = getattr(stream, "aclose", None)
        if aclose is not None:
            await aclose()


async def run_ground_control(
    config: GcsConfig,
    factory: VehicleFactory,
    *,
    rule: AssignmentRule = nearest_by_path_cost,
    builder: MissionBuilder = fire_response_builder,
    verify: Verifier | None = None,
    started: Callable[[GroundControl], None] | None = None,
    created: Callable[[GroundControl], None] | None = None,
) -> None:
    """Open the Zenoh session and run ground control until cancelled.

    ``created`` is called with the :class:`GroundControl` before its vehicles are opened (the
    CLI's link factory mirrors frames through it), ``started`` once it serves (the CLI prints
    its endpoint; tests keep a handle on it).
    """
    session = await asyncio.to_thread(open_session, config.zenoh)
    try:
        gcs = GroundControl(config, session, rule=rule, builder=builder, verify=verify)
        if created is not None:
            created(gcs)
        watchdog = LoopWatchdog(asyncio.get_running_loop())
        watchdog.start()
        try:
            await gcs.run(factory, on_ready=started)
        finally:
            watchdog.stop()
    finally:
        await asyncio.to_thread(session.close)


def replace_planner(gcs: GroundControl, name: str) -> None:
    if name not in PLANNERS:
        raise OperatorError(
            code="unknown_planner", detail=f"no planner {name!r}; known: {', '.join(PLANNERS)}"
        )
    gcs.planner = name
