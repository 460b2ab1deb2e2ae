"""PackedItem: an upload's items packed once are the same bytes pymavlink packs for them, at
every sequence number, over a real socket with other frames in between, and signed."""

from __future__ import annotations

import asyncio
import math
import random

import pytest
from pymavlink.dialects.v20 import ardupilotmega as m

from gcs.link import MavlinkLink
from gcs.link._codec import PackedItem, encode, new_mavlink
from gcs.link._messages import SendItem
from logs import enable_signing
from missions import ItemInt


def random_item(rng: random.Random, seq: int) -> ItemInt:
    """Fields across their wire ranges; many zeros, so that MAVLink 2's cut of the payload's
    trailing zeros is exercised at every length."""

    def zero_or(value: float) -> float:
        return 0.0 if rng.random() < 0.4 else value

    return ItemInt(
        seq=seq,
        frame=rng.choice([0, 3, 5, 6, 10]),
        command=rng.choice([16, 20, 181, 183, 5001, 5100]),
        current=rng.choice([0, 0, 1]),
        autocontinue=rng.choice([0, 1, 1]),
        param1=zero_or(rng.uniform(-1e6, 1e6)),
        param2=zero_or(rng.choice([1.5, math.nan, -0.0, 1e-30])),
        param3=zero_or(rng.uniform(-10, 10)),
        param4=zero_or(rng.uniform(0, 360)),
        x=int(zero_or(rng.randint(-(2**31), 2**31 - 1))),
        y=int(zero_or(rng.randint(-(2**31), 2**31 - 1))),
        z=zero_or(rng.uniform(-500, 5000)),
        mission_type=rng.choice([0, 0, 1, 2]),
    )


def pymavlink_frame(item: ItemInt, target: tuple[int, int], mav: object) -> bytes:
    return bytes(encode(SendItem(item=item), *target).pack(mav))


@pytest.mark.parametrize("seed", range(3))
def test_a_packed_item_is_byte_for_byte_pymavlinks_frame(seed: int) -> None:
    rng = random.Random(seed)
    ours, theirs = new_mavlink(system=255, component=190), new_mavlink(system=255, component=190)
    for n in range(400):
        seq = rng.choice([n, rng.randint(0, 65535)])
        item = random_item(rng, seq)
        target = (rng.randint(1, 255), rng.randint(0, 255))
        ours.seq = theirs.seq = rng.randint(0, 255)
        frame = PackedItem(item, *target).pack(ours)
        assert frame == pymavlink_frame(item, target, theirs), item
        (parsed,) = new_mavlink(system=1, component=1).parse_buffer(frame)
        assert (parsed.seq, parsed.x, parsed.y, parsed.command) == (
            item.seq,
            item.x,
            item.y,
            item.command,
        )


def test_an_all_zero_payload_keeps_one_byte() -> None:
    item = ItemInt(
        seq=0,
        frame=0,
        command=0,
        current=0,
        autocontinue=0,
        param1=0.0,
        param2=0.0,
        param3=0.0,
        param4=0.0,
        x=0,
        y=0,
        z=0.0,
        mission_type=0,
    )
    frame = PackedItem(item, 0, 0).pack(new_mavlink())
    assert frame[1] == 1  # payload length
    assert frame == pymavlink_frame(item, (0, 0), new_mavlink())


def test_a_signed_link_gets_pymavlinks_signed_frame() -> None:
    key = bytes(range(32))
    sender, receiver = new_mavlink(), new_mavlink(system=1, component=1)
    enable_signing(sender, key)
    enable_signing(receiver, key)
    item = random_item(random.Random(7), 5)
    frame = PackedItem(item, 1, 1).pack(sender)
    assert frame[2] & 0x01  # signed
    (parsed,) = receiver.parse_buffer(frame)
    assert parsed.get_type() == "MISSION_ITEM_INT" and parsed.seq == 5


def test_packed_items_take_the_links_sequence_numbers_over_tcp() -> None:
    """A HEARTBEAT between two items takes the next sequence number; every frame the vehicle
    reads is the one ``send`` returned (what the recorder mirrors)."""

    async def main() -> tuple[bytes, list[bytes]]:
        got = bytearray()
        connected, hung_up = asyncio.Event(), asyncio.Event()

        async def vehicle(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
            connected.set()
            try:
                while data := await reader.read(4096):
                    got.extend(data)
            finally:
                writer.close()
                await writer.wait_closed()
                hung_up.set()

        server = await asyncio.start_server(vehicle, "127.0.0.1", 0)
        port = server.sockets[0].getsockname()[1]
        rng = random.Random(3)
        items = [PackedItem(random_item(rng, seq), 1, 1) for seq in range(3)]
        heartbeat = m.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3)
        try:
            async with MavlinkLink(f"tcp:127.0.0.1:{port}") as link:
                await asyncio.wait_for(connected.wait(), 5)
                sent = [link.send(items[0]), link.send(heartbeat)]
                sent += [link.send(items[1]), link.send(items[1]), link.send(items[2])]
            await asyncio.wait_for(hung_up.wait(), 5)
        finally:
            server.close()
            await server.wait_closed()
        return bytes(got), sent

    got, sent = asyncio.run(main())
    msgs = new_mavlink(system=1, component=1).parse_buffer(got)
    assert [bytes(msg.get_msgbuf()) for msg in msgs] == sent
    assert [msg.get_seq() for msg in msgs] == [0, 1, 2, 3, 4]
    assert [msg.get_type() for msg in msgs] == ["MISSION_ITEM_INT", "HEARTBEAT"] + [
        "MISSION_ITEM_INT"
    ] * 3
    assert [msg.seq for msg in msgs if msg.get_type() == "MISSION_ITEM_INT"] == [0, 1, 1, 2]
