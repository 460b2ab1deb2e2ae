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
over the successful trials; the three clients take turns going first from one seed to the next,
and a second table gives Fireline's times over MAVSDK's (the ratio of the medians, and the
median of the ratios of pairs run back to back on one seed). Run::

    PYTHONPATH=$PWD python benchmarks/upload.py --trials 5 --clean-trials 9 --markdown

``--loop-hz 50`` paces the rover like ArduPilot Rover (``fireline sitl --loop-hz``: MAVLink is
handled once per 50 Hz main-loop tick), so the vehicle sets the pace instead of the client.
``--trace`` has the rover record when it wrote each MISSION_REQUEST and read each item
(``fireline sitl --mission-trace``, ``time.monotonic_ns``, the clock both processes share) and
adds a table of the client's reaction per item as the rover saw it: request written to the
item read, and the rover's own turn, item read to the next request written.

``--where N`` instead times Fireline's path for each item inside the client, over uploads of
N items to an unpaced rover (``--pin ROVER_CPU CLIENT_CPU`` pins the two processes)::

    PYTHONPATH=$PWD python benchmarks/upload.py --where 500 --uploads 4 [--pin 0 1]
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import dataclasses
import faulthandler
import json
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import AsyncIterator, Iterator
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

_HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(_HERE.parent))  # the checkout's packages (and tests' helpers) first

from gcs.link import MavsdkMissionRaw, connect  # noqa: E402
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
    loop_hz: float = 0.0  # the rover's --loop-hz; 0: unpaced
    # From the rover's trace (--trace), in us: the client's reaction per item, median and 90th
    # percentile, and the rover's turn (item read to next request written), median.
    reaction_us: float = float("nan")
    reaction_p90_us: float = float("nan")
    rover_turn_us: float = float("nan")
    # CPU time per item during the timed call: the client's process (every thread: MAVSDK
    # works in its own C++ threads) and the rover's process, in us.
    client_cpu_us: float = float("nan")
    rover_cpu_us: float = float("nan")
    # Fireline's Upload machine: its timeouts (each one resends items; on a clean link a
    # timeout is a stall longer than the RTO, such as a process waiting for a core). -1: MAVSDK.
    timeouts: int = -1


@contextlib.contextmanager
def rover_process(
    loss: float,
    seed: int,
    *,
    loop_hz: float = 0.0,
    trace: str | None = None,
    cpu: int | None = None,
) -> Iterator[tuple[int, int]]:
    """``fireline sitl`` on a free loopback port; yields the port and the process's PID, ends
    the process by PID (which writes the trace, if asked for)."""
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
    if loop_hz:
        argv += ["--loop-hz", str(loop_hz)]
    if trace is not None:
        argv += ["--mission-trace", trace]
    proc = subprocess.Popen(
        argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env={**os.environ}
    )
    if cpu is not None:
        os.sched_setaffinity(proc.pid, {cpu})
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
        yield port, proc.pid
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        if proc.stderr:
            proc.stderr.close()


def process_cpu_ns(pid: int) -> int:
    """CPU time a process has used so far, every thread, in ns (``/proc/PID/task/*/schedstat``:
    the kernel's own count, not rounded to clock ticks as ``/proc/PID/stat`` is)."""
    total = 0
    for task in os.listdir(f"/proc/{pid}/task"):
        path = f"/proc/{pid}/task/{task}/schedstat"
        with contextlib.suppress(OSError), open(path, encoding="ascii") as f:  # thread ended?
            total += int(f.read().split()[0])
    return total


@dataclass(frozen=True, slots=True, kw_only=True)
class Timed:
    """One timed call: wall time, and the CPU both processes used meanwhile."""

    seconds: float
    client_cpu_s: float
    rover_cpu_s: float
    timeouts: int = -1


@contextlib.asynccontextmanager
async def timed(rover_pid: int) -> AsyncIterator[list[Timed]]:
    """Times the body: wall clock, the client process's CPU (``time.process_time``, every
    thread) and the rover's; the result is put in the yielded list."""
    out: list[Timed] = []
    rover, cpu, began = process_cpu_ns(rover_pid), time.process_time(), time.perf_counter()
    yield out
    seconds = time.perf_counter() - began
    out.append(
        Timed(
            seconds=seconds,
            client_cpu_s=time.process_time() - cpu,
            rover_cpu_s=(process_cpu_ns(rover_pid) - rover) / 1e9,
        )
    )


