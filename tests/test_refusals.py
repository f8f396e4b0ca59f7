"""A paired brick gives nothing for free (protocol/README.md, "Pairing and
signed frames", protocol 4): it acts on no frame that is unsigned, badly
signed or stale, the transfer queries and Ping included; it refuses in
silence and counts each refusal in Status's errors; after a bad tag it
checks no tag for AuthHoldoffMs; a transfer's state ends with it.

The C brick itself, frame by frame, on its own clock: the test is both its
host (CBrick(host_key=...) signs) and an outsider (raw bytes)."""

from __future__ import annotations

from brickrl.protocol import auth, defs
from brickrl.protocol.cbrick import CBrick
from brickrl.protocol.framing import fd_length

from .signing import KEY, raw_frames, tx_frames

db = defs.db()
OUTSIDER = auth.MacKey(bytes(range(0x70, 0x80)))
DOWN_CHUNK, ACK = defs.frame_id("DownChunk"), defs.frame_id("Ack")


def _brick() -> CBrick:
    b = CBrick(node=1, frame_len=64, host_key=KEY)
    b.so.bs_set_time(0)
    return b


def _body(name: str, **signals: int) -> tuple[int, bytes]:
    return defs.frame_id(name), db.encode_message(name, {"node": 1, **signals})


def _outsider(b: CBrick, name: str, signed: bool = False, **signals: int) -> None:
    """A frame as an outsider sends it: unsigned, or signed with a key of its own."""
    fid, body = _body(name, **signals)
    body += bytes(fd_length(len(body) + (auth.TRAILER if signed else 0)) - len(body))
    data = (
        auth.seal(OUTSIDER, auth.TO_BRICK, fid, body[: len(body) - auth.TRAILER], 10**6) if signed else body
    )
    b.so.bs_rx_frame(fid, data, len(data))


def _begin_dump(b: CBrick, seq: int) -> int:
    """The owner's dump: the number of chunks it takes."""
    b.rx_frame(*_body("XferBegin", seq=seq, dir=1, chunk=61, size=0, copies=1))
    frames = tx_frames(b)
    acks = [db.decode_message(i, d) for i, d in frames if i == ACK]
    assert acks and acks[0]["status"] == "ok", acks
    return sum(i == DOWN_CHUNK for i, _ in frames)


def test_unsigned_queries_and_pings_get_nothing_and_are_counted() -> None:
    b = _brick()
    chunks = _begin_dump(b, 7)
    assert chunks >= 4
    errors = b.errors()
    # the attack that cost 9 s of IR: an unsigned XferResend for every chunk, 4 copies each
    _outsider(b, "XferResend", seq=7, first=0, bits=0xFFFFFFFF, copies=4)
    _outsider(b, "XferCheck", seq=7)
    _outsider(b, "Ping", seq=1, host_version=defs.PROTOCOL_VERSION)
    assert raw_frames(b) == [], "a paired brick answered an unsigned frame"
    assert b.errors() == errors + 3
    # the owner's own resend, signed and fresh, is obeyed
    b.rx_frame(*_body("XferResend", seq=7, first=0, bits=0xFFFFFFFF, copies=1))
    assert sum(i == DOWN_CHUNK for i, _ in tx_frames(b)) == chunks


def test_a_stale_query_is_refused_like_a_stale_command() -> None:
    b = _brick()
    _begin_dump(b, 7)
    assert b.host is not None
    fid, body = _body("XferResend", seq=7, first=0, bits=0xFFFFFFFF, copies=4)
    recorded = b.host.sign(fid, body)  # the owner's, captured on the air
    b.so.bs_rx_frame(fid, recorded, len(recorded))
    assert sum(i == DOWN_CHUNK for i, _ in raw_frames(b)) > 0
    errors = b.errors()
    b.so.bs_rx_frame(fid, recorded, len(recorded))  # replayed
    assert raw_frames(b) == [] and b.errors() == errors + 1


def _idle(b: CBrick, ms: int, t0: int = 0) -> int:
    """The brick's clock from t0 on by ms, polled every 100 ms as its loop
    would; the time it ends at."""
    for t in range(100, ms + 1, 100):
        b.so.bs_set_time(t0 + t)
        b.so.bs_poll()
    raw_frames(b)  # Status frames: not what is asked about
    return t0 + ms


def test_a_dump_ends_when_no_frame_of_it_comes_for_xfer_idle_ms() -> None:
    b = _brick()
    chunks = _begin_dump(b, 7)
    t = _idle(b, defs.XFER_IDLE_MS - defs.STATUS_PERIOD_MS)
    b.rx_frame(*_body("XferResend", seq=7, first=0, bits=0xFFFFFFFF, copies=1))  # still under way
    assert sum(i == DOWN_CHUNK for i, _ in tx_frames(b)) == chunks
    _idle(b, defs.XFER_IDLE_MS + defs.STATUS_PERIOD_MS, t)
    b.rx_frame(*_body("XferResend", seq=7, first=0, bits=0xFFFFFFFF, copies=1))  # it has ended
    assert tx_frames(b) == []


def test_an_upload_abandoned_half_way_ends_too() -> None:
    b = _brick()
    b.rx_frame(*_body("XferBegin", seq=9, dir=0, chunk=40, size=232, copies=1))
    assert [db.decode_message(i, d)["status"] for i, d in tx_frames(b) if i == ACK] == ["ok"]
    head = db.encode_message("UpChunk", {"node": 1, "seq": 9, "index": 0})
    b.rx_frame(defs.frame_id("UpChunk"), head + bytes(40))
    b.rx_frame(*_body("XferCheck", seq=9))
    assert [i for i, _ in tx_frames(b)] == [defs.frame_id("XferState")]  # under way
    _idle(b, defs.XFER_IDLE_MS + defs.STATUS_PERIOD_MS)
    b.rx_frame(*_body("XferCheck", seq=9))
    (ack,) = [db.decode_message(i, d) for i, d in tx_frames(b) if i == ACK]
    assert ack["status"] == "no_transfer"


def test_after_a_bad_tag_no_tag_is_checked_for_the_hold_off() -> None:
    """Guesses come no faster than one per AuthHoldoffMs: the owner's own
    frame, right after a wrong one, waits out the hold-off as well."""
    b = _brick()
    for t0 in (1000, 5000):
        b.so.bs_set_time(t0)
        _outsider(b, "Control", signed=True, seq=3, op=defs.OPS["reset_table"])
        errors = b.errors()
        b.so.bs_set_time(t0 + defs.AUTH_HOLDOFF_MS - 1)
        b.rx_frame(*_body("Control", seq=4, op=defs.OPS["start"]))
        assert tx_frames(b) == [] and b.errors() == errors + 1 and not b.so.bs_running()
        b.so.bs_set_time(t0 + defs.AUTH_HOLDOFF_MS)
        b.rx_frame(*_body("Control", seq=5, op=defs.OPS["start"]))
        assert [db.decode_message(i, d)["status"] for i, d in tx_frames(b) if i == ACK] == ["ok"]
        assert b.so.bs_running()
        b.rx_frame(*_body("Control", seq=6, op=defs.OPS["stop"]))
        tx_frames(b)
