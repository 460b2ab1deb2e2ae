"""The operator commands: queryables under ``gcs/cmd/<verb>``, each replying with JSON.

Request ``fireline.gcs.Command`` and reply ``fireline.gcs.CommandReply`` are in
``logs/_schemas_gcs.py``. A reply is ``{"version": 1, "verb": V, "ok": true, "result": {...}}``
or ``{"version": 1, "verb": V, "ok": false, "error": {"code": C, "message": M}}`` with ``C``
one of ``logs._schemas_gcs.COMMAND_ERRORS``. Every command runs on ground control's loop, so it
sees and changes the same state the dispatcher does, one step at a time.

========== ===================================== ==============================================
verb       fields                                does
========== ===================================== ==============================================
status     --                                    site, planner, counts of alerts and incidents
incidents  --                                    the incident list (as on ``gcs/incidents``)
vehicles   --                                    every vehicle as on ``gcs/vehicles/<sysid>``
dispatch   ``vehicle`` + ``incident`` or ``cell`` send that vehicle to that fire now (a cell
                                                 outside every incident opens one); on a fire
                                                 that takes several vehicles it joins those
                                                 there, on a one-vehicle fire it replaces it
recall     ``vehicle``                           RTL; its fire goes to another vehicle; the
                                                 vehicle takes no fire until ``resume``
hold       ``vehicle`` (optional)                the vehicle stops (HOLD), keeping its fire;
                                                 without a vehicle: no automatic dispatch
resume     ``vehicle`` (optional)                undoes hold or recall
replan     ``vehicle``, ``blocked`` (optional)   mark cells blocked, replan cut paths (and the
                                                 vehicle's, even if not cut)
planner    ``planner`` (optional)                set the planner; always replies the current
========== ===================================== ==============================================
"""

from __future__ import annotations

import asyncio
import logging
from collections import Counter
from collections.abc import Awaitable, Callable
from typing import TYPE_CHECKING, Any

from gcs._alerts import Alert
from gcs._dispatch import NoApproach, approach_or_reason
from gcs._errors import GcsError, OperatorError
from gcs._incidents import WITH_VEHICLE, Incident, IncidentState
from logs import PayloadError, decode, encode
from planners import PLANNERS

if TYPE_CHECKING:
    from gcs._app import GroundControl

log = logging.getLogger("gcs.cmd")
S = IncidentState
Handler = Callable[["GroundControl", dict[str, Any]], Awaitable[dict[str, Any]]]


def _reply_ok(verb: str, result: dict[str, Any]) -> dict[str, Any]:
    return {"version": 1, "verb": verb, "ok": True, "result": result}


def _reply_err(verb: str, code: str, message: str) -> dict[str, Any]:
    return {"version": 1, "verb": verb, "ok": False, "error": {"code": code, "message": message}}


async def handle(gcs: GroundControl, verb: str, payload: bytes) -> dict[str, Any]:
    """Answer one query; never raises (every failure is a typed error reply)."""
    try:
        if verb not in _HANDLERS:
            raise OperatorError(
                code="bad_request", detail=f"unknown command {verb!r}; use {', '.join(_HANDLERS)}"
            )
        try:
            request = decode(f"gcs/cmd/{verb}", payload or b'{"version":1}')
        except PayloadError as exc:
            raise OperatorError(code="bad_request", detail=exc.reason) from None
        async with asyncio.timeout(gcs.config.command_timeout_s):
            reply = _reply_ok(verb, await _HANDLERS[verb](gcs, request))
    except OperatorError as exc:
        reply = _reply_err(verb, exc.code, exc.detail)
    except TimeoutError:
        reply = _reply_err(verb, "timeout", f"no answer within {gcs.config.command_timeout_s} s")
    except GcsError as exc:
        reply = _reply_err(verb, "vehicle_refused", str(exc))
    except Exception as exc:  # an operator must get an answer, whatever went wrong
        log.exception("command %s failed", verb)
        reply = _reply_err(verb, "internal", f"{type(exc).__name__}: {exc}")
    try:
        encode(f"gcs/cmd/{verb}/reply", reply)
    except PayloadError as exc:  # a result that breaks its schema is a bug to show, not hide
        log.error("reply to %s breaks its schema: %s", verb, exc)
        reply = _reply_err(verb, "internal", str(exc))
    return reply


def _vehicle(gcs: GroundControl, request: dict[str, Any], *, required: bool = True) -> int | None:
    sysid = request.get("vehicle")
    if sysid is None:
        if required:
            raise OperatorError(code="bad_request", detail="this command needs a vehicle")
        return None
    if sysid not in gcs.vehicles:
        known = ", ".join(str(s) for s in sorted(gcs.vehicles)) or "none"
        raise OperatorError(code="unknown_vehicle", detail=f"no vehicle {sysid} (known: {known})")
    return int(sysid)