async def _read_back(port: int) -> list[ItemInt]:
    async with connect(f"tcp:127.0.0.1:{port}", timeout_s=20) as vehicle:
        return await vehicle.download_raw()


def _matches(stored: list[ItemInt], sent: list[ItemInt]) -> bool:
    return len(stored) == len(sent) and all(
        (a.x, a.y, a.command) == (b.x, b.y, b.command)
        for a, b in zip(stored[1:], sent[1:], strict=True)
    )


async def _fireline(port: int, pid: int, items: list[ItemInt], verify: bool) -> Timed:
    async with connect(f"tcp:127.0.0.1:{port}", timeout_s=20) as vehicle:
        async with timed(pid) as result:
            machine = await vehicle.upload_only(items)
            if verify:
                await vehicle.download_raw()
        return dataclasses.replace(result[0], timeouts=machine.timeouts)


async def _mavsdk(port: int, pid: int, items: list[ItemInt]) -> Timed:
    async with MavsdkMissionRaw(f"tcp:127.0.0.1:{port}", timeout_s=20) as client:
        async with timed(pid) as result:
            await client.upload(items, MissionType.MISSION)
        return result[0]


def reaction(trace_lines: list[str]) -> tuple[float, float, float]:
    """From the rover's trace of an upload: the client's reaction to each request (the first
    request for item k written to the first item k read after it), median and 90th percentile,
    and the rover's turn (item k read to the first request for k + 1 written), median; in us.

    >>> lines = [
    ...     '{"kind": "request", "seq": 0, "mission_type": 0, "link": 0, "stamp_ns": 0}',
    ...     '{"kind": "item", "seq": 0, "mission_type": 0, "link": 0, "stamp_ns": 50000}',
    ...     '{"kind": "request", "seq": 1, "mission_type": 0, "link": 0, "stamp_ns": 80000}',
    ...     '{"kind": "item", "seq": 1, "mission_type": 0, "link": 0, "stamp_ns": 150000}',
    ... ]
    >>> reaction(lines)
    (60.0, 70.0, 30.0)
    """
    requested: dict[int, int] = {}
    read: dict[int, int] = {}
    for line in trace_lines:
        e = json.loads(line)
        if e["mission_type"] != 0:
            continue
        if e["kind"] == "request":
            requested.setdefault(e["seq"], e["stamp_ns"])
        elif e["seq"] in requested and e["stamp_ns"] >= requested[e["seq"]]:
            read.setdefault(e["seq"], e["stamp_ns"])
    answers = sorted((read[k] - requested[k]) / 1e3 for k in read)
    turns = [(requested[k + 1] - read[k]) / 1e3 for k in read if k + 1 in requested]
    if not answers:
        return float("nan"), float("nan"), float("nan")
    p90 = answers[min(len(answers) - 1, int(0.9 * len(answers)))]
    turn = statistics.median(turns) if turns else float("nan")
    return statistics.median(answers), p90, turn


def run_trial(
    client: str,
    n: int,
    loss: float,
    seed: int,
    timeout_s: float,
    *,
    loop_hz: float = 0.0,
    trace: bool = False,
) -> Trial:
    with tempfile.TemporaryDirectory(prefix="fireline-upload-") as tmp:
        trace_path = os.path.join(tmp, "trace.jsonl") if trace else None
        t = _run_trial(client, n, loss, seed, timeout_s, loop_hz=loop_hz, trace=trace_path)
        if trace_path is None or not os.path.exists(trace_path):
            return t
        with open(trace_path, encoding="utf-8") as f:
            median, p90, turn = reaction(f.read().splitlines())
    return dataclasses.replace(t, reaction_us=median, reaction_p90_us=p90, rover_turn_us=turn)


