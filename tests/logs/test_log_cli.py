"""Bad input to ``fireline record|log|replay`` gets a clear message and a non-zero exit."""

from __future__ import annotations

from pathlib import Path

import pytest

from gcs.cli import main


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
        ["replay", missing, "--wait", "0"],
    ):
        assert main(argv) == 1, argv
        assert "No such file" in capsys.readouterr().err
    assert main(["replay", missing, "--site", "bad/site"]) == 1
    assert "site name" in capsys.readouterr().err
    assert main(["record", "--site", "a*b", "--out", str(tmp_path / "o.mcap")]) == 1
    assert "site name" in capsys.readouterr().err
