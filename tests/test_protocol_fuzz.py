"""Random and mutated input into the brick's C parsers (stream and LNP
framing, ISO-TP, message decode), in the ASan+UBSan protovec build (an
unpaired brick): no crash, no sanitizer report, nothing but whole valid
frames accepted, and no state change from input that is not a valid
command; and the same malformed commands, properly signed, into a paired
brick (libbrick.so), whose decoder then sees them."""

from __future__ import annotations

import random

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from brickrl.paths import BUILD
from brickrl.protocol import defs
from brickrl.protocol.cbrick import CBrick
from brickrl.protocol.framing import lnp_encode, stream_encode
from brickrl.tasks.vectors import run_binary

from .signing import KEY, tx_frames

PROTOVEC = BUILD / "host" / "protovec"
frames_st = st.lists(st.tuples(st.integers(0, 0x7FF), st.binary(max_size=64)), min_size=1, max_size=6)


def mutate(data: bytes, rng: random.Random, n: int) -> bytes:
    b = bytearray(data)
    for _ in range(n):
        op = rng.randrange(4)
        i = rng.randrange(len(b) + 1)
        if op == 0 and b:
            del b[min(i, len(b) - 1)]
        elif op == 1 and b:
            b[min(i, len(b) - 1)] ^= 1 << rng.randrange(8)
        elif op == 2:
            b.insert(i, rng.randrange(256))
        elif b:
            j = min(i, len(b) - 1)
            b.insert(j, b[j])
    return bytes(b)


def parsed(out: str, tag: str) -> list[tuple[int, bytes]]:
    res = []
    for line in out.splitlines():
        w = line.split()
        if w and w[0] == tag:
            res.append((int(w[1]), bytes.fromhex(w[2]) if len(w) > 2 else b""))
    return res


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(frames=frames_st, seed=st.integers(0, 2**32), damage=st.integers(0, 8), noise=st.binary(max_size=80))
def test_framings_accept_only_whole_valid_frames(frames, seed, damage, noise) -> None:  # type: ignore[no-untyped-def]
    rng = random.Random(seed)
    stream = noise + b"".join(stream_encode(i, d) for i, d in frames)
    lnp = noise + b"".join(lnp_encode(i, d) for i, d in frames)
    s_in, l_in = mutate(stream, rng, damage), mutate(lnp, rng, damage)
    out = run_binary([PROTOVEC], f"feed {s_in.hex()}\nfeed {l_in.hex()}\n")
    originals = set(frames)
    # parsers see both inputs; whatever they accept must be a frame that was sent
    for frame in parsed(out, "parsed-stream") + parsed(out, "parsed-lnp"):
        assert frame in originals
    if damage == 0 and not noise:
        assert parsed(out, "parsed-stream")[: len(frames)] == frames


@settings(max_examples=100, deadline=None)
@given(frames=st.lists(st.binary(min_size=0, max_size=64), min_size=1, max_size=40))
def test_isotp_receiver_survives_any_frames(frames: list[bytes]) -> None:
    script = "".join(f"tp {defs.TO_BRICK_BASE + 1} {f.hex()}\n" for f in frames)
    out = run_binary([PROTOVEC], script).splitlines()
    largest = defs.HEADER_LEN + defs.MAX_TABLE_CELLS + 2  # the receive buffer: a 72 x 9 table transfer
    for line in out:
        if line.startswith("tp "):
            _, event, length = line.split()
            assert event in {"0", "1", "2", "3", "4"} and 0 <= int(length) <= largest


ACK, PING, CONTROL = (defs.frame_id(n) for n in ("Ack", "Ping", "Control"))
COMMAND_IDS = [defs.frame_id(n) for n in ("Ping", "Control", "SetParams", "SetSeed", "SetNode")]
# beside the commands: an unused command id, the top of the command range, a reply id,
# node 1's ISO-TP channel and the TableHeader pseudo-message
OTHER_IDS = [
    max(COMMAND_IDS) + 1,
    defs.frame_id("Ack") - 1,
    defs.frame_id("Pong"),
    defs.TO_BRICK_BASE + 1,
    defs.frame_id("TableHeader"),
]


def _malformed(cmds: list[tuple[int, bytes]]) -> list[tuple[int, bytes]]:
    """Each command addressed to node 1 (or to all) cut short of its length."""
    out = []
    for can_id, data in cmds:
        msg = next((m for m in defs.db().messages if m.frame_id == can_id), None)
        if msg is not None and len(data) >= msg.length and data[:1] in (b"\x01", b"\xff"):
            data = data[: msg.length - 1]  # addressed to us, but cut short
        out.append((can_id, data))
    return out