def _run_trial(
    client: str,
    n: int,
    loss: float,
    seed: int,
    timeout_s: float,
    *,
    loop_hz: float,
    trace: str | None,
) -> Trial:
    items = wire(n)
    with rover_process(loss, seed, loop_hz=loop_hz, trace=trace) as (port, pid):
        if client == "mavsdk":
            job = _mavsdk(port, pid, items)
        else:
            job = _fireline(port, pid, items, verify=client == "fireline+verify")
        # A trial that hangs past its own timeouts (a client stuck in a blocking call) prints
        # where every thread is, instead of stalling the run in silence.
        faulthandler.dump_traceback_later(3 * timeout_s + 30)
        try:
            result = asyncio.run(asyncio.wait_for(job, timeout_s))
        except Exception as exc:  # GcsError, TimeoutError, or MAVSDK's own errors
            faulthandler.cancel_dump_traceback_later()
            return Trial(
                client=client,
                items=n,
                loss=loss,
                seed=seed,
                ok=False,
                seconds=float("nan"),
                error=f"{type(exc).__name__}: {exc}"[:200],
                loop_hz=loop_hz,
            )
        # What the rover now holds, read with Fireline's client (untimed; it copes with the
        # same loss): a client that reports success must have delivered every item.
        stored = asyncio.run(asyncio.wait_for(_read_back(port), timeout_s))
        faulthandler.cancel_dump_traceback_later()
    ok = _matches(stored, items)
    return Trial(
        client=client,
        items=n,
        loss=loss,
        seed=seed,
        ok=ok,
        seconds=result.seconds,
        error="" if ok else "reported success, but the rover holds other items",
        loop_hz=loop_hz,
        client_cpu_us=result.client_cpu_s / n * 1e6,
        rover_cpu_us=result.rover_cpu_s / n * 1e6,
        timeouts=result.timeouts,
    )


