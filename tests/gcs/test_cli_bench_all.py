"""``fireline bench`` with no benchmark named: the table of every benchmark, run and written."""

from __future__ import annotations

from pathlib import Path

from gcs.cli._bench import ENTRIES, Entry, _find, section_body, write_section
from gcs.cli._main import main


def test_every_entry_names_a_file_that_exists_or_is_optional() -> None:
    for e in ENTRIES:
        if e.kind in ("script", "module") and e.name != "soak":
            assert _find(e.target, None) is not None, e.name
        assert e.heading and e.how


def test_no_benchmark_file_shadows_a_package() -> None:
    # `python benchmarks/X.py` puts benchmarks/ first on sys.path: a planners.py there would be
    # imported as the planners package by every benchmark run that way.
    bench = Path(__file__).resolve().parents[2] / "benchmarks"
    packages = {"planners", "missions", "gcs", "sitl_bridge", "logs", "tests"}
    assert bench.is_dir()
    assert not {p.stem for p in bench.glob("*.py")} & packages


def test_unknown_only_is_refused_naming_the_known_ones(capsys) -> None:
    assert main(["bench", "--only", "nope"]) == 1
    err = capsys.readouterr().err
    assert "unknown benchmark nope" in err and "forest_scale" in err


def test_a_script_benchmark_rewrites_its_section_with_how_and_command(tmp_path: Path) -> None:
    bench = tmp_path / "bench"
    bench.mkdir()
    # A benchmark script as the table runs them: its own parser, Markdown on stdout, the
    # checkout's packages importable.
    (bench / "world.py").write_text(
        "import sys\nimport planners\nassert hasattr(planners, 'plan')\n"
        "print('## Fire spread and the sensor network\\n')\n"
        "print('| n | ms |\\n|---|---|\\n| ' + ' '.join(sys.argv[1:]) + ' | 1.0 |')\n"
    )
    md = tmp_path / "BENCHMARKS.md"
    md.write_text(
        "# Benchmarks\n\n## Fire spread and the sensor network\n\nold\n\n## Recorder\n\nkeep\n"
    )
    argv = ["bench", "--quick", "--only", "world", "--bench-dir", str(bench), "--write", str(md)]
    assert main(argv) == 0
    text = md.read_text()
    assert "old" not in text
    assert "| --quick | 1.0 |" in text
    assert "How measured:" in text and "`python benchmarks/world.py --quick`" in text
    assert "Machine: " in text and "## Recorder\n\nkeep\n" in text
    assert text.count("## Fire spread and the sensor network") == 1


def test_a_failing_benchmark_leaves_its_section(tmp_path: Path, capsys) -> None:
    bench = tmp_path / "bench"
    bench.mkdir()
    (bench / "world.py").write_text("raise SystemExit(3)\n")
    md = tmp_path / "BENCHMARKS.md"
    md.write_text("## Fire spread and the sensor network\n\nold\n")
    argv = ["bench", "--only", "world", "--bench-dir", str(bench), "--write", str(md)]
    assert main(argv) == 1
    assert "old" in md.read_text()
    assert "world exited with 3" in capsys.readouterr().err


def test_plain_output_is_kept_as_printed() -> None:
    e = Entry(name="x", kind="script", target="x.py", heading="X", full=(), quick=(), how="h")
    body = section_body(e, "## X\nmap  ms\na    1\n", ["python", "benchmarks/x.py"], 1.0)
    assert body.startswith("```\nmap  ms\na    1\n```")


def test_write_section_appends_a_missing_heading(tmp_path: Path) -> None:
    md = tmp_path / "B.md"
    md.write_text("# B\n")
    write_section(md, "Outcome", "rows")
    assert md.read_text() == "# B\n\n## Outcome\n\nrows\n"
