"""The drill's observer keeps, per incident, every vehicle sent to it and every one that fought
it, from the incident list as ground control publishes it (and from a list that names one
vehicle only, as before several could share a fire); an incident merged into another leaves it."""

from __future__ import annotations

from typing import Any

from gcs.cli._drill_observer import Observer
from logs import SimClock


def payload(*incidents: dict[str, Any]) -> dict[str, Any]:
    return {"version": 1, "stamp_ns": 1, "incidents": list(incidents)}


def incident(state: str, **fields: Any) -> dict[str, Any]:
    return {"id": "F1", "cells": [[3, 4]], "state": state, "first_seen_ns": 0,
            "reported_by": [[3, 4]], **fields}  # fmt: skip


def test_every_vehicle_sent_and_every_one_that_fought_is_kept() -> None:
    obs = Observer(site="s", clock=SimClock(epoch_ns=0, speedup=1.0))
    steps = [
        incident("assigned", vehicle=2, vehicles=[2], fought_by=[]),
        incident("en_route", vehicle=2, vehicles=[2, 1], fought_by=[]),
        incident("extinguishing", vehicle=2, vehicles=[2, 1], fought_by=[2]),
        incident("extinguishing", vehicle=1, vehicles=[1], fought_by=[2, 1]),
        incident("out", vehicle=1, vehicles=[], fought_by=[2, 1]),
    ]
    for step in steps:
        obs._incidents(payload(step))
    assert obs.incidents["F1"].report_fields() == {"vehicles": [2, 1], "vehicles_sent": [2, 1]}


def test_a_list_that_names_one_vehicle_only() -> None:
    obs = Observer(site="s", clock=SimClock(epoch_ns=0, speedup=1.0))
    obs._incidents(payload(incident("assigned", vehicle=1)))
    assert obs.incidents["F1"].report_fields() == {"vehicles": [], "vehicles_sent": [1]}
    obs._incidents(payload(incident("extinguishing", vehicle=1)))
    assert obs.incidents["F1"].report_fields() == {"vehicles": [1], "vehicles_sent": [1]}


def test_an_incident_merged_into_another_does_not_hold_the_drill_open() -> None:
    # Found in a loaded CI run: F7, filed and assigned a moment before its cells joined F1,
    # stayed "assigned" in the observer after ground control's list dropped it, and the drill
    # ran to its timeout with every fire out.
    obs = Observer(site="s", clock=SimClock(epoch_ns=0, speedup=1.0))
    f7 = {**incident("assigned", vehicle=2, vehicles=[2]), "id": "F7", "cells": [[9, 9]]}
    obs._incidents(payload(incident("extinguishing", vehicle=1, vehicles=[1]), f7))
    assert set(obs.incidents) == {"F1", "F7"}
    obs._incidents(payload(incident("extinguishing", vehicle=1, vehicles=[1, 2])))
    assert set(obs.incidents) == {"F1"}
    obs._incidents(payload(incident("out", vehicles=[], fought_by=[1, 2])))
    assert [i.state for i in obs.incidents.values()] == ["out"]
