"""Mission upload: Fireline's client against MAVSDK's ``mission_raw``, same rover, same run.

For each mission size and loss rate, each trial starts a fresh simulated rover
(``fireline sitl``, the ArduPilot Rover SITL stand-in, in its own process so that neither
client shares a Python interpreter with it) whose link drops that share of MAVLink messages in
both directions (``--drop P --impair-seed trial``), then times:

- ``fireline``: :meth:`MavlinkVehicle.upload_only`, done on the vehicle's MISSION_ACK (and, if
  that ACK was lost, on the read-back that settles it);
- ``fireline+verify``: the same upload followed by the full read-back (what ``upload`` and the
  CLI do);
- ``mavsdk``: MAVSDK 4 ``MissionRawAsync.upload_mission`` with its defaults.

A trial succeeds when the call returns without error and a read-back afterwards (Fireline's
client, untimed, over the same lossy link) finds exactly the items sent. Times are medians
over the successful trials. Run::

    PYTHONPATH=$PWD python benchmarks/upload.py --trials 5 --markdown
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import os
import socket
import statistics
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import asdict, dataclass
from pathlib import Path

# Run as a script, benchmarks/ is first on the path, and its planners.py would shadow the
# planners package: the repository root takes its place.
_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _HERE]
sys.path.insert(0, str(_HERE.parent))

from gcs.link import MavsdkMissionRaw, connect  # noqa: E402 (after the path fix)
from missions import Cmd, Frame, ItemInt, MissionItem, MissionType, to_item_int  # noqa: E402

HOME = (-35.363261, 149.165230)
SIZES = (10, 100, 500)
LOSSES = (0.0, 0.1, 0.2, 0.3)
CLIENTS = ("fireline", "fireline+verify", "mavsdk")


def wire(n: int) -> list[ItemInt]:
    """Home as item 0, then ``n - 1`` waypoints 1 m apart."""
    items = [
        MissionItem(command=Cmd.NAV_WAYPOINT, frame=Frame.GLOBAL, lat_deg=HOME[0], lon_deg=HOME[1])
    ]
    items += [
        MissionItem(command=Cmd.NAV_WAYPOINT, lat_deg=HOME[0] + i * 1e-5, lon_deg=HOME[1])
        for i in range(1, n)
    ]
    return [to_item_int(it, seq) for seq, it in enumerate(items)]


@dataclass(frozen=True, slots=True, kw_only=True)
class Trial:
    client: str
    items: int
    loss: float
    seed: int
    ok: bool
    seconds: float
    error: str


@contextlib.contextmanager
def rover_process(loss: float, seed: int) -> Iterator[int]:
    """``fireline sitl`` on a free loopback port; yields the port, ends the process by PID."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    argv = [
        sys.executable,
        "-c",
        "from gcs.cli._main import main; raise SystemExit(main())",
        "sitl",
        "--port",
        str(port),
        "--no-zenoh",
        "--drop",
        str(loss),
        "--impair-seed",
        str(seed),
    ]
    proc = subprocess.Popen(
        argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env={**os.environ}
    )
    try:
        deadline = time.monotonic() + 20
        while True:
            try:
                socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
                break
            except OSError:
                if proc.poll() is not None or time.monotonic() > deadline:
                    err = proc.stderr.read().decode() if proc.stderr else ""
                    raise RuntimeError(f"fireline sitl did not start: {err}") from None
                time.sleep(0.05)
        yield port
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        if proc.stderr:
            proc.stderr.close()


async def _read_back(port: int) -> list[ItemInt]:
    async with connect(f"tcp:127.0.0.1:{port}", timeout_s=20) as vehicle:
        return await vehicle.download_raw()


def _matches(stored: list[ItemInt], sent: list[ItemInt]) -> bool:
    return len(stored) == len(sent) and all(
        (a.x, a.y, a.command) == (b.x, b.y, b.command)
        for a, b in zip(stored[1:], sent[1:], strict=True)
    )


