"""Chaskey-12, the MAC the brick and the host share (firmware/core/mac.c,
firmware/core/MAC.md): 128-bit key, 128-bit tag that callers truncate.

Pure Python: the one PyPI package found (`chaskey`, 0.0.4) implements
Chaskey-LTS (16 rounds), not these parameters. The published vectors of
both the 8-round original and Chaskey-12 hold this code
(tests/test_mac.py); `rounds` exists for the first of them only.
"""

from __future__ import annotations

import hmac
import struct

KEY_BYTES = 16
TAG_BYTES = 16
ROUNDS = 12
_M32 = 0xFFFFFFFF


def _rotl(x: int, n: int) -> int:
    return ((x << n) | (x >> (32 - n))) & _M32


def _permute(v: list[int], rounds: int) -> None:
    v0, v1, v2, v3 = v
    for _ in range(rounds):
        v0 = (v0 + v1) & _M32
        v1 = _rotl(v1, 5) ^ v0
        v0 = _rotl(v0, 16)
        v2 = (v2 + v3) & _M32
        v3 = _rotl(v3, 8) ^ v2
        v0 = (v0 + v3) & _M32
        v3 = _rotl(v3, 13) ^ v0
        v2 = (v2 + v1) & _M32
        v1 = _rotl(v1, 7) ^ v2
        v2 = _rotl(v2, 16)
    v[:] = [v0, v1, v2, v3]


def _times_two(k: tuple[int, ...]) -> tuple[int, int, int, int]:
    # doubling in GF(2^128), k[0] the least significant word
    return (
        ((k[0] << 1) & _M32) ^ (0x87 if k[3] >> 31 else 0),
        ((k[1] << 1) & _M32) | (k[0] >> 31),
        ((k[2] << 1) & _M32) | (k[1] >> 31),
        ((k[3] << 1) & _M32) | (k[2] >> 31),
    )


class MacKey:
    """A key with its subkeys worked out once, as the brick's mac_key_setup does."""

    def __init__(self, key: bytes, rounds: int = ROUNDS) -> None:
        if len(key) != KEY_BYTES:
            raise ValueError(f"a Chaskey key is {KEY_BYTES} bytes, not {len(key)}")
        self.rounds = rounds
        self._k = struct.unpack("<4I", key)
        self._k1 = _times_two(self._k)
        self._k2 = _times_two(self._k1)

    def tag(self, msg: bytes) -> bytes:
        """The whole 16-byte tag of msg; callers keep as many leading bytes as the protocol sends."""
        v = list(self._k)
        full = (len(msg) - 1) // 16 if msg else 0
        for i in range(full):
            for j, w in enumerate(struct.unpack_from("<4I", msg, 16 * i)):
                v[j] ^= w
            _permute(v, self.rounds)
        last = msg[16 * full :]
        if len(last) == 16:
            sub = self._k1
        else:
            # a short or empty last block: a 1 bit after the message, then zeros
            last = last + b"\x01" + bytes(15 - len(last))
            sub = self._k2
        for j, w in enumerate(struct.unpack("<4I", last)):
            v[j] ^= w ^ sub[j]
        _permute(v, self.rounds)
        return struct.pack("<4I", *(v[j] ^ sub[j] for j in range(4)))

    def verify(self, msg: bytes, tag: bytes) -> bool:
        """True when tag is the first len(tag) bytes of msg's tag (at least 1), compared in constant time."""
        if not 0 < len(tag) <= TAG_BYTES:
            return False
        return hmac.compare_digest(self.tag(msg)[: len(tag)], tag)
