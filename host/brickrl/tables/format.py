"""The table format's constants: its number format, its version and its
checksum, which the table file, the log and the gate all speak (one module
below the three, so none imports another for them)."""

from __future__ import annotations

import binascii

FORMAT = "int8 q7.0 (1 LSB = 1 reward unit), row-major states x actions"
VERSION = 1


def crc16(data: bytes) -> int:
    """CRC-16/CCITT-FALSE, as the brick's table dumps carry it."""
    return binascii.crc_hqx(data, 0xFFFF)
