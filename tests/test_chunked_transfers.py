"""Chunked table transfers with selective repeat (protocol/README.md,
"Tables on byte links"): the brick applies only a whole, checked table,
answers what is missing, and the host completes transfers on links that
damage bytes; CAN keeps ISO-TP."""

from __future__ import annotations

import pytest

from brickrl.protocol import auth, chunked, defs
from brickrl.protocol.cbrick import CBrick, Faults
from brickrl.protocol.chunked import ChunkSizer
from brickrl.protocol.client import pack_table
from brickrl.protocol.loopback import open_link

db = defs.db()
KEY = bytes(range(0x40, 0x50))
# a chunk fills a 64-byte frame with its header and the frame's trailer
MAX_CHUNK = 64 - auth.TRAILER - db.get_message_by_name("UpChunk").length


def _brick() -> CBrick:
    """The C brick paired with KEY, this test its host: every frame to it
    signed, every frame from it checked (brick.bad_tags)."""
    return CBrick(node=1, frame_len=64, host_key=KEY)


def _sealed(brick: CBrick, payload: bytes) -> bytes:
    """An upload's bytes with their trailer, signed before its XferBegin."""
    assert brick.host is not None
    return brick.host.sign(defs.frame_id("TableHeader"), payload)


def _frame(name: str, **signals: int) -> tuple[int, bytes]:
    return defs.frame_id(name), db.encode_message(name, {"node": 1, **signals})


def _begin_upload(brick: CBrick, seq: int, size: int, chunk: int) -> None:
    brick.rx_frame(*_frame("XferBegin", seq=seq, dir=0, chunk=chunk, size=size, copies=1))
    acks = [db.decode_message(i, d) for i, d in brick.tx_frames() if i == defs.frame_id("Ack")]
    assert acks and acks[-1]["status"] == "ok"


def _chunk(brick: CBrick, seq: int, i: int, data: bytes, pad: bool = True) -> None:
    head = db.encode_message("UpChunk", {"node": 1, "seq": seq, "index": i})
    brick.rx_frame(defs.frame_id("UpChunk"), head + data, pad=pad)


def _check(brick: CBrick, seq: int) -> dict:
    brick.rx_frame(*_frame("XferCheck", seq=seq))
    out = [(i, db.decode_message(i, d, decode_choices=False)) for i, d in brick.tx_frames()]
    assert len(out) == 1
    return {"id": out[0][0], **out[0][1]}


def test_the_brick_applies_an_upload_only_whole_and_says_what_is_missing() -> None:
    brick = _brick()
    old = brick.table()
    table = bytes((i * 11) & 0xFF for i in range(216))
    payload = _sealed(brick, pack_table(table, 24, 9, seq=7))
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
    assert brick.bad_tags == 0