async def _fireline(port: int, items: list[ItemInt], verify: bool) -> float:
    async with connect(f"tcp:127.0.0.1:{port}", timeout_s=20) as vehicle:
        began = time.perf_counter()
        await vehicle.upload_only(items)
        if verify:
            await vehicle.download_raw()
        return time.perf_counter() - began


async def _mavsdk(port: int, items: list[ItemInt]) -> float:
    async with MavsdkMissionRaw(f"tcp:127.0.0.1:{port}", timeout_s=20) as client:
        began = time.perf_counter()
        await client.upload(items, MissionType.MISSION)
        return time.perf_counter() - began


def run_trial(client: str, n: int, loss: float, seed: int, timeout_s: float) -> Trial:
    items = wire(n)
    with rover_process(loss, seed) as port:
        if client == "mavsdk":
            job = _mavsdk(port, items)
        else:
            job = _fireline(port, items, verify=client == "fireline+verify")
        try:
            seconds = asyncio.run(asyncio.wait_for(job, timeout_s))
        except Exception as exc:  # GcsError, TimeoutError, or MAVSDK's own errors
            return Trial(
                client=client,
                items=n,
                loss=loss,
                seed=seed,
                ok=False,
                seconds=float("nan"),
                error=f"{type(exc).__name__}: {exc}"[:200],
            )
        # What the rover now holds, read with Fireline's client (untimed; it copes with the
        # same loss): a client that reports success must have delivered every item.
        stored = asyncio.run(asyncio.wait_for(_read_back(port), timeout_s))
    ok = _matches(stored, items)
    return Trial(
        client=client,
        items=n,
        loss=loss,
        seed=seed,
        ok=ok,
        seconds=seconds,
        error="" if ok else "reported success, but the rover holds other items",
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--trials", type=int, default=5)
    parser.add_argument("--sizes", type=int, nargs="+", default=list(SIZES))
    parser.add_argument("--losses", type=float, nargs="+", default=list(LOSSES))
    parser.add_argument("--clients", nargs="+", default=list(CLIENTS), choices=CLIENTS)
    parser.add_argument("--timeout", type=float, default=180.0, help="per trial, seconds")
    parser.add_argument("--json", metavar="FILE", help="also write every trial as JSON")
    parser.add_argument("--markdown", action="store_true", help="print a Markdown table")
    args = parser.parse_args(argv)

    trials: list[Trial] = []
    for n in args.sizes:
        for loss in args.losses:
            for seed in range(args.trials):
                for client in args.clients:
                    t = run_trial(client, n, loss, seed, args.timeout)
                    trials.append(t)
                    print(
                        f"{client:16} {n:4} items {loss:4.0%} seed {seed}: "
                        f"{'ok' if t.ok else 'FAIL'} {t.seconds:7.3f} s {t.error[:70]}",
                        file=sys.stderr,
                        flush=True,
                    )
    if args.json:
        with open(args.json, "w") as f:
            json.dump([asdict(t) for t in trials], f, indent=1)
    if args.markdown:
        print(table(trials, args.clients))
    return 0


def table(trials: list[Trial], clients: list[str]) -> str:
    head = "| items | loss | " + " | ".join(f"{c} ok | {c} median s" for c in clients) + " |"
    rule = "|---:|---:|" + "---:|---:|" * len(clients)
    rows = [head, rule]
    cells = sorted({(t.items, t.loss) for t in trials})
    for n, loss in cells:
        row = [f"{n}", f"{loss:.0%}"]
        for c in clients:
            mine = [t for t in trials if (t.client, t.items, t.loss) == (c, n, loss)]
            good = [t.seconds for t in mine if t.ok]
            row.append(f"{len(good)}/{len(mine)}")
            row.append(f"{statistics.median(good):.3f}" if good else "-")
        rows.append("| " + " | ".join(row) + " |")
    return "\n".join(rows)


if __name__ == "__main__":
    sys.exit(main())
