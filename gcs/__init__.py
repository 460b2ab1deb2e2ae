"""Ground control: alert intake, incidents, dispatch, the vehicle link and the operator CLI.

The names below are imported on first use (PEP 562 ``__getattr__``), not when the package is:
``gcs.cli`` lives inside this package, and ``fireline --help`` must not wait for numpy, the
planners and the JSON Schema catalogue to load. Type checkers see ordinary imports.
"""

import importlib as _importlib
from typing import TYPE_CHECKING as _TYPE_CHECKING
from typing import Any as _Any

if _TYPE_CHECKING:
    from gcs._alerts import Alert, AlertIntake, Refused, Rejection
    from gcs._app import (
        DecisionTiming,
        GcsConfig,
        GroundControl,
        MissionAccepted,
        VehicleFactory,
        run_ground_control,
    )
    from gcs._dispatch import (
        Assignment,
        AssignmentRule,
        Busy,
        Decision,
        DispatchProblem,
        NoApproach,
        approach,
        cells_per_pump,
        dispatch,
        nearest_by_path_cost,
        planning_grid,
        spacing_cells,
        vehicles_wanted,
    )
    from gcs._errors import (
        AlertError,
        CommandError,
        GcsError,
        IncidentStateError,
        LinkError,
        MissionTransferError,
        OperatorError,
    )
    from gcs._fire_mission import (
        MissionBuilder,
        PlannedMission,
        fire_mission_from_items,
        fire_response_builder,
        interim_fire_mission,
    )
    from gcs._incidents import Incident, IncidentBook, IncidentState
    from gcs._replan import Cut, path_cut
    from gcs._signing import NodeKeys, sign_alert
    from gcs._vehicle import (
        ItemReached,
        StateChanged,
        StatusText,
        VehicleControl,
        VehicleEvent,
        VehicleState,
    )

_WHERE = {
    "AlertError": "gcs._errors",
    "AlertIntake": "gcs._alerts",
    "Assignment": "gcs._dispatch",
    "AssignmentRule": "gcs._dispatch",
    "Busy": "gcs._dispatch",
    "CommandError": "gcs._errors",
    "Cut": "gcs._replan",
    "Decision": "gcs._dispatch",
    "DecisionTiming": "gcs._app",
    "DispatchProblem": "gcs._dispatch",
    "GcsConfig": "gcs._app",
    "GcsError": "gcs._errors",
    "GroundControl": "gcs._app",
    "Incident": "gcs._incidents",
    "IncidentBook": "gcs._incidents",
    "IncidentState": "gcs._incidents",
    "IncidentStateError": "gcs._errors",
    "ItemReached": "gcs._vehicle",
    "LinkError": "gcs._errors",
    "MissionAccepted": "gcs._app",
    "MissionBuilder": "gcs._fire_mission",
    "MissionTransferError": "gcs._errors",
    "NoApproach": "gcs._dispatch",
    "NodeKeys": "gcs._signing",
    "OperatorError": "gcs._errors",
    "PlannedMission": "gcs._fire_mission",
    "Refused": "gcs._alerts",
    "Rejection": "gcs._alerts",
    "StateChanged": "gcs._vehicle",
    "StatusText": "gcs._vehicle",
    "VehicleControl": "gcs._vehicle",
    "VehicleEvent": "gcs._vehicle",
    "VehicleFactory": "gcs._app",
    "VehicleState": "gcs._vehicle",
    "approach": "gcs._dispatch",
    "cells_per_pump": "gcs._dispatch",
    "dispatch": "gcs._dispatch",
    "fire_mission_from_items": "gcs._fire_mission",
    "interim_fire_mission": "gcs._fire_mission",
    "fire_response_builder": "gcs._fire_mission",
    "nearest_by_path_cost": "gcs._dispatch",
    "path_cut": "gcs._replan",
    "planning_grid": "gcs._dispatch",
    "run_ground_control": "gcs._app",
    "sign_alert": "gcs._signing",
    "spacing_cells": "gcs._dispatch",
    "vehicles_wanted": "gcs._dispatch",
    "Alert": "gcs._alerts",
}

__all__ = [
    "Alert",
    "AlertError",
    "AlertIntake",
    "Assignment",
    "AssignmentRule",
    "Busy",
    "CommandError",
    "Cut",
    "Decision",
    "DecisionTiming",
    "DispatchProblem",
    "GcsConfig",
    "GcsError",
    "GroundControl",
    "Incident",
    "IncidentBook",
    "IncidentState",
    "IncidentStateError",
    "ItemReached",
    "LinkError",
    "MissionAccepted",
    "MissionBuilder",
    "MissionTransferError",
    "NoApproach",
    "NodeKeys",
    "OperatorError",
    "PlannedMission",
    "Refused",
    "Rejection",
    "StateChanged",
    "StatusText",
    "VehicleControl",
    "VehicleEvent",
    "VehicleFactory",
    "VehicleState",
    "approach",
    "cells_per_pump",
    "dispatch",
    "fire_mission_from_items",
    "fire_response_builder",
    "interim_fire_mission",
    "nearest_by_path_cost",
    "path_cut",
    "planning_grid",
    "run_ground_control",
    "sign_alert",
    "spacing_cells",
    "vehicles_wanted",
]


def __getattr__(name: str) -> _Any:
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'gcs' has no attribute {name!r}")
    value = getattr(_importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
