"""The drill across routers: every part its own process, joined only through Zenoh routers.

An ignition struck through ``sim/cmd/ignite`` must become a sensor alert, an incident, and a
mission the rover accepts -- with one router between all parts, with two routers linked to
each other (sensors on one, ground control on the other), and (as root, with ``ip``) with the
parts in separate network namespaces joined by veth pairs to a router namespace.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import uuid
from pathlib import Path

import pytest

from logs import free_tcp_endpoint

from ._routers_harness import Parts, run_probe, start_drill_parts


def _port() -> int:
    return int(free_tcp_endpoint().rsplit(":", 1)[1])


def _assert_chain(seen: dict[str, float]) -> None:
    assert seen["ignited_s"] <= seen["alert_s"] <= seen["accepted_s"], seen
    assert seen["incident_s"] <= seen["accepted_s"], seen
    assert seen["vehicle"] == 1, seen


def test_one_router_carries_the_whole_drill(tmp_path: Path) -> None:
    router = free_tcp_endpoint()
    parts = Parts(tmp_path)
    try:
        parts.start("router", ["router", "--listen", router])
        parts.wait_line("router", "router listening on")
        start_drill_parts(parts, sensors_router=router, control_router=router, sitl_port=_port())
        _assert_chain(run_probe(parts, router))
    finally:
        parts.stop_all()


def test_two_linked_routers_sensors_on_one_control_on_the_other(tmp_path: Path) -> None:
    field, control = free_tcp_endpoint(), free_tcp_endpoint()
    parts = Parts(tmp_path)
    try:
        parts.start("router-field", ["router", "--listen", field])
        parts.wait_line("router-field", "router listening on")
        parts.start("router-control", ["router", "--listen", control, "--connect", field])
        parts.wait_line("router-control", "router listening on")
        start_drill_parts(parts, sensors_router=field, control_router=control, sitl_port=_port())
        # The operator sits on ground control's router: the ignition crosses the link out,
        # the alert crosses it back.
        _assert_chain(run_probe(parts, control))
    finally:
        parts.stop_all()


def _ip(*args: str) -> None:
    subprocess.run(["ip", *args], check=True, capture_output=True)


@pytest.mark.skipif(
    not hasattr(os, "geteuid") or os.geteuid() != 0 or shutil.which("ip") is None,
    reason="network namespaces need root and iproute2's `ip` (run as root on Linux)",
)
def test_parts_in_separate_network_namespaces(tmp_path: Path) -> None:
    """Router in its own namespace; sensors, ground control and the operator each in theirs.

    Each part's namespace has a veth pair to the router's, on a /30 of 10.200.N.0 that exists
    only inside these namespaces; the rover and ground control share the control namespace
    (the vehicles' radios are local to ground control), MAVLink staying on its loopback.
    """
    tag = uuid.uuid4().hex[:6]
    hub = f"fl{tag}hub"
    spokes = {"field": 1, "control": 2, "console": 3}
    made: list[str] = []
    parts = Parts(tmp_path)
    try:
        _ip("netns", "add", hub)
        made.append(hub)
        _ip("-n", hub, "link", "set", "lo", "up")
        for name, n in spokes.items():
            ns = f"fl{tag}{name}"
            _ip("netns", "add", ns)
            made.append(ns)
            a, b = f"fl{tag}h{n}", f"fl{tag}s{n}"
            _ip("link", "add", a, "netns", hub, "type", "veth", "peer", "name", b, "netns", ns)
            _ip("-n", hub, "addr", "add", f"10.200.{n}.1/30", "dev", a)
            _ip("-n", ns, "addr", "add", f"10.200.{n}.2/30", "dev", b)
            for where, dev in ((hub, a), (ns, b), (ns, "lo")):
                _ip("-n", where, "link", "set", dev, "up")
        listen = [f"tcp/10.200.{n}.1:7447" for n in spokes.values()]
        parts.start(
            "router",
            ["router", *(arg for ep in listen for arg in ("--listen", ep))],
            ["ip", "netns", "exec", hub],
        )
        parts.wait_line("router", "router listening on")
        start_drill_parts(
            parts,
            sensors_router=listen[0],
            control_router=listen[1],
            sensors_prefix=["ip", "netns", "exec", f"fl{tag}field"],
            control_prefix=["ip", "netns", "exec", f"fl{tag}control"],
            sitl_port=_port(),
        )
        _assert_chain(run_probe(parts, listen[2], ["ip", "netns", "exec", f"fl{tag}console"]))
    finally:
        parts.stop_all()
        for ns in reversed(made):
            # Deleting a namespace deletes its end of each veth, and with it the pair.
            subprocess.run(["ip", "netns", "delete", ns], capture_output=True)
