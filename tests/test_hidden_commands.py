"""No frame hides inside another: every command the brick takes, encoded
for the link and repeated through a table upload's data, then each byte of
the carrying frames damaged in turn (flipped, zeroed, set to a start byte,
dropped, doubled) and pairs of bytes: the hidden command never runs. A run
command always shows (an Ack or a Pong, or a state change), so the test
watches every reply and the brick's whole state, on the stream framing
and on LNP, against the C brick (libbrick.so)."""

from __future__ import annotations

import random
from collections.abc import Callable, Iterator

import pytest

from brickrl.protocol import defs
from brickrl.protocol.auth import HostAuth
from brickrl.protocol.cbrick import CBrick
from brickrl.protocol.client import pack_table
from brickrl.protocol.framing import lnp_encode, stream_encode

from .signing import KEY, raw_frames

NODE = 1
TABLE = 24 * 9
ACK, PAIR = defs.frame_id("Ack"), defs.frame_id("Pair")
# the refusals of a frame the brick did not take as its host's: it did not run
AUTH_REFUSALS = {defs.STATUS[n] for n in ("not_paired", "unsigned", "bad_tag", "stale")}


def _hidden() -> Iterator[tuple[str, int, bytes]]:
    """Every command of the DBC the brick answers, for node 1, with values
    that would change something or be answered if run."""
    db = defs.db()
    ping = {"node": NODE, "seq": 9, "host_version": defs.PROTOCOL_VERSION}
    yield "Ping", defs.frame_id("Ping"), db.encode_message("Ping", ping)
    for op, code in defs.OPS.items():
        data = db.encode_message("Control", {"node": NODE, "seq": 9, "op": code})
        yield f"Control {op}", defs.frame_id("Control"), data
    params = {"node": NODE, "seq": 9, "algo": 1, "rounding": 2, "alpha": 200, "gamma": 64, "epsilon": 250}
    yield "SetParams", defs.frame_id("SetParams"), db.encode_message("SetParams", params | {"task": 0})
    seed = {"node": NODE, "seq": 9, "seed": 0xDEADBEEF}
    yield "SetSeed", defs.frame_id("SetSeed"), db.encode_message("SetSeed", seed)
    new_node = {"node": NODE, "seq": 9, "new_node": 2}
    yield "SetNode", defs.frame_id("SetNode"), db.encode_message("SetNode", new_node)
    dump = defs.choices("XferBegin", "dir")["dump"]
    begin = {"node": NODE, "seq": 9, "dir": dump, "chunk": 8, "size": 0, "copies": 1}
    yield "XferBegin", defs.frame_id("XferBegin"), db.encode_message("XferBegin", begin)
    yield "XferCheck", defs.frame_id("XferCheck"), db.encode_message("XferCheck", {"node": NODE, "seq": 9})
    # a Pair code, unsigned as every Pair before the confirm: run, it shows a new code
    yield "Pair", PAIR, db.encode_message("Pair", {"node": NODE, "seq": 9, "op": 0})
    # UpChunk and XferResend act only inside a transfer the host began with
    # XferBegin, which the brick answers: hidden alone they change nothing.


HIDDEN = list(_hidden())


def _signed(host: HostAuth, can_id: int, data: bytes) -> bytes:
    """The frame as the brick's host signs it: with the pairing key and
    host's next counter; a Pair code as it goes, unsigned."""
    return data if can_id == PAIR else host.sign(can_id, data)


def _segments(payload: bytes) -> list[tuple[int, bytes]]:
    """ISO-TP frames of 64 bytes, as the host's stack sends an upload."""
    to = defs.TO_BRICK_BASE + NODE
    out = [(to, bytes([0x10 | len(payload) >> 8, len(payload) & 0xFF]) + payload[:62])]
    at, sn = 62, 1
    while at < len(payload):
        out.append((to, bytes([0x20 | sn]) + payload[at : at + 63]))
        at, sn = at + 63, (sn + 1) & 0xF
    return out


def _brick() -> CBrick:
    """A new brick paired with KEY: it has taken no counter yet."""
    brick = CBrick(node=NODE, frame_len=64, seed=3, key=KEY)
    brick.hand_on()  # a hidden Pair would run: nothing but framing stands in its way
    return brick


def _snapshot(b: CBrick) -> tuple[object, ...]:
    store = b.store()  # less the counter floors and the CRC, which a landed upload moves on
    state = (b.table(), b.params(), b.so.bs_node(), b.so.bs_running(), b.task(), b.greedy(), b.paired())
    state = (*state, b.pair_code())  # the code the brick shows
    return (*state, store[:31], store[39:-2])


def _replies(b: CBrick) -> list[tuple[int, bytes]]:
    """What the brick answered, less ISO-TP flow control and the upload's
    Ack (trailers and all: any other frame is a reply, signed or not)."""
    out = []
    for can_id, data in raw_frames(b):
        if can_id == defs.TO_HOST_BASE + NODE and data[:1] == b"\x30":
            continue
        if can_id == ACK and data[2] == defs.UPLOAD_CMD:
            continue
        out.append((can_id, data))
    return out


def _ran(replies: list[tuple[int, bytes]]) -> bool:
    """A reply of a command that ran: anything but a refusal of its signature."""
    length = defs.db().get_message_by_name("Ack").length
    for can_id, data in replies:
        if can_id != ACK:
            return True
        if (
            defs.db().decode_message("Ack", data[:length], decode_choices=False)["status"]
            not in AUTH_REFUSALS
        ):
            return True
    return False