def test_an_upload_signed_before_its_xferbegin_only_is_taken() -> None:
    # the transfer's trailer must be the host's, and newer than every
    # counter the brick took before the XferBegin
    brick = _brick()
    old = brick.table()
    table = bytes((i * 5 + 1) & 0xFF for i in range(216))
    assert brick.host is not None
    brick.rx_frame(*_frame("Control", seq=1, op=defs.OPS["stop"]))
    assert brick.tx_frames()
    taken = brick.counters()[0]
    stale = brick.host.sign(defs.frame_id("TableHeader"), pack_table(table, 24, 9, seq=8), counter=taken)
    forged = bytearray(_sealed(brick, pack_table(table, 24, 9, seq=9)))
    forged[-1] ^= 0x01
    for seq, payload, status in ((8, stale, "stale"), (9, bytes(forged), "bad_tag")):
        _begin_upload(brick, seq, len(payload), MAX_CHUNK)
        for i in range(0, len(payload), MAX_CHUNK):
            _chunk(brick, seq, i // MAX_CHUNK, payload[i : i + MAX_CHUNK])
        acks = [db.decode_message(i, d) for i, d in brick.tx_frames() if i == defs.frame_id("Ack")]
        assert [a["status"] for a in acks] == [status]
        # a refusal is bound to the tag it refuses: a forged one this host never sent
        assert brick.bad_tags == (status == "bad_tag")
        assert brick.table() == old


def test_an_xferbegin_sent_again_leaves_its_upload_fresh() -> None:
    # the host sends XferBegin again when its Ack is lost, and in copies on a
    # bad link (chunked.py), each with a counter of its own: the transfer's
    # trailer, signed before the first, must still be taken
    brick = _brick()
    table = bytes((i * 9 + 2) & 0xFF for i in range(216))
    payload = _sealed(brick, pack_table(table, 24, 9, seq=6))
    _begin_upload(brick, 6, len(payload), MAX_CHUNK)
    _begin_upload(brick, 6, len(payload), MAX_CHUNK)  # the same XferBegin, its Ack lost
    for i in range(0, len(payload), MAX_CHUNK):
        _chunk(brick, 6, i // MAX_CHUNK, payload[i : i + MAX_CHUNK])
    acks = [db.decode_message(i, d) for i, d in brick.tx_frames() if i == defs.frame_id("Ack")]
    assert [(a["cmd"], a["status"]) for a in acks] == [(defs.UPLOAD_CMD, "ok")]
    assert brick.table() == table and brick.bad_tags == 0


def test_a_whole_upload_that_fails_its_crc_is_refused_and_changes_nothing() -> None:
    brick = _brick()
    old = brick.table()
    payload = bytearray(pack_table(bytes(range(216)), 24, 9, seq=3))
    payload[50] ^= 0x10  # every chunk frame is whole, the transfer is not
    payload = bytearray(_sealed(brick, bytes(payload)))  # and signed as it is: its tag is good
    _begin_upload(brick, 3, len(payload), MAX_CHUNK)
    for i in range(0, len(payload), MAX_CHUNK):
        _chunk(brick, 3, i // MAX_CHUNK, bytes(payload[i : i + MAX_CHUNK]))
    acks = [db.decode_message(i, d) for i, d in brick.tx_frames() if i == defs.frame_id("Ack")]
    assert acks[-1]["status"] == "bad_crc" and brick.table() == old
    assert brick.bad_tags == 0


def test_a_chunk_longer_than_a_signed_frame_allows_is_refused() -> None:
    brick = _brick()
    payload = _sealed(brick, pack_table(bytes(216), 24, 9, seq=5))
    brick.rx_frame(*_frame("XferBegin", seq=5, dir=0, chunk=MAX_CHUNK + 1, size=len(payload), copies=1))
    acks = [db.decode_message(i, d) for i, d in brick.tx_frames() if i == defs.frame_id("Ack")]
    assert [a["status"] for a in acks] == ["bad_length"]
    _begin_upload(brick, 5, len(payload), MAX_CHUNK)


def test_chunks_that_do_not_belong_are_ignored() -> None:
    brick = _brick()
    payload = _sealed(brick, pack_table(bytes(216), 24, 9, seq=4))
    _begin_upload(brick, 4, len(payload), 30)
    _chunk(brick, 9, 0, payload[:30])  # another transfer's
    # one byte short, as it comes (padded, it would be the chunk with a 0 last:
    # the brick takes a chunk's length from the transfer)
    _chunk(brick, 4, 0, payload[:29], pad=False)
    _chunk(brick, 4, 200, payload[:30])  # past the end
    assert _check(brick, 4)["first"] == 0
    brick.rx_frame(*_frame("XferCheck", seq=77))
    ack = db.decode_message(defs.frame_id("Ack"), brick.tx_frames()[0][1])
    assert ack["status"] == "no_transfer"
    # a chunk of this transfer that is not signed by the host: dropped, no answer
    head = db.encode_message("UpChunk", {"node": 1, "seq": 4, "index": 0})
    errors = brick.errors()
    brick.so.bs_rx_frame(defs.frame_id("UpChunk"), head + payload[:30], 3 + 30)
    assert brick.tx_frames() == [] and brick.errors() == errors + 1
    assert _check(brick, 4)["first"] == 0
    assert brick.bad_tags == 0


def _dump_frames(brick: CBrick) -> tuple[list[dict], dict[int, bytes]]:
    """The brick's Acks and its dump chunks (index: data) sent since last asked."""
    acks, chunks = [], {}
    for i, d in brick.tx_frames():
        if i == defs.frame_id("Ack"):
            acks.append(db.decode_message(i, d, decode_choices=False))
        elif i == defs.frame_id("DownChunk"):
            chunks[d[2]] = d[3:]
    return acks, chunks


def test_a_copy_of_a_dumps_xferbegin_is_acknowledged_and_keeps_the_dump() -> None:
    """A host on a bad link sends XferBegin several times, each with its own
    counter. The brick takes the first and acknowledges every copy, but the
    dump stays the one it began: a fresh snapshot would carry a new trailer,
    and the chunks already on their way would no longer match it."""
    brick = _brick()
    begin = _frame("XferBegin", seq=9, dir=1, chunk=20, size=0, copies=1)
    brick.rx_frame(*begin)
    acks, first = _dump_frames(brick)
    assert [a["status"] for a in acks] == [defs.STATUS["ok"]] and len(first) == 12  # 236 bytes in 20s
    brick.rx_frame(*begin)  # the copy
    acks, again = _dump_frames(brick)
    assert [a["status"] for a in acks] == [defs.STATUS["ok"]] and again == {}
    brick.rx_frame(*_frame("XferResend", seq=9, first=0, bits=(1 << 11) - 1, copies=1))
    _, resent = _dump_frames(brick)
    assert resent == first  # the same snapshot, trailer and all
    data = b"".join(first[i] for i in range(12))[:236]
    assert brick.host is not None
    first_copy = brick.host.asked(begin[0])[-1:]
    assert brick.host.accept(defs.frame_id("TableHeader"), data, first_copy, ordered=False)
    # a new transfer (another seq) is a new snapshot
    brick.rx_frame(*_frame("XferBegin", seq=10, dir=1, chunk=20, size=0, copies=1))
    acks, other = _dump_frames(brick)
    assert acks[0]["status"] == defs.STATUS["ok"] and other[11] != first[11]
    assert brick.bad_tags == 0


def test_copies_double_while_a_round_trip_goes_unanswered() -> None:
    sizer = ChunkSizer(max_chunk=61, overhead=11, most_copies=12)
    assert [sizer.retry_copies(40, k) for k in range(6)] == [1, 2, 4, 8, 12, 12]
    for _ in range(6):
        sizer.observe_frames(10, 9, 40)  # nearly every 40-byte round trip lost
    many = sizer.copies(40)
    assert 1 < many <= 12 and sizer.retry_copies(40, 1) == min(12, 2 * many)
    half = ChunkSizer(max_chunk=61, overhead=11)  # half duplex: every copy is air time
    half.observe_frames(10, 9, 40)
    assert half.retry_copies(40, 5) == 4


@pytest.mark.parametrize("kind", ["pty-fd", "lnp-fd"])
def test_a_full_duplex_link_waits_briefly_and_sends_more_copies(kind: str) -> None:
    """On a full-duplex link a lost round trip costs a wait and a copy only
    its bytes: a transfer waits its air time and a little, not a command's
    timeout; a half-duplex one (IR) waits for the air as a command does."""
    with open_link(kind) as link:
        c = link.client
        ack = db.get_message_by_name("Ack").length
        if kind == "pty-fd":
            assert c._transfer_wait(16, ack) < c._reply_wait(16, ack) and c.chunk_sizer.most_copies == 12
        else:
            assert c._transfer_wait(16, ack) == c._reply_wait(16, ack) and c.chunk_sizer.most_copies == 4


def test_a_dump_is_opened_with_any_of_its_xferbegins_tags() -> None:
    """A dump is bound to the first XferBegin copy the brick took, which on a
    bad link may be older than the tags the host keeps per frame id: the
    host opens it with the tags its own XferBegins carried."""
    begin = defs.frame_id("XferBegin")
    with open_link("pty-fd") as link:
        c = link.client
        assert c.auth is not None
        c.ping()
        data = chunked.dump(c, 10.0)
        sent = list(c.dump_binds)
        assert sent and c.auth.asked(begin)[0] == sent[-1]
        for _ in range(auth.ASKED_KEPT):  # the kept tags move on
            c.auth.sign(begin, bytes(8))
        with pytest.raises(ValueError, match="not signed by this brick"):
            c._open_transfer(data, begin)
        assert c._open_transfer(data, begin, sent)[-216 - 2 : -2] == link.brick.table()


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


@pytest.mark.parametrize(
    "kind, rate", [("pty-fd", 0.05), ("pty", 0.05), ("lnp-fd", 0.01), ("tcp-fd", 0.05), ("pty-fd", 0.10)]
)
def test_transfers_complete_on_a_link_that_damages_bytes(kind: str, rate: float) -> None:
    faults = Faults(0.0, 5)
    with open_link(kind, faults=faults) as link:
        c, b = link.client, link.brick
        assert c.chunked
        c.transfer_budget = 30 if rate < 0.1 else 90  # the bench holds the times (reliability.md)
        # the host learns the brick's counter (a Ping) while the link is clean:
        # its retries are a command's, the transfers' damage is what is tested
        c.ping()
        faults.rate = rate
        params = b.params()
        for k in range(2):
            table = bytes((i * 3 + k) & 0xFF for i in range(216))
            c.upload_table(table, 24, 9)
            assert b.table() == table
            assert c.dump_table().table == table
        assert b.params() == params and b.so.bs_node() == 1 and not b.so.bs_running()
        assert link.counters["host_bytes"] > 0 and b.paired()


def test_can_keeps_isotp() -> None:
    with open_link("vcan-fd") as link:
        assert not link.client.chunked
        table = bytes(range(216))
        link.client.upload_table(table, 24, 9)
        assert link.client.dump_table().table == table


def test_a_dump_after_the_brick_restarted_learns_its_counters_again() -> None:
    """A restart (RUN, or Off and On, on the RCX) takes the counters up from
    their stored floors, above what the host used: the host's next transfer
    is refused as stale once, learns the brick's counter from a Ping and
    goes on (found on the emulated RCX: the dump after On failed)."""
    with open_link("lnp-fd") as link:
        c = link.client
        first = c.dump_table()
        c.control("stop")
        with link.brick.lock:  # the same brick started again, its store kept
            assert link.brick.so.bs_init(1, 64, 0, 1) == 1
        assert c.dump_table().table == first.table
