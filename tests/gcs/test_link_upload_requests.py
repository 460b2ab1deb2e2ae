"""An upload over real TCP to a vehicle that asks out of turn: duplicated and stale requests are
each answered with the item asked for (packed once, sent as often as asked), every frame sent is
mirrored as the bytes on the wire, and the upload is done only when the MISSION_ACK arrives."""

from __future__ import annotations

import asyncio

from pymavlink.dialects.v20 import ardupilotmega as m

from gcs.link import connect
from missions import Cmd, MissionItem, to_item_int

# What the vehicle asks for, in this order: repeats, and a request for an earlier item after a
# later one (a stale copy that arrived late).
ASKED = (0, 0, 1, 2, 1, 3, 4, 4, 2, 5)
COUNT = 6


def test_duplicated_and_reordered_requests_are_answered_and_the_ack_ends_the_upload() -> None:
    async def main() -> None:
        got: list[m.MAVLink_mission_item_int_message] = []
        wire = bytearray()
        all_items = asyncio.Event()
        send_ack = asyncio.Event()
        hung_up = asyncio.Event()

        async def vehicle(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
            mav = m.MAVLink(None, 1, 1)
            parser = m.MAVLink(None, 1, 1)

            def emit(msg: object) -> None:
                writer.write(msg.pack(mav))  # type: ignore[attr-defined]
                mav.seq = (mav.seq + 1) % 256

            emit(m.MAVLink_heartbeat_message(10, 3, 0, 0, 4, 3))
            asked = iter(ASKED)
            try:
                while data := await reader.read(4096):
                    wire.extend(data)
                    for msg in parser.parse_buffer(data) or []:
                        kind = msg.get_type()
                        if kind == "TIMESYNC" and msg.tc1 == 0:
                            emit(m.MAVLink_timesync_message(1, msg.ts1))
                        elif kind in ("MISSION_COUNT", "MISSION_ITEM_INT"):
                            if kind == "MISSION_ITEM_INT":
                                got.append(msg)
                            seq = next(asked, None)
                            if seq is None:
                                all_items.set()
                                await send_ack.wait()
                                emit(m.MAVLink_mission_ack_message(255, 190, 0, 0))
                            else:
                                emit(m.MAVLink_mission_request_message(255, 190, seq, 0))
            finally:
                writer.close()
                hung_up.set()

        server = await asyncio.start_server(vehicle, "127.0.0.1", 0)
        port = server.sockets[0].getsockname()[1]
        mirrored: list[bytes] = []
        items = [
            to_item_int(
                MissionItem(command=Cmd.NAV_WAYPOINT, lat_deg=-35.36 + s * 1e-5, lon_deg=149.16),
                s,
            )
            for s in range(COUNT)
        ]
        try:
            async with connect(
                f"tcp:127.0.0.1:{port}",
                on_frame=lambda d, _sysid, data: mirrored.append(data) if d == "tx" else None,
                timeout_s=5,
            ) as vehicle_link:
                upload = asyncio.create_task(vehicle_link.upload_only(items))
                await asyncio.wait_for(all_items.wait(), 5)
                await asyncio.sleep(0.05)
                assert not upload.done()  # every item sent, but no verdict yet
                send_ack.set()
                machine = await asyncio.wait_for(upload, 5)
            await asyncio.wait_for(hung_up.wait(), 5)  # it read all we sent
        finally:
            server.close()
            await server.wait_closed()
        assert machine.confirmed and machine.requests == len(ASKED)
        assert [msg.seq for msg in got[: len(ASKED)]] == list(ASKED)
        # While the verdict was withheld the client's timer sent the last item again (how a
        # lost ACK is recovered); nothing else.
        assert {msg.seq for msg in got[len(ASKED) :]} <= {COUNT - 1}
        for msg in got:
            sent = items[msg.seq]
            assert (msg.x, msg.y, msg.command, msg.frame) == (
                sent.x,
                sent.y,
                sent.command,
                sent.frame,
            )
        # The mirror saw every frame, byte for byte as the vehicle read them, in order.
        assert b"".join(mirrored) == bytes(wire)

    asyncio.run(main())