def where(n: int, uploads: int, pin: tuple[int, int] | None) -> str:
    """Fireline's path for each item, timed inside the client (``--where``).

    Wraps, for the measurement only, the loop's ``select``, the TCP protocol's
    ``buffer_updated`` and ``MavlinkLink._write`` with ``perf_counter_ns`` stamps: select
    returned -> the bytes reach the link; -> the reply is handed to the socket; the ``send``
    system call; -> the read's callback returns (the tracking);
    -> back in ``select``. Also the client thread's CPU time and the loop's iterations per
    item, and the rover's trace (its reaction and turn as in ``--trace``).
    """
    from gcs.link import _link  # private on purpose: the benchmark instruments it

    clock = time.perf_counter_ns
    stamp = {"select": 0, "read": 0, "written": 0, "read_end": 0}
    spans: dict[str, list[int]] = {
        "select returned -> bytes reach the link": [],
        "-> reply handed to the socket": [],
        "send() system call": [],
        "-> read callback returns (tracking)": [],
        "-> back in select()": [],
    }
    names = list(spans)
    on = [False]
    buffer_updated = _link._Stream.buffer_updated
    write = _link.MavlinkLink._write

    def timed_buffer_updated(self: Any, nbytes: int) -> None:
        t = clock()
        if on[0]:
            spans[names[0]].append(t - stamp["select"])
        stamp["read"] = t
        buffer_updated(self, nbytes)
        t = clock()
        if on[0] and stamp["written"] > stamp["read"]:
            spans[names[3]].append(t - stamp["written"])
        stamp["read_end"] = t

    def timed_write(self: Any, data: bytes) -> bool:
        t = clock()
        ok = write(self, data)
        t2 = clock()
        if on[0]:
            spans[names[1]].append(t - stamp["read"])
            spans[names[2]].append(t2 - t)
        stamp["written"] = t2
        return ok

    async def run(port: int) -> tuple[float, float]:
        loop = asyncio.get_running_loop()
        selector: Any = loop._selector  # type: ignore[attr-defined]
        select, run_once = selector.select, loop._run_once  # type: ignore[attr-defined]
        turns = [0]

        def timed_select(timeout: float | None = None) -> Any:
            if on[0] and stamp["read_end"] > stamp["select"]:
                spans[names[4]].append(clock() - stamp["read_end"])
            events = select(timeout)
            stamp["select"] = clock()
            return events

        def counted_run_once() -> None:
            turns[0] += 1
            run_once()

        selector.select = timed_select
        loop._run_once = counted_run_once  # type: ignore[attr-defined]
        items = wire(n)
        async with connect(f"tcp:127.0.0.1:{port}", timeout_s=20) as vehicle:
            await asyncio.sleep(0.3)
            on[0], began, iterations = True, time.thread_time(), turns[0]
            for _ in range(uploads):
                await vehicle.upload_only(items)
            on[0] = False
            cpu_us = (time.thread_time() - began) / (n * uploads) * 1e6
            return cpu_us, (turns[0] - iterations) / (n * uploads)

    _link._Stream.buffer_updated = timed_buffer_updated  # type: ignore[method-assign]
    _link.MavlinkLink._write = timed_write  # type: ignore[method-assign]
    before = os.sched_getaffinity(0)
    try:
        if pin is not None:
            os.sched_setaffinity(0, {pin[1]})
        with tempfile.TemporaryDirectory(prefix="fireline-upload-") as tmp:
            trace = os.path.join(tmp, "trace.jsonl")
            with rover_process(0.0, 0, trace=trace, cpu=None if pin is None else pin[0]) as (
                port,
                _,
            ):
                cpu_us, per_item = asyncio.run(run(port))
            with open(trace, encoding="utf-8") as f:
                answer, p90, turn = reaction(f.read().splitlines())
    finally:
        os.sched_setaffinity(0, before)
        _link._Stream.buffer_updated = buffer_updated  # type: ignore[method-assign]
        _link.MavlinkLink._write = write  # type: ignore[method-assign]
    rows = ["| per item (median / p90) | us |", "|---|---:|"]
    for name, values in spans.items():
        values.sort()
        p = values[min(len(values) - 1, int(0.9 * len(values)))]
        rows.append(f"| {name} | {statistics.median(values) / 1e3:.1f} / {p / 1e3:.1f} |")
    rows.append(f"| client thread CPU time | {cpu_us:.1f} |")
    rows.append(f"| event loop iterations | {per_item:.2f} |")
    rows.append(
        f"| rover: request written -> item read (median / p90) | {answer:.1f} / {p90:.1f} |"
    )
    rows.append(f"| rover: item read -> next request written (median) | {turn:.1f} |")
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--trials", type=int, default=5)
    parser.add_argument(
        "--clean-trials",
        type=int,
        default=0,
        metavar="N",
        help="trials for the 0 %% loss cells (default: --trials); the clean link's timings are "
        "the noisiest on a shared machine and the goal's test",
    )
    parser.add_argument("--sizes", type=int, nargs="+", default=list(SIZES))
    parser.add_argument("--losses", type=float, nargs="+", default=list(LOSSES))
    parser.add_argument("--clients", nargs="+", default=list(CLIENTS), choices=CLIENTS)
    parser.add_argument("--timeout", type=float, default=180.0, help="per trial, seconds")
    parser.add_argument(
        "--loop-hz",
        type=float,
        default=0.0,
        metavar="N",
        help="pace the rover like ArduPilot: MAVLink handled at N loop ticks a second "
        "(Rover: 50); default 0, at once",
    )
    parser.add_argument(
        "--trace",
        action="store_true",
        help="time each client's reaction to every request as the rover sees it",
    )
    parser.add_argument(
        "--where",
        type=int,
        metavar="N",
        help="time Fireline's path per item inside the client, uploading N items",
    )
    parser.add_argument("--uploads", type=int, default=4, help="with --where: how many")
    parser.add_argument(
        "--pin",
        type=int,
        nargs=2,
        metavar=("ROVER_CPU", "CLIENT_CPU"),
        help="with --where: pin the rover and the client to these CPUs",
    )
    parser.add_argument("--json", metavar="FILE", help="also write every trial as JSON")
    parser.add_argument("--markdown", action="store_true", help="print a Markdown table")
    args = parser.parse_args(argv)
    if args.where:
        load_before = os.getloadavg()
        print(where(args.where, args.uploads, tuple(args.pin) if args.pin else None))
        print()
        print(f"Load average before: {load_before[0]:.1f}; after: {os.getloadavg()[0]:.1f}.")
        return 0

    trials: list[Trial] = []
    load_before = os.getloadavg()
    for n in args.sizes:
        for loss in args.losses:
            count = args.clean_trials if loss == 0 and args.clean_trials else args.trials
            for seed in range(count):
                # The clients take turns going first, so that a drift in the machine's load
                # during a cell does not favour one of them.
                order = args.clients if seed % 2 == 0 else args.clients[::-1]
                for client in order:
                    t = run_trial(
                        client,
                        n,
                        loss,
                        seed,
                        args.timeout,
                        loop_hz=args.loop_hz,
                        trace=args.trace,
                    )
                    trials.append(t)
                    traced = f" reaction {t.reaction_us:7.1f} us" if args.trace else ""
                    traced += f" cpu/item {t.client_cpu_us:5.0f} rover {t.rover_cpu_us:5.0f} us"
                    traced += f" timeouts {t.timeouts}" if t.timeouts >= 0 else ""
                    print(
                        f"{client:16} {n:4} items {loss:4.0%} seed {seed}: "
                        f"{'ok' if t.ok else 'FAIL'} {t.seconds:7.3f} s{traced} {t.error[:60]}",
                        file=sys.stderr,
                        flush=True,
                    )
    if args.json:
        with open(args.json, "w") as f:
            json.dump([asdict(t) for t in trials], f, indent=1)
    load_after = os.getloadavg()
    if args.markdown:
        print(table(trials, args.clients))
        if "mavsdk" in args.clients:
            print()
            print(ratios(trials, [c for c in args.clients if c != "mavsdk"]))
        print()
        print(cpu_table(trials, args.clients))
        if args.trace:
            print()
            print(reactions(trials, args.clients))
        print()
        print(
            f"Load average (1, 5, 15 min) before: {', '.join(f'{x:.1f}' for x in load_before)}; "
            f"after: {', '.join(f'{x:.1f}' for x in load_after)}."
        )
    return 0


