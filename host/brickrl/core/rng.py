"""The core's PRNG, xorshift32 (13, 17, 5), bit for bit."""

from __future__ import annotations

from brickrl.core.fixedpoint import RNG_ZERO_SEED

MASK32 = 0xFFFFFFFF


def seed_state(seed: int) -> int:
    return (seed & MASK32) or RNG_ZERO_SEED


def next_state(x: int) -> int:
    x ^= (x << 13) & MASK32
    x ^= x >> 17
    x ^= (x << 5) & MASK32
    return x
