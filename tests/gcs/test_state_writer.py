"""The state file written from a thread of its own: the newest snapshot lands, whole, and a
write that fails is logged without stopping ground control."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import pytest

from gcs._alerts import Alert
from gcs._incidents import IncidentBook
from gcs._state import SavedState, StateWriter, load_state, save_state


def state_with(fires: int) -> SavedState:
    book = IncidentBook()
    for k in range(fires):
        book.add(Alert(cell=(3 * k, 0), seq=0, stamp_ns=k + 1, sim_s=0.0, temperature_c=90.0,
                       rule="threshold", via="direct", received_ns=k + 1))  # fmt: skip
    return SavedState(site="s", planner="auto", auto_held=False, next_number=fires + 1,
                      incidents=tuple(book.all()), obstacles=((1, 2),), missions={})  # fmt: skip


def test_the_newest_snapshot_is_on_disk_once_closed(tmp_path: Path) -> None:
    path = tmp_path / "gcs.json"
    writer = StateWriter(str(path))
    for fires in range(1, 41):
        writer.put(state_with(fires))
    writer.close()
    loaded = load_state(str(path), site="s")
    assert loaded is not None
    assert [i.id for i in loaded.incidents] == [f"F{k}" for k in range(1, 41)]
    assert loaded.obstacles == ((1, 2),)
    assert 1 <= writer.written <= 40 and writer.failed == 0  # those left waiting: skipped
    assert [p.name for p in tmp_path.iterdir()] == ["gcs.json"]  # no temporary file left
    with pytest.raises(RuntimeError):
        writer.put(state_with(1))


def test_the_pieces_make_the_same_file_as_one_encoding(tmp_path: Path) -> None:
    state = state_with(5)
    save_state(str(tmp_path / "a.json"), state)
    obj = json.loads((tmp_path / "a.json").read_text())
    assert [i["id"] for i in obj["incidents"]] == ["F1", "F2", "F3", "F4", "F5"]
    assert obj["incidents"][2]["cells"] == [[6, 0]]
    assert {k: obj[k] for k in ("version", "site", "next_number", "obstacles", "missions")} == {
        "version": 1,
        "site": "s",
        "next_number": 6,
        "obstacles": [[1, 2]],
        "missions": {},
    }
    save_state(str(tmp_path / "none.json"), state_with(0))
    assert json.loads((tmp_path / "none.json").read_text())["incidents"] == []


def test_a_write_that_fails_is_logged_and_the_writer_goes_on(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    writer = StateWriter(str(tmp_path / "no such folder" / "gcs.json"))
    with caplog.at_level(logging.ERROR, logger="gcs.state"):
        writer.put(state_with(2))
        writer.flush()
        writer.put(state_with(3))
        writer.close()
    failed = [r for r in caplog.records if "not written" in r.getMessage()]
    assert len(failed) == 2 and (writer.written, writer.failed) == (0, 2)
