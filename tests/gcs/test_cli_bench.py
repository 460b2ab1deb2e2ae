"""``fireline bench``: the table of benchmarks, and the BENCHMARKS.md section it rewrites."""

from __future__ import annotations

from pathlib import Path

import pytest

from gcs.cli._bench import BENCHES
from gcs.cli._main import main


def test_every_benchmark_in_the_table_has_its_file_and_entry_points() -> None:
    from gcs.cli._bench import _load

    for name, filename, summary in BENCHES:
        module = _load(filename, None)
        assert module is not None, name
        assert callable(module.add_arguments)
        assert callable(module.main)
        assert summary


def test_bench_planners_rewrites_only_its_own_section(tmp_path: Path, capsys) -> None:
    md = tmp_path / "BENCHMARKS.md"
    md.write_text(
        "# Benchmarks\n\n## Planners on the Moving AI maps\n\nold numbers\n\n"
        "## Missions\n\nkeep me\n"
    )
    argv = ["bench", "planners", "--write", str(md)]
    for part in ("queries", "replanning", "scale", "cold"):
        argv += ["--skip", part]
    assert main(argv) == 0
    text = md.read_text()
    assert "old numbers" not in text
    assert "Machine: `nproc`" in text
    assert "## Missions\n\nkeep me\n" in text
    assert text.index("## Planners on the Moving AI maps") < text.index("Machine:")
    assert "fireline bench planners" in capsys.readouterr().out


def test_bench_refuses_a_directory_without_scenarios(tmp_path: Path, capsys) -> None:
    assert main(["bench", "planners", "--maps", str(tmp_path)]) == 1
    assert "no .map.scen files" in capsys.readouterr().err


def test_bench_refuses_an_unknown_benchmark_option() -> None:
    with pytest.raises(SystemExit):
        main(["bench", "planners", "--no-such-option"])
