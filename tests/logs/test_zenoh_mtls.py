"""Mutual TLS between Zenoh sessions: the router asks every client for a certificate signed by
the deployment's CA (``enable_mtls``). Throwaway CAs and certificates are minted here with the
``cryptography`` package; the sessions are real, over ``tls/127.0.0.1:<port>``.

A client holding a certificate from the CA connects and its alert reaches ground control; a
client with no certificate, or with one from another CA, never gets a session."""

from __future__ import annotations

import datetime
import ipaddress
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from logs import ZenohOptions, free_tcp_endpoint, open_session

x509 = pytest.importorskip("cryptography.x509")
from cryptography.hazmat.primitives import hashes, serialization  # noqa: E402
from cryptography.hazmat.primitives.asymmetric import ec  # noqa: E402
from cryptography.x509.oid import NameOID  # noqa: E402

SITE = "mtls"
ALERTS = f"fireline/{SITE}/wsan/alerts/**"


@dataclass(frozen=True, slots=True, kw_only=True)
class _Pem:
    cert: Path
    key: Path


_USAGES = (
    "digital_signature", "content_commitment", "key_encipherment", "data_encipherment",
    "key_agreement", "key_cert_sign", "crl_sign", "encipher_only", "decipher_only",
)  # fmt: skip


def _name(common_name: str) -> Any:
    return x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, common_name)])


def _now() -> datetime.datetime:
    return datetime.datetime.now(datetime.UTC)


def _write(folder: Path, stem: str, cert: Any, key: Any) -> _Pem:
    pem = _Pem(cert=folder / f"{stem}.pem", key=folder / f"{stem}-key.pem")
    pem.cert.write_bytes(cert.public_bytes(serialization.Encoding.PEM))
    pem.key.write_bytes(
        key.private_bytes(
            serialization.Encoding.PEM,
            serialization.PrivateFormat.PKCS8,
            serialization.NoEncryption(),
        )
    )
    pem.key.chmod(0o600)
    return pem


def _ca(folder: Path, stem: str) -> tuple[_Pem, Any, Any]:
    key = ec.generate_private_key(ec.SECP256R1())
    cert = (
        x509.CertificateBuilder()
        .subject_name(_name(f"fireline {stem}"))
        .issuer_name(_name(f"fireline {stem}"))
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(_now() - datetime.timedelta(minutes=5))
        .not_valid_after(_now() + datetime.timedelta(hours=1))
        .add_extension(x509.BasicConstraints(ca=True, path_length=None), critical=True)
        .add_extension(
            x509.KeyUsage(**{**dict.fromkeys(_USAGES, False), "key_cert_sign": True}),
            critical=True,
        )
        .sign(key, hashes.SHA256())
    )
    return _write(folder, stem, cert, key), cert, key


def _leaf(folder: Path, stem: str, ca_cert: Any, ca_key: Any, *, server: bool) -> _Pem:
    """A certificate for ``stem`` signed by the CA: for 127.0.0.1 (a server) or a client."""
    key = ec.generate_private_key(ec.SECP256R1())
    eku = x509.oid.ExtendedKeyUsageOID
    usage = eku.SERVER_AUTH if server else eku.CLIENT_AUTH
    builder = (
        x509.CertificateBuilder()
        .subject_name(_name(stem))
        .issuer_name(ca_cert.subject)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(_now() - datetime.timedelta(minutes=5))
        .not_valid_after(_now() + datetime.timedelta(hours=1))
        .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
        .add_extension(x509.ExtendedKeyUsage([usage]), critical=False)
        .add_extension(
            x509.SubjectAlternativeName(
                [x509.DNSName("localhost"), x509.IPAddress(ipaddress.ip_address("127.0.0.1"))]
                if server
                else [x509.DNSName(stem)]
            ),
            critical=False,
        )
    )
    return _write(folder, stem, builder.sign(ca_key, hashes.SHA256()), key)


@dataclass(frozen=True, slots=True, kw_only=True)
class _Pki:
    endpoint: str
    ca: Path
    sensor: _Pem  # signed by the CA
    ground: _Pem  # signed by the CA
    stranger: _Pem  # signed by another CA


@pytest.fixture(scope="module")
def mtls_router(tmp_path_factory: pytest.TempPathFactory) -> Iterator[_Pki]:
    folder = tmp_path_factory.mktemp("mtls")
    ca, ca_cert, ca_key = _ca(folder, "ca")
    _, other_cert, other_key = _ca(folder, "other-ca")
    router = _leaf(folder, "router", ca_cert, ca_key, server=True)
    endpoint = "tls/" + free_tcp_endpoint().removeprefix("tcp/")
    options = ZenohOptions(
        site=SITE,
        mode="router",
        listen=(endpoint,),
        extra={
            "transport/link/tls/root_ca_certificate": str(ca.cert),
            "transport/link/tls/listen_certificate": str(router.cert),
            "transport/link/tls/listen_private_key": str(router.key),
            "transport/link/tls/enable_mtls": True,
        },
    )
    with open_session(options):
        yield _Pki(
            endpoint=endpoint,
            ca=ca.cert,
            sensor=_leaf(folder, "sensor-gateway", ca_cert, ca_key, server=False),
            ground=_leaf(folder, "ground-control", ca_cert, ca_key, server=False),
            stranger=_leaf(folder, "stranger", other_cert, other_key, server=False),
        )


def _client(pki: _Pki, pem: _Pem | None) -> Any:
    extra: dict[str, Any] = {
        "transport/link/tls/root_ca_certificate": str(pki.ca),
        "transport/link/tls/enable_mtls": pem is not None,
    }
    if pem is not None:
        extra["transport/link/tls/connect_certificate"] = str(pem.cert)
        extra["transport/link/tls/connect_private_key"] = str(pem.key)
    return open_session(
        ZenohOptions(
            site=SITE, mode="client", connect=(pki.endpoint,), connect_timeout_s=2.0, extra=extra
        )
    )


def test_a_client_with_a_certificate_from_the_ca_connects_and_its_alert_arrives(
    mtls_router: _Pki,
) -> None:
    got: list[bytes] = []
    with _client(mtls_router, mtls_router.ground) as gcs:
        sub = gcs.declare_subscriber(ALERTS, lambda s: got.append(s.payload.to_bytes()))
        with _client(mtls_router, mtls_router.sensor) as sensor:
            deadline = time.monotonic() + 5
            while not got and time.monotonic() < deadline:
                sensor.put(f"fireline/{SITE}/wsan/alerts/1/2", b"over-mtls")
                time.sleep(0.05)
        sub.undeclare()
    assert got and got[0] == b"over-mtls"


@pytest.mark.parametrize("who", ["no certificate", "another CA's certificate"])
def test_a_client_without_a_certificate_from_the_ca_is_not_connected(
    mtls_router: _Pki, who: str
) -> None:
    pem = None if who == "no certificate" else mtls_router.stranger
    with pytest.raises(Exception, match="Unable to connect"):
        _client(mtls_router, pem)