def _cell(gcs: GroundControl, raw: list[int]) -> tuple[int, int]:
    cell = (int(raw[0]), int(raw[1]))
    if not gcs.grid.in_bounds(cell):
        raise OperatorError(
            code="outside_grid",
            detail=f"cell {cell[0]},{cell[1]} is outside the {gcs.grid.width} x "
            f"{gcs.grid.height} grid",
        )
    return cell


async def _status(gcs: GroundControl, request: dict[str, Any]) -> dict[str, Any]:
    loop = asyncio.get_running_loop()
    states = Counter(i.state.value for i in gcs.book.all())
    return {
        "site": gcs.site,
        "planner": gcs.planner,
        "planners": list(PLANNERS),
        "auto_dispatch": not gcs.auto_held,
        "uptime_s": round(loop.time() - gcs.started_s, 3),
        "grid": {
            "width": gcs.grid.width,
            "height": gcs.grid.height,
            "cell_size_m": gcs.grid.resolution_m,
        },
        "vehicles": {
            str(s): {"link": t.state.link, "mode": t.state.mode, "incident": t.incident}
            for s, t in sorted(gcs.vehicles.items())
        },
        "incidents": dict(sorted(states.items())),
        "alerts": dict(sorted(gcs.intake.counts.items())),
        "links": {
            connection: "up"
            if any(t.connection == connection and t.connected for t in gcs.vehicles.values())
            else "down"
            for connection in gcs.config.connections
        },
        "obstacles_reported": len(gcs.obstacles),
        "state_file": gcs.config.state_file,
    }


async def _incidents(gcs: GroundControl, request: dict[str, Any]) -> dict[str, Any]:
    return gcs.book.payload(gcs.clock_ns())


async def _vehicles(gcs: GroundControl, request: dict[str, Any]) -> dict[str, Any]:
    return {"vehicles": [gcs.vehicle_json(s) for s in sorted(gcs.vehicles)]}


def _release(gcs: GroundControl, incident_id: str | None, sysid: int, reason: str) -> None:
    """Take a vehicle off its incident: the last one off puts it back for another vehicle."""
    if incident_id is None:
        return
    gcs.leave(incident_id, sysid, reason=reason)
    gcs.touch(dispatch_=True, book=True)


def _stop_task(gcs: GroundControl, sysid: int) -> None:
    t = gcs.vehicles[sysid]
    if t.task is not None:
        t.task.cancel()
        t.task = None


async def _dispatch(gcs: GroundControl, request: dict[str, Any]) -> dict[str, Any]:
    sysid = _vehicle(gcs, request)
    assert sysid is not None
    if ("incident" in request) == ("cell" in request):
        raise OperatorError(code="bad_request", detail="give either an incident or a cell")
    t = gcs.vehicles[sysid]
    start = gcs.vehicle_cell(sysid)
    if t.state.link != "ok" or start is None or not gcs.grid.in_bounds(start):
        where = "its position is unknown" if start is None else f"it is at {start}"
        raise OperatorError(
            code="vehicle_unavailable", detail=f"vehicle {sysid} link {t.state.link}, {where}"
        )
    incident: Incident | None
    if "incident" in request:
        incident = gcs.book.get(request["incident"])
        if incident is None:
            raise OperatorError(
                code="unknown_incident", detail=f"no incident {request['incident']!r}"
            )
    else:
        cell = _cell(gcs, request["cell"])
        incident = gcs.book.at(cell)
        if incident is None:
            now = gcs.clock_ns()
            filed = gcs.book.add(
                Alert(
                    cell=cell,
                    seq=0,
                    stamp_ns=now,
                    sim_s=0.0,
                    temperature_c=0.0,
                    rule="operator",
                    via="operator",
                    received_ns=now,
                )
            )
            incident = filed.incident
            gcs.intake.restore([cell], stamp_ns=now)
            gcs.touch(world=True, book=True)
    if incident.state is S.OUT:
        raise OperatorError(code="bad_request", detail=f"incident {incident.id} is already out")
    # A fire that takes several vehicles (gcs._app.GroundControl.wanted) keeps those on it, and
    # this one works a part of it apart from theirs; a one-vehicle fire changes vehicle.
    joining = _joins(gcs, incident, sysid)
    apart = gcs.held_cells(incident, but=sysid) if joining else ()
    grid = gcs._planning_grid()
    fire = gcs.book.fire(incident)
    found = await asyncio.to_thread(
        approach_or_reason, grid, start, fire, planner=gcs.planner, apart_from=apart,
        spacing=gcs.spacing(),
    )  # fmt: skip
    if isinstance(found, NoApproach) and apart:  # the operator insists: any other free cell
        found = await asyncio.to_thread(
            approach_or_reason, grid, start, fire, planner=gcs.planner,
            apart_from=apart,
        )  # fmt: skip
    if isinstance(found, NoApproach):
        raise OperatorError(code="no_path", detail=f"vehicle {sysid} to {incident.id}: "
                            f"{found.reason}")  # fmt: skip
    # Re-read: the world may have moved while the path was planned.
    incident = gcs.book.get(incident.id)
    assert incident is not None
    joining = joining and _joins(gcs, incident, sysid)
    if not joining:
        for other in incident.vehicles:
            if other != sysid and gcs.vehicles.get(other) is not None:
                _stop_task(gcs, other)
                gcs._free(other, needs_home=True)
    if t.incident is not None and t.incident != incident.id:
        _release(gcs, t.incident, sysid, f"operator moved vehicle {sysid} to {incident.id}")
    _stop_task(gcs, sysid)
    if not joining and incident.state in WITH_VEHICLE:
        incident = gcs.book.move(incident.id, S.NEW, reason=None)
    t.held = t.recalled = False
    gcs._refused.pop(incident.id, None)
    gcs._failed.pop(incident.id, None)
    if not gcs._start_mission(sysid, incident, found, 0.0):
        raise OperatorError(
            code="vehicle_refused", detail=f"no mission could be built for {incident.id}"
        )
    assert t.mission is not None
    return {
        "incident": incident.id,
        "vehicle": sysid,
        "cost": found.cost,
        "length_m": found.length_m,
        "approach_cell": list(found.goal),
        "mission_items": len(t.mission.items),
    }


