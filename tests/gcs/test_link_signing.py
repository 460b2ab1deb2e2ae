"""Ground control's side of MAVLink 2 signing: with a key it signs what it sends, refuses
unsigned, wrongly signed and replayed telemetry, and its recordings hold signed frames, never
the key."""

from __future__ import annotations

import asyncio
import os
import socket
from collections.abc import Iterator
from pathlib import Path

import pytest
from mcap.reader import make_reader
from pymavlink.dialects.v20 import ardupilotmega as m

from gcs._errors import LinkError
from gcs.cli._main import main
from gcs.link import MavlinkLink, connect
from logs import enable_signing, free_tcp_endpoint, generate_key_file, read_key_file
from missions import Cmd, Home, Mission, MissionItem, write_mission
from sitl_bridge import RoverConfig, RoverSim, running_rover

HOME = Home(lat_deg=-35.363261, lon_deg=149.165230, alt_m=584.0)


@pytest.fixture
def key_file(tmp_path: Path) -> Path:
    return generate_key_file(tmp_path / "fleet.key")


@pytest.fixture
def signed_rover(key_file: Path) -> Iterator[RoverSim]:
    config = RoverConfig(port=0, arming_delay_s=0.5, signing_key=read_key_file(key_file))
    with running_rover(config) as sim:
        yield sim


def heartbeat(mav: object) -> bytes:
    return bytes(m.MAVLink_heartbeat_message(10, 3, 0, 4, 4, 3).pack(mav))


def test_a_keyed_link_ignores_forged_telemetry_from_a_third_socket(key_file: Path) -> None:
    key = read_key_file(key_file)
    port = int(free_tcp_endpoint().rsplit(":", 1)[1])  # a free port number; UDP here

    async def scenario() -> tuple[list[str], dict[str, int]]:
        async with MavlinkLink(f"udpin:127.0.0.1:{port}", signing_key=key) as link:
            third = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            try:
                unsigned = m.MAVLink(None, 1, 1)
                wrong = m.MAVLink(None, 1, 1)
                enable_signing(wrong, bytes(32))
                genuine = m.MAVLink(None, 1, 1)
                enable_signing(genuine, key)
                captured = heartbeat(genuine)
                third.sendto(captured, ("127.0.0.1", port))
                got = [(await asyncio.wait_for(link.recv(), 2)).get_type()]
                # Unsigned, wrongly signed and a replay of the genuine frame: none gets through.
                for frame in (heartbeat(unsigned), heartbeat(wrong), captured):
                    third.sendto(frame, ("127.0.0.1", port))
                with pytest.raises(TimeoutError):
                    await asyncio.wait_for(link.recv(), 0.5)
                third.sendto(heartbeat(genuine), ("127.0.0.1", port))
                got.append((await asyncio.wait_for(link.recv(), 2)).get_type())
                return got, dict(link.frames_refused)
            finally:
                third.close()

    got, refused = asyncio.run(scenario())
    assert got == ["HEARTBEAT", "HEARTBEAT"]
    assert refused == {"unsigned": 1, "bad signature": 1, "replayed": 1}


def test_ground_control_with_a_key_refuses_an_unsigned_vehicle(key_file: Path) -> None:
    with running_rover(RoverConfig(port=0)) as sim:

        async def attempt() -> None:
            async with connect(
                f"tcp:127.0.0.1:{sim.port}", signing_key=read_key_file(key_file), timeout_s=1.0
            ):
                pass

        with pytest.raises(LinkError):
            asyncio.run(attempt())


def test_signed_upload_and_arm_end_to_end(signed_rover: RoverSim, key_file: Path) -> None:
    items = [
        MissionItem(command=Cmd.NAV_WAYPOINT, lat_deg=HOME.lat_deg + i * 1e-5, lon_deg=HOME.lon_deg)
        for i in range(1, 4)
    ]

    async def mission() -> int:
        async with connect(
            f"tcp:127.0.0.1:{signed_rover.port}", signing_key=read_key_file(key_file)
        ) as vehicle:
            await vehicle.upload([MissionItem(command=Cmd.NAV_WAYPOINT, lat_deg=HOME.lat_deg,
                                              lon_deg=HOME.lon_deg), *items])  # fmt: skip
            await vehicle.arm(deadline_s=20)
            return len(await vehicle.download())

    assert asyncio.run(mission()) == 4
    assert signed_rover.rover.armed
    assert signed_rover.frames_refused == {}


