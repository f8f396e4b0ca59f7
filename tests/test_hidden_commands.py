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
from brickrl.protocol.cbrick import CBrick
from brickrl.protocol.client import pack_table
from brickrl.protocol.framing import lnp_encode, stream_encode

NODE = 1
TABLE = 24 * 9


def _hidden() -> Iterator[tuple[str, int, bytes]]:
    """Every command of the DBC the brick answers, for node 1, with values
    that would change something or be answered if run."""
    db = defs.db()
    ping = {"node": NODE, "seq": 9, "host_version": 1}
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
    # UpChunk and XferResend act only inside a transfer the host began with
    # XferBegin, which the brick answers: hidden alone they change nothing.


HIDDEN = list(_hidden())


def _segments(payload: bytes) -> list[tuple[int, bytes]]:
    """ISO-TP frames of 64 bytes, as the host's stack sends an upload."""
    to = defs.TO_BRICK_BASE + NODE
    out = [(to, bytes([0x10 | len(payload) >> 8, len(payload) & 0xFF]) + payload[:62])]
    at, sn = 62, 1
    while at < len(payload):
        out.append((to, bytes([0x20 | sn]) + payload[at : at + 63]))
        at, sn = at + 63, (sn + 1) & 0xF
    return out


def _snapshot(b: CBrick) -> tuple[object, ...]:
    return (b.table(), b.params(), b.so.bs_node(), b.so.bs_running(), b.task(), b.greedy(), b.store())


def _replies(b: CBrick, lnp: bool) -> list[tuple[int, bytes]]:
    """What the brick answered, less ISO-TP flow control and the upload's Ack."""
    out = []
    for can_id, data in b.tx_frames():
        if can_id == defs.TO_HOST_BASE + NODE and data[:1] == b"\x30":
            continue
        if can_id == defs.frame_id("Ack") and data[2] == defs.UPLOAD_CMD:
            continue
        out.append((can_id, data))
    return out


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
    enc = lnp_encode if lnp else stream_encode
    brick = CBrick(node=NODE, frame_len=64, seed=3)
    rng = random.Random(41 + lnp)
    tried = 0
    for what, can_id, data in HIDDEN:
        hidden = enc(can_id, data)
        table = (hidden * (TABLE // len(hidden) + 1))[:TABLE]
        frames = [enc(i, d) for i, d in _segments(pack_table(table, 24, 9, seq=5))]
        carriers = b"".join(frames)
        # the hidden frame, sent as itself, does run: the watch can see it
        before = _snapshot(brick)
        brick.feed(hidden, lnp)
        assert _replies(brick, lnp) or _snapshot(brick) != before, what
        # and the carrying upload, undamaged, lands whole
        brick = CBrick(node=NODE, frame_len=64, seed=3)
        brick.feed(carriers, lnp)
        assert not _replies(brick, lnp) and brick.table() == table, what
        brick = CBrick(node=NODE, frame_len=64, seed=3)
        before = _snapshot(brick)
        cases = [(name, [i]) for i in range(len(carriers)) for name in DAMAGE]
        cases += [("flip low bit", sorted(rng.sample(range(len(carriers)), 2))) for _ in range(150)]
        cases += [("zero", [i, i + 1]) for i in range(len(carriers) - 1)]
        for name, where in cases:
            wire = bytearray(carriers)
            for i in reversed(where):
                DAMAGE[name](wire, i)
            brick.feed(bytes(wire) + b"\x00" * (not lnp), lnp)
            replies = _replies(brick, lnp)
            assert not replies, f"{what} ran from a frame damaged ({name} at {where}): {replies}"
            now = _snapshot(brick)
            if now != before:  # only the carrying upload itself may land, whole
                assert now[0] == table and now[1:] == before[1:], f"{what}: {name} at {where}"
                brick = CBrick(node=NODE, frame_len=64, seed=3)
            tried += 1
    assert tried > 20_000