def _joins(gcs: GroundControl, incident: Incident, sysid: int) -> bool:
    """Does ``sysid`` sent to ``incident`` join the vehicles there (rather than replace)?"""
    others = [v for v in incident.vehicles if v != sysid]
    return (
        bool(others)
        and incident.state in WITH_VEHICLE
        and incident.checking_since_ns is None
        and gcs.wanted(incident) > 1
    )


async def _recall(gcs: GroundControl, request: dict[str, Any]) -> dict[str, Any]:
    sysid = _vehicle(gcs, request)
    assert sysid is not None
    t = gcs.vehicles[sysid]
    released = t.incident
    _stop_task(gcs, sysid)
    _release(gcs, released, sysid, f"vehicle {sysid} recalled by the operator")
    t.incident, t.mission, t.recalled, t.needs_home, t.arrived = None, None, True, False, False
    await t.control.return_to_launch()
    return {"vehicle": sysid, "released_incident": released}


async def _hold(gcs: GroundControl, request: dict[str, Any]) -> dict[str, Any]:
    sysid = _vehicle(gcs, request, required=False)
    if sysid is None:
        gcs.auto_held = True
        gcs.touch(book=True)
        return {"auto_dispatch": False}
    t = gcs.vehicles[sysid]
    await t.control.set_mode("HOLD")
    t.held = True
    return {"vehicle": sysid, "held": True, "incident": t.incident}


async def _resume(gcs: GroundControl, request: dict[str, Any]) -> dict[str, Any]:
    sysid = _vehicle(gcs, request, required=False)
    if sysid is None:
        gcs.auto_held = False
        gcs.touch(dispatch_=True, book=True)
        return {"auto_dispatch": True}
    t = gcs.vehicles[sysid]
    if t.incident is not None and t.mission is not None and t.state.mode != "AUTO":
        await t.control.set_mode("AUTO")
    t.held = t.recalled = False
    gcs.touch(dispatch_=True)
    return {"vehicle": sysid, "held": False, "incident": t.incident}


async def _replan(gcs: GroundControl, request: dict[str, Any]) -> dict[str, Any]:
    sysid = _vehicle(gcs, request, required=False)
    blocked = [_cell(gcs, c) for c in request.get("blocked", [])]
    if sysid is not None and gcs.vehicles[sysid].mission is None:
        raise OperatorError(code="bad_request", detail=f"vehicle {sysid} has no mission to replan")
    added = [c for c in blocked if c not in gcs.obstacles]
    gcs.obstacles.update(blocked)
    gcs.bump_generation()
    replanned = await gcs._check_paths(force=() if sysid is None else (sysid,))
    gcs.touch(dispatch_=True, book=True)
    return {"replanned": replanned, "obstacles_added": [list(c) for c in added]}


async def _planner(gcs: GroundControl, request: dict[str, Any]) -> dict[str, Any]:
    from gcs._app import replace_planner

    if "planner" in request:
        replace_planner(gcs, request["planner"])
        gcs.touch(book=True)
    return {"planner": gcs.planner, "planners": list(PLANNERS)}


def _locked(handler: Handler) -> Handler:
    """Run a command that changes assignments between decision rounds, never inside one."""

    async def run(gcs: GroundControl, request: dict[str, Any]) -> dict[str, Any]:
        async with gcs.decision_lock:
            return await handler(gcs, request)

    return run


_HANDLERS: dict[str, Handler] = {
    "status": _status,
    "incidents": _incidents,
    "vehicles": _vehicles,
    "dispatch": _locked(_dispatch),
    "recall": _locked(_recall),
    "hold": _hold,
    "resume": _resume,
    "replan": _locked(_replan),
    "planner": _planner,
}
