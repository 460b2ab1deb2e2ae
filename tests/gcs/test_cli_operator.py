"""Operator commands when nothing answers, and the watch view's drawing."""

from __future__ import annotations

from gcs.cli import main
from gcs.cli._watch import _Picture, render
from logs import free_tcp_endpoint


def test_no_ground_control_at_that_site_says_so(capsys):
    endpoint = free_tcp_endpoint()  # nothing listens there
    assert main(["status", "--connect", endpoint, "--timeout", "1"]) == 3
    err = capsys.readouterr().err
    assert "no answer from ground control at site 'drill'" in err and endpoint in err
    assert main(["ignite", "3,4", "--connect", endpoint, "--timeout", "1"]) == 3
    assert "the simulator" in capsys.readouterr().err


def test_bad_cells_are_refused_before_anything_is_sent(capsys):
    try:
        main(["ignite", "three,4"])
    except SystemExit as exc:
        assert exc.code == 2
    assert "'three,4'" in capsys.readouterr().err


def test_watch_draws_vehicles_over_fire_over_paths():
    p = _Picture(width=6, height=3, sim_s=12.5, burning=[(4, 2), (5, 2)], burnt=3)
    p.vehicles[1] = {
        "cell": [0, 0],
        "path": [[0, 0], [1, 1], [4, 2]],
        "link": "ok",
        "mode": "AUTO",
        "armed": True,
        "incident": "F1",
    }
    p.incidents = [{"id": "F1", "state": "en_route", "cells": [[4, 2], [5, 2], [5, 1]]}]
    lines = render(p, columns=80).splitlines()
    # North at the top: fire over the incident and the path; the vehicle over its path.
    assert lines[:3] == ["....^^", ".+...F", "1....."]
    assert "drill time    12.5 s" in lines[3] and "burning 2" in lines[3]
    assert "vehicle 1: ok AUTO armed incident F1" in lines[4]


def test_watch_scales_a_large_map_down_to_the_terminal():
    p = _Picture(width=1000, height=500)
    p.vehicles[2] = {"cell": [999, 0], "link": "ok", "mode": "HOLD", "armed": False}
    lines = render(p, columns=100).splitlines()
    assert len(lines[0]) == 100 and lines[49][-1] == "2"
    assert "scale 1:10" in lines[50]
