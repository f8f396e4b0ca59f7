"""Pairing over the air: the host's half (firmware/app/link_pair.c is the
brick's; protocol/README.md, "Pairing").

The brick shows a 6-digit code; the user types it here. Both sides run an
X25519 exchange whose public keys travel masked with that code, and derive
the 16-byte pairing key from the shared secret: the key never crosses the
air, and only who read the brick's display can take part. The masks and
the key are SHA-256 over a label, so the brick (in C) and this module
derive the same bytes (protocol/vectors.json, "pairing").
"""

from __future__ import annotations

import hashlib
import secrets

from cryptography.hazmat.primitives.asymmetric.x25519 import X25519PrivateKey, X25519PublicKey
from cryptography.hazmat.primitives.serialization import Encoding, PublicFormat

from . import defs
from .framing import fd_length
from .mac import KEY_BYTES

KEY_LEN = 32  # an X25519 public key
CODES = defs.attr("PairCodes")
DIGITS = len(str(CODES - 1))
HOST, BRICK = 0, 1  # the mask's direction byte
# Pair key and PairReply key: the message, the masked key, padding to a CAN FD length
KEY_FRAME = fd_length(defs.db().get_message_by_name("Pair").length + KEY_LEN)


def mask(public: bytes, direction: int, code: int) -> bytes:
    """public XOR SHA-256("brickrl pair mask", direction, code): the same
    call masks and unmasks."""
    m = hashlib.sha256(b"brickrl pair mask" + bytes([direction]) + code.to_bytes(4, "little")).digest()
    return bytes(a ^ b for a, b in zip(public, m, strict=True))


def derive_key(shared: bytes, host_public: bytes, brick_public: bytes, code: int) -> bytes:
    """The pairing key: the first 16 bytes of SHA-256 over a label, the
    shared secret, both public keys (top bits clear) and the code."""
    h = hashlib.sha256(b"brickrl pair key" + shared + host_public + brick_public + code.to_bytes(4, "little"))
    return h.digest()[:KEY_BYTES]


def parse_code(text: str) -> int:
    """The code as the user typed it: its DIGITS digits, spaces and dashes allowed."""
    digits = text.replace(" ", "").replace("-", "").strip()
    if len(digits) != DIGITS or not digits.isdigit():
        raise ValueError(f"pair code {text.strip()!r}: the brick shows {DIGITS} digits")
    return int(digits)


class HostPairing:
    """One attempt: a new X25519 secret for one code."""

    def __init__(self, code: int, secret: bytes | None = None, top_bit: int | None = None) -> None:
        """secret and top_bit: fixed for the shared vectors; random otherwise."""
        if not 0 <= code < CODES:
            raise ValueError(f"pair code {code}: 0 to {CODES - 1}")
        self.code = code
        self._key = X25519PrivateKey.from_private_bytes(secret) if secret else X25519PrivateKey.generate()
        self.public = self._key.public_key().public_bytes(Encoding.Raw, PublicFormat.Raw)
        top = secrets.randbits(1) if top_bit is None else top_bit
        # a random top bit (X25519 ignores it): a wrong code's unmasking tells nothing by it
        self.sent = mask(self.public[:31] + bytes([self.public[31] | (top << 7)]), HOST, code)

    def key_from(self, brick_masked: bytes) -> bytes:
        """The pairing key from the brick's masked public key; ValueError
        for a key whose shared secret is 0 (RFC 7748)."""
        if len(brick_masked) != KEY_LEN:
            raise ValueError(f"the brick's key is {len(brick_masked)} bytes, not {KEY_LEN}")
        raw = mask(brick_masked, BRICK, self.code)
        brick_public = raw[:31] + bytes([raw[31] & 0x7F])
        shared = self._key.exchange(X25519PublicKey.from_public_bytes(brick_public))
        return derive_key(shared, self.public, brick_public, self.code)