def test_a_signed_recording_holds_signed_frames_and_no_key(
    signed_rover: RoverSim, key_file: Path, tmp_path: Path
) -> None:
    src = tmp_path / "route.waypoints"
    write_mission(src, Mission(home=HOME, items=tuple(
        MissionItem(command=Cmd.NAV_WAYPOINT, lat_deg=HOME.lat_deg + i * 1e-5,
                    lon_deg=HOME.lon_deg) for i in range(1, 3))))  # fmt: skip
    out = tmp_path / "signed.mcap"
    argv = ["mission", "upload", str(src), "--connect", f"tcp:127.0.0.1:{signed_rover.port}"]
    assert main([*argv, "--signing-key", str(key_file), "--record", str(out)]) == 0
    frames: dict[str, list[bytes]] = {"tx": [], "rx": []}
    with out.open("rb") as f:
        for _, channel, message in make_reader(f).iter_messages():
            for direction in frames:
                if channel.topic == f"fireline/cli/gcs/mavlink/1/{direction}":
                    frames[direction].append(message.data)
    assert frames["tx"] and frames["rx"]
    # MAVLINK_IFLAG_SIGNED on every frame, both ways.
    assert all(f[0] == 0xFD and f[2] & 0x01 for d in frames.values() for f in d)
    secret = read_key_file(key_file)
    data = out.read_bytes()
    for form in (secret, secret.hex().encode(), secret.hex().upper().encode()):
        assert form not in data


def test_with_another_key_ground_control_hears_no_vehicle(
    signed_rover: RoverSim, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    src = tmp_path / "route.waypoints"
    write_mission(src, Mission(home=HOME, items=(
        MissionItem(command=Cmd.NAV_WAYPOINT, lat_deg=HOME.lat_deg, lon_deg=HOME.lon_deg),)))  # fmt: skip
    before = signed_rover.missions.count(0)
    argv = ["mission", "upload", str(src), "--connect", f"tcp:127.0.0.1:{signed_rover.port}"]
    other = generate_key_file(tmp_path / "other.key")
    assert main([*argv, "--timeout", "1", "--signing-key", str(other)]) == 4  # no link
    assert "no link" in capsys.readouterr().err
    assert signed_rover.missions.count(0) == before


def test_bad_key_files_are_refused_before_connecting(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    loose = tmp_path / "loose.key"
    loose.write_text("ab" * 32 + "\n")
    os.chmod(loose, 0o644)
    phrase = tmp_path / "phrase.key"
    phrase.write_text("correct horse battery staple\n")
    os.chmod(phrase, 0o600)
    argv = ["mission", "download", "--out", str(tmp_path / "x.plan"), "--connect",
            "tcp:127.0.0.1:9", "--signing-key"]  # fmt: skip
    for path, reason in ((loose, "chmod 600"), (phrase, "64 hex"), (tmp_path / "no", "no such")):
        assert main([*argv, str(path)]) == 1
        assert reason in capsys.readouterr().err


@pytest.mark.parametrize("command", ["gcs", "sitl"])
def test_ground_control_and_the_rover_refuse_a_readable_key_file(
    command: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    loose = tmp_path / "loose.key"
    loose.write_text("cd" * 32 + "\n")
    os.chmod(loose, 0o640)
    argv = {
        "gcs": ["gcs", "--map", "tests/data/movingai/arena2.map", "--vehicle",
                "tcp:127.0.0.1:9"],
        "sitl": ["sitl", "--port", "0", "--no-zenoh"],
    }[command]  # fmt: skip
    assert main([*argv, "--signing-key", str(loose)]) == 1
    err = capsys.readouterr().err
    assert "chmod 600" in err
    assert "cd" * 32 not in err  # the secret is not echoed back
