"""Random and mutated input into the brick's C parsers (stream and LNP
framing, ISO-TP, message decode), all in the ASan+UBSan protovec build:
no crash, no sanitizer report, nothing but whole valid frames accepted,
and no state change from input that is not a valid command."""

from __future__ import annotations

import random

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from brickrl.paths import BUILD
from brickrl.protocol import defs
from brickrl.protocol.framing import lnp_encode, stream_encode
from brickrl.vectors import run_binary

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
    lines = ["state"]
    for can_id, data in cmds:
        msg = next((m for m in defs.db().messages if m.frame_id == can_id), None)
        if msg is not None and len(data) >= msg.length and data[:1] in (b"\x01", b"\xff"):
            data = data[: msg.length - 1]  # addressed to us, but cut short
        lines.append(f"brick {can_id} {data.hex()}")
    lines.append("state")
    out = run_binary([PROTOVEC], "\n".join(lines) + "\n").splitlines()
    states = [line for line in out if line.startswith("state")]
    assert states[0] == states[-1]
    acks = [line for line in out if line.startswith(f"out {defs.frame_id('Ack')} ")]
    for line in acks:  # acks to such input are refusals
        ack = defs.db().decode_message("Ack", bytes.fromhex(line.split()[2]), decode_choices=False)
        assert ack["status"] != defs.STATUS["ok"]


def test_the_fuzz_check_sees_the_bricks_acks() -> None:
    """The Ack id and layout above come from the DBC: a command cut short
    is answered by an Ack that says so."""
    cut = defs.db().encode_message("Control", {"node": 1, "seq": 4, "op": 0})[:-1]
    out = run_binary([PROTOVEC], f"brick {defs.frame_id('Control')} {cut.hex()}\n").splitlines()
    acks = [line for line in out if line.startswith(f"out {defs.frame_id('Ack')} ")]
    ack = defs.db().decode_message("Ack", bytes.fromhex(acks[0].split()[2]), decode_choices=False)
    assert ack["status"] == defs.STATUS["bad_length"] and ack["seq"] == 4