def ratios(trials: list[Trial], clients: list[str]) -> str:
    """Each Fireline client against MAVSDK: the ratio of the medians, and the median of the
    ratios of the pairs run back to back on the same seed (both successful)."""
    head = "| items | loss | " + " | ".join(
        f"{c} / mavsdk (medians) | {c} / mavsdk (median of pairs)" for c in clients
    )
    rows = [head + " |", "|---:|---:|" + "---:|---:|" * len(clients)]
    for n, loss in sorted({(t.items, t.loss) for t in trials}):
        cell = [t for t in trials if (t.items, t.loss) == (n, loss) and t.ok]
        theirs = {t.seed: t.seconds for t in cell if t.client == "mavsdk"}
        row = [f"{n}", f"{loss:.0%}"]
        for c in clients:
            mine = {t.seed: t.seconds for t in cell if t.client == c}
            if mine and theirs:
                row.append(
                    f"{statistics.median(mine.values()) / statistics.median(theirs.values()):.2f}"
                )
            else:
                row.append("-")
            pairs = [mine[s] / theirs[s] for s in mine if s in theirs]
            row.append(f"{statistics.median(pairs):.2f}" if pairs else "-")
        rows.append("| " + " | ".join(row) + " |")
    return "\n".join(rows)


def cpu_table(trials: list[Trial], clients: list[str]) -> str:
    """Per cell and client, over the successful trials: the median CPU time per item of the
    client's process and of the rover's process during the timed call."""
    head = "| items | loss | " + " | ".join(
        f"{c} client CPU us/item | {c}: rover CPU us/item" for c in clients
    )
    rows = [head + " |", "|---:|---:|" + "---:|---:|" * len(clients)]
    for n, loss in sorted({(t.items, t.loss) for t in trials}):
        row = [f"{n}", f"{loss:.0%}"]
        for c in clients:
            mine = [t for t in trials if (t.client, t.items, t.loss) == (c, n, loss) and t.ok]
            if not mine:
                row += ["-", "-"]
                continue
            row.append(f"{statistics.median(t.client_cpu_us for t in mine):.0f}")
            row.append(f"{statistics.median(t.rover_cpu_us for t in mine):.0f}")
        rows.append("| " + " | ".join(row) + " |")
    return "\n".join(rows)


def reactions(trials: list[Trial], clients: list[str]) -> str:
    """Per cell and client, from the rover's traces of the successful trials: the medians over
    the trials of each trial's median and 90th percentile reaction, and of the rover's turn."""
    head = "| items | loss | rover | " + " | ".join(
        f"{c} reaction us (median / p90) | {c} rover turn us" for c in clients
    )
    rows = [head + " |", "|---:|---:|---:|" + "---:|---:|" * len(clients)]
    for n, loss in sorted({(t.items, t.loss) for t in trials}):
        cell = [t for t in trials if (t.items, t.loss) == (n, loss) and t.ok]
        hz = cell[0].loop_hz if cell else 0.0
        row = [f"{n}", f"{loss:.0%}", f"{hz:g} Hz" if hz else "unpaced"]
        for c in clients:
            mine = [t for t in cell if t.client == c and t.reaction_us == t.reaction_us]
            if not mine:
                row += ["-", "-"]
                continue
            med = statistics.median(t.reaction_us for t in mine)
            p90 = statistics.median(t.reaction_p90_us for t in mine)
            turn = statistics.median(t.rover_turn_us for t in mine)
            row += [f"{med:.0f} / {p90:.0f}", f"{turn:.0f}"]
        rows.append("| " + " | ".join(row) + " |")
    return "\n".join(rows)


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
