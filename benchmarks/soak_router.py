"""Does a Zenoh router keep state per key? A drill has one alert key per forest cell (10,000 on a
100 x 100 forest), and the drill process is the router.

Starts a router (``logs.open_session``, router mode) in a child process, a publishing and a
subscribing session in this one (``--mode client``: every sample goes through the router;
``peer``: the two find each other through it and talk directly, as a drill's parts do), and puts
``--rounds`` rounds of ``--keys`` alerts: on as many distinct keys, or all on one key. After each
round the router reports its anonymous RSS and glibc's bytes in use (``mallinfo2``: what Zenoh's
Rust side allocates, since it uses the system allocator). A per-key cost shows as the distinct
run's first round growing more than the same-key run's.

    PYTHONPATH=$PWD .venv/bin/python benchmarks/soak_router.py --mode client
"""

from __future__ import annotations

import argparse
import ctypes
import json
import subprocess
import sys
import time
from pathlib import Path

from logs import ZenohOptions, free_tcp_endpoint, key, open_session

SITE = "soak"


class _MallInfo2(ctypes.Structure):
    _fields_ = [
        (n, ctypes.c_size_t)
        for n in (
            "arena", "ordblks", "smblks", "hblks", "hblkhd", "usmblks", "fsmblks", "uordblks",
            "fordblks", "keepcost",
        )
    ]  # fmt: skip


def _memory() -> dict[str, float]:
    libc = ctypes.CDLL("libc.so.6")
    libc.mallinfo2.restype = _MallInfo2
    m = libc.mallinfo2()
    anon = next(
        int(line.split()[1])
        for line in Path("/proc/self/status").read_text().splitlines()
        if line.startswith("RssAnon")
    )
    return {"rss_anon_mib": anon / 1024, "malloc_in_use_mib": (m.uordblks + m.hblkhd) / 2**20}


def _router(endpoint: str) -> None:
    """The child: a router that prints its memory each time it reads a line."""
    with open_session(ZenohOptions(site=SITE, mode="router", listen=(endpoint,))):
        print(json.dumps(_memory()), flush=True)
        for _ in sys.stdin:
            print(json.dumps(_memory()), flush=True)


def _run(mode: str, keys: int, rounds: int, distinct: bool) -> list[dict[str, float]]:
    endpoint = free_tcp_endpoint()
    router = subprocess.Popen(
        [sys.executable, __file__, "--as-router", endpoint],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    assert router.stdin is not None
    assert router.stdout is not None
    rows = [json.loads(router.stdout.readline())]
    got = [0]

    def on_sample(_sample: object) -> None:
        got[0] += 1

    opts = ZenohOptions(site=SITE, mode=mode, connect=(endpoint,))  # type: ignore[arg-type]
    try:
        with open_session(opts) as sub_session, open_session(opts) as pub:
            sub = sub_session.declare_subscriber(key(SITE, "wsan/alerts/**"), on_sample)
            time.sleep(1.0)
            payload = json.dumps(
                {"version": 1, "x": 1, "y": 2, "seq": 0, "stamp_ns": 1, "sim_s": 1.0,
                 "temperature_c": 95.0, "rule": "threshold"}
            ).encode()  # fmt: skip
            for _ in range(rounds):
                for i in range(keys):
                    cell = (i % 100, i // 100) if distinct else (1, 2)
                    pub.put(key(SITE, f"wsan/alerts/{cell[0]}/{cell[1]}"), payload)
                    if i % 500 == 499:
                        time.sleep(0.01)  # the pace of a fire front, not a tight loop
                time.sleep(1.0)
                router.stdin.write("\n")
                router.stdin.flush()
                rows.append({**json.loads(router.stdout.readline()), "received": got[0]})
            sub.undeclare()
    finally:
        router.stdin.close()
        router.wait(timeout=30)
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mode", choices=("client", "peer"), default="client")
    ap.add_argument("--keys", type=int, default=10_000)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--as-router", metavar="ENDPOINT", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.as_router:
        _router(args.as_router)
        return 0
    print(f"{args.rounds} rounds of {args.keys} alerts, the sessions {args.mode}s of the router")
    print(f"{'keys':<9} {'round':>5} {'router anon RSS MiB':>20} {'malloc in use MiB':>18} "
          f"{'received':>9}")  # fmt: skip
    for distinct in (True, False):
        for i, row in enumerate(_run(args.mode, args.keys, args.rounds, distinct)):
            name = "distinct" if distinct else "one"
            got = int(row.get("received", 0))
            print(f"{name:<9} {i:>5} {row['rss_anon_mib']:>20.1f} "
                  f"{row['malloc_in_use_mib']:>18.2f} {got:>9}")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