Damage = Callable[[bytearray, int], None]
DAMAGE: dict[str, Damage] = {
    "flip low bit": lambda w, i: w.__setitem__(i, w[i] ^ 0x01),
    "flip high bit": lambda w, i: w.__setitem__(i, w[i] ^ 0x80),
    "zero": lambda w, i: w.__setitem__(i, 0x00),
    "LNP start": lambda w, i: w.__setitem__(i, 0xF0),
    "old stream start": lambda w, i: w.__setitem__(i, 0xA5),
    "drop": lambda w, i: w.__delitem__(i),
    "double": lambda w, i: w.insert(i, w[i]),
}


@pytest.mark.parametrize("lnp", [False, True], ids=["stream", "lnp"])
def test_no_hidden_command_runs_whatever_byte_is_damaged(lnp: bool) -> None:
    """The hidden frames are signed as the host would sign them, with a
    counter above every one the brick took when they would reach it: were
    one framed, it would run; only framing stands in the way."""
    enc = lnp_encode if lnp else stream_encode
    rng = random.Random(41 + lnp)
    tried = 0
    for what, can_id, data in HIDDEN:
        host = HostAuth(KEY)
        hidden = enc(can_id, _signed(host, can_id, data))
        # the hidden frame's counter (a Pair's is not checked): fresh to a brick below it
        fresh_from = host.counter if can_id != PAIR else 1 << 32
        table = (hidden * (TABLE // len(hidden) + 1))[:TABLE]
        payload = host.sign(defs.frame_id("TableHeader"), pack_table(table, 24, 9, seq=5))
        frames = [enc(i, d) for i, d in _segments(payload)]
        carriers = b"".join(frames)
        # the hidden frame, sent as itself, does run: the watch can see it
        brick = _brick()
        before = _snapshot(brick)
        brick.feed(hidden, lnp)
        assert _ran(_replies(brick)) or _snapshot(brick) != before, what
        # and the carrying upload, undamaged, lands whole
        brick = _brick()
        brick.feed(carriers, lnp)
        assert not _replies(brick) and brick.table() == table, what
        brick = _brick()
        before = _snapshot(brick)
        cases = [(name, [i]) for i in range(len(carriers)) for name in DAMAGE]
        cases += [("flip low bit", sorted(rng.sample(range(len(carriers)), 2))) for _ in range(150)]
        cases += [("zero", [i, i + 1]) for i in range(len(carriers) - 1)]
        for name, where in cases:
            assert brick.counters()[0] < fresh_from, "the hidden frame would be stale"
            wire = bytearray(carriers)
            for i in reversed(where):
                DAMAGE[name](wire, i)
            brick.feed(bytes(wire) + b"\x00" * (not lnp), lnp)
            replies = _replies(brick)
            assert not replies, f"{what} ran from a frame damaged ({name} at {where}): {replies}"
            now = _snapshot(brick)
            if now != before:  # only the carrying upload itself may land, whole
                assert now[0] == table and now[1:] == before[1:], f"{what}: {name} at {where}"
                brick = _brick()
            tried += 1
    assert tried > 20_000


def _placed(hidden: bytes) -> bytes:
    """Table bytes that put an LNP packet on the wire byte for byte but its
    F0s, as an attacker who chooses a table would: the LNP payload is COBS
    with F0 kept out by XOR, and COBS copies a run of bytes without a zero
    as it is, so the packet XOR F0 in the data comes out as the packet
    itself, each F0 of it (a zero in the data) turned into a COBS code."""
    return bytes(b ^ 0xF0 for b in hidden)


def test_a_packet_placed_in_a_tables_bytes_never_runs_on_lnp() -> None:
    """The placement above, then every byte of the carrying frames set to
    F0 in turn (the one damaged byte that supplies the hidden packet's
    start) and every byte flipped: the deframer drops a failed packet
    whole, so what was placed inside it is never read (C and Python: the
    brick here, tests/test_framing_agree.py for the two agreeing)."""
    from brickrl.protocol.framing import Deframer

    tried = 0
    for what, can_id, data in HIDDEN:
        host = HostAuth(KEY)
        signed = _signed(host, can_id, data)
        hidden = lnp_encode(can_id, signed)
        fresh_from = host.counter if can_id != PAIR else 1 << 32
        # inside one ISO-TP frame (the second carries payload bytes 62..124)
        lead = 63 - defs.HEADER_LEN
        table = (bytes([0x11]) * lead + _placed(hidden) + bytes([0x22]) * TABLE)[:TABLE]
        payload = host.sign(defs.frame_id("TableHeader"), pack_table(table, 24, 9, seq=5))
        carriers = b"".join(lnp_encode(i, d) for i, d in _segments(payload))
        # the attack is real: the packet is on the wire but for its F0
        assert hidden[1:] in carriers, what
        brick = _brick()
        before = _snapshot(brick)
        for i in range(len(carriers)):
            for damage in ("LNP start", "flip low bit"):
                wire = bytearray(carriers)
                DAMAGE[damage](wire, i)
                assert (can_id, signed) not in Deframer(lnp=True).feed(bytes(wire)), (what, damage, i)
                assert brick.counters()[0] < fresh_from
                brick.feed(bytes(wire), True)
                replies = _replies(brick)
                assert not replies, f"{what} ran from a frame damaged ({damage} at {i}): {replies}"
                now = _snapshot(brick)
                if now != before:
                    assert now[0] == table and now[1:] == before[1:], f"{what}: {damage} at {i}"
                    brick = _brick()
                tried += 1
    assert tried > 5_000
