"""``fireline router``: two clients that know only the router reach each other through it."""

import signal
import subprocess
import sys
import threading
import time

from logs import ZenohOptions, free_tcp_endpoint, open_session


def test_clients_talk_through_the_router_and_it_stops_cleanly():
    endpoint = free_tcp_endpoint()
    router = subprocess.Popen(
        [sys.executable, "-m", "gcs.cli", "router", "--listen", endpoint],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        assert "router listening on" in router.stdout.readline()
        client = ZenohOptions(site="t", mode="client", connect=(endpoint,))
        got = threading.Event()
        with open_session(client) as a, open_session(client) as b:
            sub = b.declare_subscriber("fireline/t/ping", lambda sample: got.set())
            deadline = time.monotonic() + 10
            while not got.is_set() and time.monotonic() < deadline:
                a.put("fireline/t/ping", b"1")
                got.wait(0.1)
            sub.undeclare()
        assert got.is_set(), "the router did not carry a message between its clients"
        router.send_signal(signal.SIGINT)
        assert router.wait(timeout=10) == 0
    finally:
        if router.poll() is None:
            router.kill()
            router.wait()
        router.stdout.close()
