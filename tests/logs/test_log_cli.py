"""Bad input to ``fireline record|log|replay`` gets a clear message and a non-zero exit."""

from __future__ import annotations

from pathlib import Path

import pytest

from gcs.cli import main
from logs import free_tcp_endpoint


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["record", "--site", "x", "--out", "o.mcap", "--compression", "gzip"], "invalid choice"),
        (["record", "--site", "x", "--out", "o.mcap", "--split-size", "0"], "must be positive"),
        (
            ["record", "--site", "x", "--out", "o.mcap", "--split-duration", "abc"],
            "expected a number",
        ),
        (["record", "--site", "x"], "--out"),
        (["log"], "SUBCOMMAND"),
        (["log", "export", "f.mcap"], "--tlog"),
    ],
)
def test_argument_errors(argv: list[str], message: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert message in capsys.readouterr().err


def test_missing_files_and_bad_sites(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    missing = str(tmp_path / "missing.mcap")
    for argv in (
        ["log", "cat", missing],
        ["log", "export", missing, "--tlog", str(tmp_path / "o.tlog")],
        ["log", "recover", missing],
        ["replay", missing, "--wait", "0", "--connect", free_tcp_endpoint()],
    ):
        assert main(argv) == 1, argv
        assert "No such file" in capsys.readouterr().err
    assert main(["replay", missing, "--site", "bad/site", "--connect", free_tcp_endpoint()]) == 1
    assert "site name" in capsys.readouterr().err
    assert main(["record", "--site", "a*b", "--out", str(tmp_path / "o.mcap")]) == 1  # no Zenoh
    assert "site name" in capsys.readouterr().err


def test_no_endpoint_means_the_drill_default() -> None:
    from gcs.cli._log import _default_endpoint
    from logs import DEFAULT_ENDPOINT, ZenohOptions

    assert _default_endpoint(ZenohOptions(site="s")).connect == (DEFAULT_ENDPOINT,)
    given = ZenohOptions(site="s", listen=("tcp/127.0.0.1:9",))
    assert _default_endpoint(given) == given
