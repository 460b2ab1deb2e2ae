"""``fireline mission upload|download|clear`` against the simulated rover over TCP."""

from __future__ import annotations

import asyncio
from collections.abc import Iterator
from pathlib import Path

import pytest
from mcap.reader import make_reader

from gcs.cli._main import main
from gcs.link import connect
from missions import Cmd, Home, Mission, MissionItem, read_mission, write_mission
from sitl_bridge import RoverConfig, RoverSim, running_rover

HOME = Home(lat_deg=-35.363261, lon_deg=149.165230, alt_m=584.0)


@pytest.fixture
def rover() -> Iterator[RoverSim]:
    with running_rover(RoverConfig(port=0, arming_delay_s=1.0)) as sim:
        yield sim


def conn(sim: RoverSim) -> str:
    return f"tcp:127.0.0.1:{sim.port}"


def mission_file(tmp_path: Path, n: int = 3, suffix: str = ".waypoints") -> Path:
    items = tuple(
        MissionItem(
            command=Cmd.NAV_WAYPOINT, lat_deg=HOME.lat_deg + (i + 1) * 1e-5, lon_deg=HOME.lon_deg
        )
        for i in range(n)
    )
    path = tmp_path / f"route{suffix}"
    write_mission(path, Mission(home=HOME, items=items))
    return path


def vehicle_mission(sim: RoverSim) -> list[MissionItem]:
    async def read() -> list[MissionItem]:
        async with connect(conn(sim)) as vehicle:
            return await vehicle.download()

    return asyncio.run(read())


def test_upload_then_download_round_trips_a_file(
    rover: RoverSim, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    src = mission_file(tmp_path, 5)
    assert main(["mission", "upload", str(src), "--connect", conn(rover)]) == 0
    assert "mission: 6 items uploaded and verified" in capsys.readouterr().err  # home + 5
    assert len(vehicle_mission(rover)) == 6  # home + 5
    out = tmp_path / "got.plan"
    assert main(["mission", "download", "--connect", conn(rover), "--out", str(out)]) == 0
    got, sent = read_mission(out), read_mission(src)
    assert [(round(i.lat_deg, 7), i.command) for i in got.items] == [
        (round(i.lat_deg, 7), i.command) for i in sent.items
    ]
    assert main(["mission", "clear", "--connect", conn(rover)]) == 0
    assert len(vehicle_mission(rover)) == 1  # only home is left, as on ArduPilot


def test_a_refusal_exits_3_naming_the_result(
    rover: RoverSim, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    too_big = mission_file(tmp_path, 700)  # the rover holds 655, as ArduPilot Rover SITL does
    assert main(["mission", "upload", str(too_big), "--connect", conn(rover)]) == 3
    err = capsys.readouterr().err
    assert "NO_SPACE" in err
    assert "refused" in err


def test_bad_input_and_no_vehicle(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.waypoints"
    bad.write_text("QGC WPL 110\n0\t1\t0\t16\tnot-a-number\n")
    assert main(["mission", "upload", str(bad), "--connect", "tcp:127.0.0.1:9"]) == 1
    assert "bad.waypoints line 2" in capsys.readouterr().err
    src = mission_file(tmp_path)
    # Nothing listens on the discard port of loopback.
    assert main(["mission", "upload", str(src), "--connect", "tcp:127.0.0.1:9"]) == 4
    assert "no link" in capsys.readouterr().err
    assert main(["mission", "clear", "--connect", "nonsense"]) == 4
    # A part the file does not hold is refused, not sent empty (which would clear the vehicle's).
    capsys.readouterr()
    assert (
        main(["mission", "upload", str(src), "--connect", "tcp:127.0.0.1:9", "--type", "fence"])
        == 1
    )
    assert "nothing to upload of type fence" in capsys.readouterr().err


def test_start_runs_the_mission_to_the_end(
    rover: RoverSim, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    src = mission_file(tmp_path, 2)
    code = main(
        ["mission", "upload", str(src), "--connect", conn(rover), "--start", "--arm-deadline", "20"]
    )
    err = capsys.readouterr().err
    assert code == 0, err
    assert "item 2/2" in err
    assert "returning to launch" in err


def test_via_mavsdk(rover: RoverSim, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    src = mission_file(tmp_path, 4)
    assert main(["mission", "upload", str(src), "--connect", conn(rover), "--via", "mavsdk"]) == 0
    assert "via MAVSDK" in capsys.readouterr().err
    assert [round(i.lat_deg, 7) for i in vehicle_mission(rover)[1:]] == [
        round(HOME.lat_deg + (i + 1) * 1e-5, 7) for i in range(4)
    ]


def test_record_writes_the_commands_own_frames(rover: RoverSim, tmp_path: Path) -> None:
    src = mission_file(tmp_path, 3)
    out = tmp_path / "upload.mcap"
    assert (
        main(["mission", "upload", str(src), "--connect", conn(rover), "--record", str(out)]) == 0
    )
    with out.open("rb") as f:
        topics = {channel.topic for _, channel, _ in make_reader(f).iter_messages()}
    assert "fireline/cli/gcs/mavlink/1/tx" in topics
    assert "fireline/cli/gcs/mavlink/1/rx" in topics
    assert "/mavlink/1/tx/MISSION_ITEM_INT" in topics
    assert "/mavlink/1/rx/MISSION_ACK" in topics
