"""The deployment's Zenoh configuration (docs/deploy/*.json5) on a real router: user/password
authentication and access control per role, enforced by Zenoh itself."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from logs import ZenohOptions, free_tcp_endpoint, open_session

DEPLOY = Path(__file__).resolve().parents[2] / "docs" / "deploy"
SITE = "acl"
ALERT = f"fireline/{SITE}/wsan/alerts/3/4"
COMMAND = f"fireline/{SITE}/gcs/cmd/pause"
PASSWORDS = {
    "router": "r-secret",
    "ground-control": "g-secret",
    "sensor-gateway": "s-secret",
    "operator": "o-secret",
    "simulator": "m-secret",
}


@pytest.fixture(scope="module")
def router(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """A router loaded with docs/deploy/router.json5; only its dictionary path is this test's."""
    users = tmp_path_factory.mktemp("zenoh") / "users.txt"
    users.write_text("".join(f"{u}:{p}\n" for u, p in PASSWORDS.items()))
    users.chmod(0o600)
    endpoint = free_tcp_endpoint()
    options = ZenohOptions(
        site=SITE,
        mode="router",
        listen=(endpoint,),
        config_file=str(DEPLOY / "router.json5"),
        extra={
            "transport/auth/usrpwd/dictionary_file": str(users),
            "transport/auth/usrpwd/password": PASSWORDS["router"],
        },
    )
    with open_session(options):
        yield endpoint


def client(endpoint: str, role: str, password: str | None) -> Any:
    """A session with ``docs/deploy/<role>.json5``, its password replaced (None: no credentials
    at all)."""
    extra: dict[str, Any] = (
        {"transport/auth/usrpwd": {}}
        if password is None
        else {"transport/auth/usrpwd/password": password}
    )
    return open_session(
        ZenohOptions(
            site=SITE,
            mode="client",
            connect=(endpoint,),
            config_file=str(DEPLOY / f"{role}.json5"),
            connect_timeout_s=1.0,
            extra=extra,
        )
    )


class GroundControl:
    """Ground control's side of the wire: its alert subscriber and its command queryable."""

    def __init__(self, session: Any) -> None:
        self.alerts: list[bytes] = []
        self.gcs_puts: list[str] = []
        self.got = threading.Event()
        self.sub = session.declare_subscriber(f"fireline/{SITE}/wsan/alerts/**", self._alert)
        self.watch = session.declare_subscriber(
            f"fireline/{SITE}/gcs/**", lambda s: self.gcs_puts.append(str(s.key_expr))
        )
        self.queryable = session.declare_queryable(
            f"fireline/{SITE}/gcs/cmd/*", lambda q: q.reply(q.key_expr, b'{"ok":true}')
        )

    def _alert(self, sample: Any) -> None:
        self.alerts.append(sample.payload.to_bytes())
        self.got.set()

    def close(self) -> None:
        for d in (self.sub, self.watch, self.queryable):
            d.undeclare()


@pytest.fixture(scope="module")
def gcs(router: str) -> Iterator[GroundControl]:
    with client(router, "ground-control", PASSWORDS["ground-control"]) as session:
        ground = GroundControl(session)
        try:
            yield ground
        finally:
            ground.close()


def answered(session: Any) -> bool:
    return any(r.ok is not None for r in session.get(COMMAND, timeout=1.0))


def alert_arrives(session: Any, gcs: GroundControl, payload: bytes, wait_s: float) -> bool:
    gcs.got.clear()
    deadline = time.monotonic() + wait_s
    while time.monotonic() < deadline:
        session.put(ALERT, payload)
        if gcs.got.wait(0.1) and payload in gcs.alerts:
            return True
    return False


@pytest.mark.parametrize("password", [None, "wrong"], ids=["no-credentials", "wrong-password"])
def test_a_session_without_the_right_credentials_is_refused(
    router: str, gcs: GroundControl, password: str | None
) -> None:
    with pytest.raises(Exception, match="Unable to connect"):
        client(router, "sensor-gateway", password)
    assert gcs.alerts == []


def test_the_sensor_gateway_raises_alerts_but_cannot_command_or_publish_gcs(
    router: str, gcs: GroundControl
) -> None:
    with client(router, "sensor-gateway", PASSWORDS["sensor-gateway"]) as sensor:
        assert alert_arrives(sensor, gcs, b"from-the-gateway", 5.0)
        assert not answered(sensor)
        sensor.put(f"fireline/{SITE}/gcs/incidents", b"forged")
        time.sleep(0.3)
    assert gcs.gcs_puts == []


def test_the_operator_commands_but_cannot_raise_alerts(router: str, gcs: GroundControl) -> None:
    with client(router, "operator", PASSWORDS["operator"]) as operator:
        assert answered(operator)
        assert not alert_arrives(operator, gcs, b"from-the-operator", 0.5)
        operator.put(f"fireline/{SITE}/gcs/vehicles/1", b"forged")
        time.sleep(0.3)
    assert gcs.gcs_puts == []


def test_the_operators_password_on_another_identity_gets_nothing(router: str) -> None:
    # Credentials are checked as pairs: the operator's password does not open the gateway's
    # identity, nor does a gateway get the operator's rights.
    with pytest.raises(Exception, match="Unable to connect"):
        client(router, "sensor-gateway", PASSWORDS["operator"])


def test_the_simulator_cannot_publish_on_gcs(router: str, gcs: GroundControl) -> None:
    with client(router, "simulator", PASSWORDS["simulator"]) as sim:
        assert alert_arrives(sim, gcs, b"from-the-simulator", 5.0)
        sim.put(f"fireline/{SITE}/gcs/incidents", b"forged")
        assert not answered(sim)
        time.sleep(0.3)
    assert gcs.gcs_puts == []
