"""Zenoh over TLS with the deployment's configuration: a throwaway CA and router certificate
minted here (the ``cryptography`` package), user/password and the ACL unchanged on top."""

from __future__ import annotations

import datetime
import ipaddress
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from logs import ZenohOptions, free_tcp_endpoint, open_session

x509 = pytest.importorskip("cryptography.x509")
from cryptography.hazmat.primitives import hashes, serialization  # noqa: E402
from cryptography.hazmat.primitives.asymmetric import ec  # noqa: E402
from cryptography.x509.oid import NameOID  # noqa: E402

DEPLOY = Path(__file__).resolve().parents[2] / "docs" / "deploy"
SITE = "tls"
PASSWORDS = {"router": "r-tls", "ground-control": "g-tls", "sensor-gateway": "s-tls"}


def _name(common_name: str) -> Any:
    return x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, common_name)])


def _mint(folder: Path) -> dict[str, Path]:
    """A CA, and a router certificate for 127.0.0.1 signed by it, valid for an hour."""
    now = datetime.datetime.now(datetime.UTC)
    ca_key = ec.generate_private_key(ec.SECP256R1())
    ca = (
        x509.CertificateBuilder()
        .subject_name(_name("fireline test CA"))
        .issuer_name(_name("fireline test CA"))
        .public_key(ca_key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - datetime.timedelta(minutes=5))
        .not_valid_after(now + datetime.timedelta(hours=1))
        .add_extension(x509.BasicConstraints(ca=True, path_length=None), critical=True)
        .sign(ca_key, hashes.SHA256())
    )
    key = ec.generate_private_key(ec.SECP256R1())
    cert = (
        x509.CertificateBuilder()
        .subject_name(_name("router"))
        .issuer_name(ca.subject)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - datetime.timedelta(minutes=5))
        .not_valid_after(now + datetime.timedelta(hours=1))
        .add_extension(
            x509.SubjectAlternativeName(
                [x509.DNSName("localhost"), x509.IPAddress(ipaddress.ip_address("127.0.0.1"))]
            ),
            critical=False,
        )
        .sign(ca_key, hashes.SHA256())
    )
    paths = {"ca": folder / "ca.pem", "cert": folder / "router.pem", "key": folder / "key.pem"}
    paths["ca"].write_bytes(ca.public_bytes(serialization.Encoding.PEM))
    paths["cert"].write_bytes(cert.public_bytes(serialization.Encoding.PEM))
    paths["key"].write_bytes(
        key.private_bytes(
            serialization.Encoding.PEM,
            serialization.PrivateFormat.PKCS8,
            serialization.NoEncryption(),
        )
    )
    paths["key"].chmod(0o600)
    return paths


@pytest.fixture(scope="module")
def tls_router(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[str, Path]]:
    folder = tmp_path_factory.mktemp("tls")
    pem = _mint(folder)
    users = folder / "users.txt"
    users.write_text("".join(f"{u}:{p}\n" for u, p in PASSWORDS.items()))
    users.chmod(0o600)
    endpoint = "tls/" + free_tcp_endpoint().removeprefix("tcp/")
    options = ZenohOptions(
        site=SITE,
        mode="router",
        listen=(endpoint,),
        config_file=str(DEPLOY / "router.json5"),
        extra={
            "transport/auth/usrpwd/dictionary_file": str(users),
            "transport/auth/usrpwd/password": PASSWORDS["router"],
            "transport/link/tls/listen_certificate": str(pem["cert"]),
            "transport/link/tls/listen_private_key": str(pem["key"]),
        },
    )
    with open_session(options):
        yield endpoint, pem["ca"]


def _client(endpoint: str, role: str, ca: Path | None) -> Any:
    extra: dict[str, Any] = {"transport/auth/usrpwd/password": PASSWORDS[role]}
    if ca is not None:
        extra["transport/link/tls/root_ca_certificate"] = str(ca)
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


def test_alerts_cross_a_tls_router(tls_router: tuple[str, Path]) -> None:
    endpoint, ca = tls_router
    got: list[bytes] = []
    with _client(endpoint, "ground-control", ca) as gcs:
        sub = gcs.declare_subscriber(
            f"fireline/{SITE}/wsan/alerts/**", lambda s: got.append(s.payload.to_bytes())
        )
        with _client(endpoint, "sensor-gateway", ca) as sensor:
            deadline = time.monotonic() + 5
            while not got and time.monotonic() < deadline:
                sensor.put(f"fireline/{SITE}/wsan/alerts/1/2", b"over-tls")
                time.sleep(0.05)
        sub.undeclare()
    assert got and got[0] == b"over-tls"


def test_a_client_that_cannot_verify_the_router_is_not_connected(
    tls_router: tuple[str, Path],
) -> None:
    endpoint, _ = tls_router
    with pytest.raises(Exception, match="Unable to connect"):
        _client(endpoint, "sensor-gateway", None)
