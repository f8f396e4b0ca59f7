"""The brick's table-driven message codec (firmware/proto/msg_codec.c, with
layouts protocol/gen.py writes from the DBC) against cantools' Python codec:
every message, random signal values both ways, short buffers refused."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from brickrl.paths import BUILD
from brickrl.protocol import defs
from brickrl.vectors import run_binary

MESSAGES = list(defs.db().messages)


def _protovec(lines: list[str]) -> list[str]:
    return run_binary([BUILD / "host" / "protovec"], "\n".join(lines) + "\n").splitlines()


def _value(sig) -> st.SearchStrategy[int]:  # type: ignore[no-untyped-def]
    # within the DBC's range, which cantools enforces on encode
    lo, hi = (
        (-(1 << (sig.length - 1)), (1 << (sig.length - 1)) - 1)
        if sig.is_signed
        else (0, (1 << sig.length) - 1)
    )
    return st.integers(
        int(sig.minimum if sig.minimum is not None else lo),
        int(sig.maximum if sig.maximum is not None else hi),
    )


@st.composite
def _message_values(draw) -> tuple:  # type: ignore[no-untyped-def]
    msg = draw(st.sampled_from(MESSAGES))
    return msg, {s.name: draw(_value(s)) for s in msg.signals}


@settings(max_examples=60, deadline=None)
@given(st.lists(_message_values(), min_size=1, max_size=40))
def test_pack_and_unpack_agree_with_cantools(batch) -> None:  # type: ignore[no-untyped-def]
    lines, expect = [], []
    for msg, values in batch:
        data = msg.encode(values, scaling=False)
        lines.append(f"pack {msg.name} " + " ".join(str(values[s.name]) for s in msg.signals))
        expect.append(f"pack {data.hex()}")
        lines.append(f"unpack {msg.name} {data.hex()}")
        expect.append(f"unpack {msg.name} 0 " + " ".join(f"{s.name}={values[s.name]}" for s in msg.signals))
    assert _protovec(lines) == expect


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(MESSAGES), st.data())
def test_any_bytes_unpack_as_cantools_reads_them(msg, data) -> None:  # type: ignore[no-untyped-def]
    # longer frames than the message (CAN FD padding, 64-byte link frames)
    # are read as cantools reads them: by the message's own bytes
    raw = data.draw(st.binary(min_size=msg.length, max_size=msg.length + 8))
    want = msg.decode(raw[: msg.length], decode_choices=False, scaling=False)
    out = _protovec([f"unpack {msg.name} {raw.hex()}"])
    assert out == [f"unpack {msg.name} 0 " + " ".join(f"{s.name}={want[s.name]}" for s in msg.signals)]


def test_short_buffers_are_refused_both_ways() -> None:
    lines, expect = [], []
    for msg in MESSAGES:
        zeros = " ".join("0" for _ in msg.signals)
        lines.append(f"unpack {msg.name} {'00' * (msg.length - 1)}")
        expect.append(f"unpack {msg.name} -1")
        lines.append(f"pack {msg.name} {zeros} size={msg.length - 1}")
        expect.append("pack -1")
        lines.append(f"pack {msg.name} {zeros} size={msg.length}")
        expect.append(f"pack {'00' * msg.length}")
    assert _protovec(lines) == expect


def test_bits_above_a_signal_are_dropped() -> None:
    telemetry = defs.db().get_message_by_name("Telemetry")
    # explored is one bit, step 24 bits: the overflow must not leak into the
    # neighbouring signals
    values = {"node": 1, "step": 0x12345678, "state": 2, "action": 3, "reward": -1, "explored": 3}
    masked = dict(values, step=0x345678, explored=1)
    out = _protovec(["pack Telemetry " + " ".join(str(values[s.name]) for s in telemetry.signals)])
    assert out == [f"pack {telemetry.encode(masked, scaling=False).hex()}"]
