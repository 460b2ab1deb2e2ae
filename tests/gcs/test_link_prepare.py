"""MavlinkLink.prepare: a frame packed ahead goes out as it is only if it is the next one; the
vehicle always sees consecutive sequence numbers."""

from __future__ import annotations

import asyncio

from pymavlink.dialects.v20 import ardupilotmega as m

from gcs.link import MavlinkLink
from gcs.link._codec import new_mavlink


def test_a_prepared_frame_is_sent_only_when_nothing_went_first() -> None:
    async def main() -> None:
        got = bytearray()
        connected, hung_up = asyncio.Event(), asyncio.Event()

        async def client(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
            connected.set()
            try:
                while data := await reader.read(4096):
                    got.extend(data)
            finally:
                writer.close()
                await writer.wait_closed()
                hung_up.set()

        server = await asyncio.start_server(client, "127.0.0.1", 0)
        port = server.sockets[0].getsockname()[1]
        try:
            async with MavlinkLink(f"tcp:127.0.0.1:{port}") as link:
                await asyncio.wait_for(connected.wait(), 5)
                item = m.MAVLink_mission_item_int_message(1, 1, 4, 6, 16, 0, 1, 0, 0, 0, 0, 5, 6, 7)
                heartbeat = m.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3)
                link.prepare(item)
                sent = [link.send(item)]  # the prepared frame itself
                link.prepare(item)
                sent.append(link.send(heartbeat))  # took the prepared sequence number
                sent.append(link.send(item))  # so this one is packed afresh
            await asyncio.wait_for(hung_up.wait(), 5)
        finally:
            server.close()
            await server.wait_closed()
        msgs = new_mavlink().parse_buffer(bytes(got))
        assert [bytes(msg.get_msgbuf()) for msg in msgs] == sent
        assert [msg.get_type() for msg in msgs] == [
            "MISSION_ITEM_INT",
            "HEARTBEAT",
            "MISSION_ITEM_INT",
        ]
        assert [msg.get_seq() for msg in msgs] == [0, 1, 2]
        assert msgs[2].seq == 4 and msgs[2].x == 5

    asyncio.run(main())
