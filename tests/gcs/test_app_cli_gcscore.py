"""``fireline gcs``: bad arguments get a message a person can act on and exit code 1."""

from __future__ import annotations

from pathlib import Path

import pytest

from gcs.cli._main import build_parser, main

MAP = "tests/data/movingai/arena2.map"


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str]:
    code = main(["gcs", *argv])
    return code, capsys.readouterr().err


def test_help_has_an_example(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["gcs", "--help"])
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    assert "example: fireline gcs" in out
    assert "--vehicle CONN" in out
    assert "--connect ENDPOINT" in out
    # The example, as printed, must parse (a negative latitude needs --origin=).
    example = out.split("example: fireline ", 1)[1].split()
    args = build_parser().parse_args(example)
    assert args.origin == (-35.363, 149.165)


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["--map", MAP, "--vehicle", "tcp:127.0.0.1:5760", "--planner", "nope"],
         "unknown planner 'nope'"),
        (["--map", "missing.map", "--vehicle", "tcp:127.0.0.1:5760"], "missing.map"),
        (["--map", MAP, "--vehicle", "tcp:127.0.0.1:5760", "--origin", "95,10"],
         "latitude 95.0"),
        (["--map", MAP, "--vehicle", "tcp:127.0.0.1:5760", "--cell-size", "0"], "cell size"),
        (["--map", MAP, "--vehicle", "tcp:127.0.0.1:5760", "--site", "a/b"], "site name"),
        (["--map", MAP, "--vehicle", "tcp:127.0.0.1:5760", "--extinguish-s", "-1"],
         "extinguish_s must be"),
        (["--map", MAP, "--vehicle", "tcp:127.0.0.1:5760", "--alert-reach-cells", "-1"],
         "alert_reach_cells must be a number >= 0, got -1.0"),
        (["--map", MAP, "--vehicle", "tcp:127.0.0.1:5760", "--alert-reach-cells", "nan"],
         "alert_reach_cells must be a number >= 0, got nan"),
    ],
)  # fmt: skip
def test_bad_arguments(capsys: pytest.CaptureFixture[str], argv: list[str], says: str) -> None:
    code, err = run(capsys, *argv)
    assert code == 1
    assert says in err


def test_a_bad_alert_keys_file(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    keys = tmp_path / "keys.json"
    keys.write_text('{"site": "short"}')
    code, err = run(capsys, "--map", MAP, "--vehicle", "tcp:127.0.0.1:5760",
                    "--alert-keys", str(keys))  # fmt: skip
    assert code == 1
    assert "not 64 hex" in err