def _refusals(acks: list[bytes]) -> None:
    for data in acks:  # acks to such input are refusals
        ack = defs.db().decode_message("Ack", data, decode_choices=False)
        assert ack["status"] != defs.STATUS["ok"]


@settings(max_examples=150, deadline=None)
@given(
    cmds=st.lists(
        st.tuples(st.sampled_from([*COMMAND_IDS, *OTHER_IDS]), st.binary(max_size=64)),
        min_size=1,
        max_size=20,
    )
)
def test_brick_is_unmoved_by_malformed_commands(cmds: list[tuple[int, bytes]]) -> None:
    """Commands of the wrong length, for other nodes, or unknown: refused or
    ignored, and the brick's state stays as it was."""
    lines = ["state", *(f"brick {can_id} {data.hex()}" for can_id, data in _malformed(cmds)), "state"]
    out = run_binary([PROTOVEC], "\n".join(lines) + "\n").splitlines()
    states = [line for line in out if line.startswith("state")]
    assert states[0] == states[-1]
    _refusals([bytes.fromhex(line.split()[2]) for line in out if line.startswith(f"out {ACK} ")])


def _state(b: CBrick) -> tuple[object, ...]:
    return (b.table(), b.params(), b.so.bs_node(), b.so.bs_running(), b.task(), b.greedy())


@settings(max_examples=150, deadline=None)
@given(
    cmds=st.lists(
        # bodies that leave room for the trailer in a 64-byte frame
        st.tuples(st.sampled_from([*COMMAND_IDS, *OTHER_IDS]), st.binary(max_size=56)),
        min_size=1,
        max_size=20,
    )
)
def test_a_paired_brick_is_unmoved_by_malformed_signed_commands(cmds: list[tuple[int, bytes]]) -> None:
    """The same, each frame signed by the brick's host with a fresh counter:
    only the command's own decode stands in the way."""
    b = CBrick(node=1, frame_len=64, host_key=KEY)
    before = _state(b)
    frames = []
    for can_id, data in _malformed(cmds):
        b.rx_frame(can_id, data, pad=False)  # the bytes as they come (padding would complete them)
        # every answer signed by the brick for this host (to a frame too short
        # for a trailer, bound to nothing)
        frames += tx_frames(b, unbound_replies=True)
    assert _state(b) == before
    _refusals([data for can_id, data in frames if can_id == ACK])


def test_the_fuzz_check_sees_the_bricks_acks() -> None:
    """The Ack id and layout above come from the DBC: a command cut short
    is answered by an Ack that says so (protovec's brick is not paired: it
    decodes Ping alone, and refuses the rest unread, in silence)."""
    ping = defs.db().encode_message("Ping", {"node": 1, "seq": 4, "host_version": defs.PROTOCOL_VERSION})
    control = defs.db().encode_message("Control", {"node": 1, "seq": 5, "op": 0})
    script = f"brick {PING} {ping[:-1].hex()}\nbrick {CONTROL} {control.hex()}\n"
    out = run_binary([PROTOVEC], script).splitlines()
    acks = [line for line in out if line.startswith(f"out {ACK} ")]
    got = [defs.db().decode_message("Ack", bytes.fromhex(a.split()[2]), decode_choices=False) for a in acks]
    assert [(a["seq"], a["cmd"], a["status"]) for a in got] == [
        (4, PING & 0xFF, defs.STATUS["bad_length"]),
    ]


def test_the_signed_fuzz_check_sees_the_bricks_acks() -> None:
    """And a paired brick that decodes a signed command cut short (at a CAN
    FD length: SetParams' first 4 bytes and the trailer, 12) says so; a
    signed frame of no CAN FD length goes unanswered; whole, a command
    runs: the refusals above are the decoder's."""
    b = CBrick(node=1, frame_len=64, host_key=KEY)
    rates = {"algo": 0, "rounding": 1, "alpha": 1, "gamma": 1, "epsilon": 1, "task": 0}
    params = defs.db().encode_message("SetParams", {"node": 1, "seq": 4, **rates})
    b.rx_frame(defs.frame_id("SetParams"), params[:4], pad=False)
    errors = b.errors()
    b.rx_frame(CONTROL, defs.db().encode_message("Control", {"node": 1, "seq": 6, "op": 0})[:3], pad=False)
    assert b.errors() == errors + 1
    b.rx_frame(CONTROL, defs.db().encode_message("Control", {"node": 1, "seq": 5, "op": 0}))
    got = [defs.db().decode_message("Ack", d, decode_choices=False) for i, d in tx_frames(b) if i == ACK]
    assert [(a["seq"], a["status"]) for a in got] == [(4, defs.STATUS["bad_length"]), (5, defs.STATUS["ok"])]
    assert b.so.bs_running() == 1
