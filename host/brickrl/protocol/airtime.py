"""Air time on a byte link: every timeout, pause and backoff of the host's
link discipline is sized from the bytes on the wire at the link's rate.

IR (the RCX tower) is one half-duplex channel at 2400 baud, 8O1: 11 bits,
4.6 ms a byte. A 64-byte frame in an LNP packet is 71 bytes, 0.33 s.
"""

from __future__ import annotations

import random
from dataclasses import dataclass

from .framing import lnp_encode, stream_encode

# framing bytes around a frame's data, as the encoders write them
LNP_OVERHEAD = len(lnp_encode(0, b""))  # F0, len, id_hi, id_lo, crc_hi, crc_lo, chk
STREAM_OVERHEAD = len(stream_encode(0, b""))  # A5, len, id_hi, id_lo, crc_hi, crc_lo


@dataclass(frozen=True)
class LinkTiming:
    baud: int
    bits_per_byte: int = 10  # 8N1; the IR tower's 8O1 is 11
    lnp: bool = False
    half_duplex: bool = False

    @property
    def byte_time(self) -> float:
        return self.bits_per_byte / self.baud

    def frame_bytes(self, payload: int) -> int:
        return payload + (LNP_OVERHEAD if self.lnp else STREAM_OVERHEAD)

    def air(self, payload: int, frames: int = 1) -> float:
        """Seconds on the wire for `frames` frames of `payload` bytes each."""
        return frames * self.frame_bytes(payload) * self.byte_time

    @property
    def quiet(self) -> float:
        """Line silence that means nobody is sending: 12 byte times (55 ms
        at 2400 8O1), more than any gap inside one sender's packet."""
        return max(12 * self.byte_time, 0.002)

    @property
    def longest_frame(self) -> float:
        """A 64-byte frame: how long the other end may hold the line."""
        return self.air(64)

    def transfer(self, size: int, frame: int = 64) -> float:
        """An ISO-TP transfer of `size` bytes in `frame`-byte frames, with
        its flow control frame."""
        per = frame - 2
        frames = 1 + max(0, -(-(size - (frame - 4)) // per))
        return self.air(frame, frames) + self.air(3)


def backoff(rng: random.Random, attempt: int, base: float) -> float:
    """A pause before retry `attempt` (1, 2, ...): uniform in [0.5, 1.5) x
    base x attempt, so two senders that collided once do not retry in step."""
    return base * attempt * (0.5 + rng.random())
