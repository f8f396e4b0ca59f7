"""Chunked table transfers with selective repeat (protocol/README.md,
"Tables on byte links"): the brick applies only a whole, checked table,
answers what is missing, and the host completes transfers on links that
damage bytes; CAN keeps ISO-TP."""

from __future__ import annotations

import pytest

from brickrl.protocol import defs
from brickrl.protocol.cbrick import CBrick, Faults
from brickrl.protocol.chunked import ChunkSizer
from brickrl.protocol.client import pack_table
from brickrl.protocol.loopback import open_link

db = defs.db()


def _frame(name: str, **signals: int) -> tuple[int, bytes]:
    return defs.frame_id(name), db.encode_message(name, {"node": 1, **signals})


def _begin_upload(brick: CBrick, seq: int, size: int, chunk: int) -> None:
    brick.rx_frame(*_frame("XferBegin", seq=seq, dir=0, chunk=chunk, size=size, copies=1))
    acks = [db.decode_message(i, d) for i, d in brick.tx_frames() if i == defs.frame_id("Ack")]
    assert acks and acks[-1]["status"] == "ok"


def _chunk(brick: CBrick, seq: int, i: int, data: bytes) -> None:
    head = db.encode_message("UpChunk", {"node": 1, "seq": seq, "index": i})
    brick.rx_frame(defs.frame_id("UpChunk"), head + data)


def _check(brick: CBrick, seq: int) -> dict:
    brick.rx_frame(*_frame("XferCheck", seq=seq))
    out = [(i, db.decode_message(i, d, decode_choices=False)) for i, d in brick.tx_frames()]
    assert len(out) == 1
    return {"id": out[0][0], **out[0][1]}


def test_the_brick_applies_an_upload_only_whole_and_says_what_is_missing() -> None:
    brick = CBrick(node=1, frame_len=64)
    old = brick.table()
    table = bytes((i * 11) & 0xFF for i in range(216))
    payload = pack_table(table, 24, 9, seq=7)
    chunk = 20
    parts = [payload[i : i + chunk] for i in range(0, len(payload), chunk)]
    _begin_upload(brick, 7, len(payload), chunk)
    for i, part in enumerate(parts):
        if i not in (2, 5):
            _chunk(brick, 7, i, part)
    state = _check(brick, 7)
    assert state["id"] == defs.frame_id("XferState")
    assert state["first"] == 2 and state["bits"] == 1 << (5 - 2 - 1)
    assert brick.table() == old  # nothing applied yet
    for i in (2, 5):
        _chunk(brick, 7, i, parts[i])
    acks = [db.decode_message(i, d, decode_choices=False) for i, d in brick.tx_frames()]
    assert acks[-1]["cmd"] == defs.UPLOAD_CMD and acks[-1]["status"] == defs.STATUS["ok"]
    assert brick.table() == table
    again = _check(brick, 7)  # a lost Ack costs one more check: the same answer
    assert again["id"] == defs.frame_id("Ack") and again["status"] == defs.STATUS["ok"]


def test_a_whole_upload_that_fails_its_crc_is_refused_and_changes_nothing() -> None:
    brick = CBrick(node=1, frame_len=64)
    old = brick.table()
    payload = bytearray(pack_table(bytes(range(216)), 24, 9, seq=3))
    payload[50] ^= 0x10  # every chunk frame is whole, the transfer is not
    _begin_upload(brick, 3, len(payload), 61)
    for i in range(0, len(payload), 61):
        _chunk(brick, 3, i // 61, bytes(payload[i : i + 61]))
    acks = [db.decode_message(i, d) for i, d in brick.tx_frames() if i == defs.frame_id("Ack")]
    assert acks[-1]["status"] == "bad_crc" and brick.table() == old


def test_chunks_that_do_not_belong_are_ignored() -> None:
    brick = CBrick(node=1, frame_len=64)
    payload = pack_table(bytes(216), 24, 9, seq=4)
    _begin_upload(brick, 4, len(payload), 30)
    _chunk(brick, 9, 0, payload[:30])  # another transfer's
    _chunk(brick, 4, 0, payload[:29])  # one byte short
    _chunk(brick, 4, 200, payload[:30])  # past the end
    assert _check(brick, 4)["first"] == 0
    brick.rx_frame(*_frame("XferCheck", seq=77))
    ack = db.decode_message(defs.frame_id("Ack"), brick.tx_frames()[0][1])
    assert ack["status"] == "no_transfer"


def test_the_chunk_size_and_copies_follow_the_error_rate() -> None:
    sizer = ChunkSizer(max_chunk=61, overhead=11)
    assert sizer.chunk() == 61 and sizer.copies(30) == 1
    for _ in range(6):
        sizer.observe(20, 15, 61)  # most 72-byte frames lost: about 2% of bytes
    mid = sizer.chunk()
    assert 4 <= mid < 61
    for _ in range(6):
        sizer.observe(20, 12, mid, copies=2)
    assert sizer.chunk() <= mid and sizer.copies(mid + 11) >= 2
    for _ in range(12):
        sizer.observe(20, 0, 61)
    assert sizer.chunk() == 61  # a link that got better is trusted again


@pytest.mark.parametrize("kind, rate", [("pty-fd", 0.05), ("pty", 0.05), ("lnp-fd", 0.01), ("tcp-fd", 0.05)])
def test_transfers_complete_on_a_link_that_damages_bytes(kind: str, rate: float) -> None:
    with open_link(kind, faults=Faults(rate, 5)) as link:
        c, b = link.client, link.brick
        assert c.chunked
        c.transfer_budget = 30
        params = b.params()
        for k in range(2):
            table = bytes((i * 3 + k) & 0xFF for i in range(216))
            c.upload_table(table, 24, 9)
            assert b.table() == table
            assert c.dump_table().table == table
        assert b.params() == params and b.so.bs_node() == 1 and not b.so.bs_running()


def test_can_keeps_isotp() -> None:
    with open_link("vcan-fd") as link:
        assert not link.client.chunked
        table = bytes(range(216))
        link.client.upload_table(table, 24, 9)
        assert link.client.dump_table().table == table
