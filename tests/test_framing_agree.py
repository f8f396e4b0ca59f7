"""The C and Python deframers agree byte for byte: on random and mutated
streams of both framings, fed in random chunk sizes with the line going
quiet now and then (idle), the same frames come out in the same order and
the same bad pieces and junk bytes are counted (firmware/proto/stream.c
and lnp_stream.c against brickrl.protocol.framing)."""

from __future__ import annotations

import random

import pytest
from cobs import cobs

from brickrl.paths import BUILD
from brickrl.protocol.framing import (
    LNP_INTEGRITY,
    Deframer,
    cobs_decode,
    cobs_encode,
    lnp_encode,
    stream_encode,
)
from brickrl.tasks.vectors import run_binary

STREAMS = 3000  # per framing


def _frame_data(rng: random.Random) -> bytes:
    kind = rng.randrange(4)
    n = rng.choice([0, 1, 8, rng.randrange(65), 64])
    if kind == 0:
        return bytes(rng.randrange(256) for _ in range(n))
    if kind == 1:  # the framings' own special bytes, many of them
        return bytes(rng.choice([0x00, 0xF0, 0xA5, 0xFF, 0x01]) for _ in range(n))
    # frames hidden in the data: what an attacker would send
    inner = stream_encode(rng.randrange(0x800), bytes(rng.randrange(256) for _ in range(rng.randrange(9))))
    inner += lnp_encode(rng.randrange(0x800), bytes(rng.randrange(256) for _ in range(rng.randrange(9))))
    return (inner * 4)[:n]


def _mutate(rng: random.Random, wire: bytearray) -> None:
    for _ in range(rng.choice([0, 0, 1, 2, 5])):
        if not wire:
            return
        at = rng.randrange(len(wire))
        op = rng.randrange(5)
        if op == 0:
            wire[at] ^= 1 << rng.randrange(8)
        elif op == 1:
            del wire[at]
        elif op == 2:
            wire.insert(at, wire[at])
        elif op == 3:
            wire.insert(at, rng.choice([0x00, 0xF0]))
        else:
            wire[at] = rng.randrange(256)


def _stream(rng: random.Random, lnp: bool) -> bytes:
    enc = lnp_encode if lnp else stream_encode
    wire = bytearray()
    for _ in range(rng.randrange(1, 6)):
        if rng.random() < 0.2:
            wire += bytes(rng.randrange(256) for _ in range(rng.randrange(12)))
        wire += enc(rng.randrange(0x800), _frame_data(rng))
    if rng.random() < 0.1:  # a piece longer than any frame
        wire += bytes(rng.randrange(1, 256) for _ in range(rng.randrange(70, 200)))
    _mutate(rng, wire)
    return bytes(wire)


def _chunks(rng: random.Random, data: bytes) -> list[bytes]:
    out, at = [], 0
    while at < len(data):
        n = rng.choice([1, 2, 3, 7, rng.randrange(1, 200)])
        out.append(data[at : at + n])
        at += n
    return out


@pytest.mark.parametrize("lnp", [False, True], ids=["stream", "lnp"])
def test_c_and_python_deframers_agree_on_every_stream(lnp: bool) -> None:
    rng = random.Random(17 + lnp)
    lines: list[str] = []
    want: list[str] = []
    verb, tag = ("lfeed", "parsed-lnp") if lnp else ("sfeed", "parsed-stream")
    for _ in range(STREAMS):
        d = Deframer(lnp=lnp)
        lines.append("reset")
        for chunk in _chunks(rng, _stream(rng, lnp)):
            lines.append(f"{verb} {chunk.hex()}")
            want += [f"{tag} {i} {data.hex()}".rstrip() for i, data in d.feed(chunk)]
            if rng.random() < 0.15:  # the line goes quiet here
                lines.append("idle")
                want += [f"{tag} {i} {data.hex()}".rstrip() for i, data in d.idle()]
        lines.append("counts")
        if lnp:
            want.append(f"counts 0 0 {d.bad} {d.junk}")
        else:
            want.append(f"counts {d.bad} {d.junk} 0 0")
    got = run_binary([BUILD / "host" / "protovec"], "\n".join(lines) + "\n").splitlines()
    got = [" ".join(line.split()) for line in got]
    assert len(got) == len(want)
    for k, (g, w) in enumerate(zip(got, want, strict=True)):
        assert g == w, f"line {k}: C says {g!r}, Python {w!r}"


def test_cobs_with_a_kept_out_byte_matches_the_cobs_package() -> None:
    rng = random.Random(5)
    for _ in range(2000):
        data = bytes(rng.choice([0, 0xF0, rng.randrange(256)]) for _ in range(rng.randrange(70)))
        for avoid in (0x00, LNP_INTEGRITY):
            enc = cobs_encode(data, avoid)
            assert avoid not in enc and len(enc) == len(data) + 1
            assert bytes(b ^ avoid for b in enc) == cobs.encode(data)
            assert cobs_decode(enc, avoid) == data
