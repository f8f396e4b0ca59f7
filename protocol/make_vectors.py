"""Writes protocol/vectors.json: every message with sample signal values and
its exact bytes on each transport. Both the C tests (through
firmware/tools/protovec) and the Python tests read the file; rerun this
after changing brickrl.dbc, and the tests tell whether both sides follow."""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "host"))

from brickrl.protocol import auth, defs, pairing
from brickrl.protocol.client import pack_table
from brickrl.protocol.framing import (
    LNP_INTEGRITY,
    cobs_encode,
    crc16,
    fd_length,
    lnp_checksum,
    lnp_encode,
    lnp_payload,
    stream_encode,
)
from brickrl.protocol.mac import MacKey


def samples(msg):  # type: ignore[no-untyped-def]
    lo = {s.name: int(s.minimum if s.minimum is not None else 0) for s in msg.signals}
    hi = {s.name: int(s.maximum if s.maximum is not None else 0) for s in msg.signals}
    mid = {s.name: (i * 37 + 11) % (int(s.maximum or 1) + 1) for i, s in enumerate(msg.signals)}
    for s in msg.signals:
        if s.is_signed:
            mid[s.name] = -(mid[s.name] % 100) - 1
        if s.name == "node":
            mid[s.name] = 5
    return [lo, hi, mid]


def _enc(plain: bytes) -> bytes:
    """A payload's encoding, whatever it holds (LNP's start byte kept out)."""
    return cobs_encode(plain, LNP_INTEGRITY)


def _wrap(payload: bytes) -> bytes:
    """An LNP integrity packet around any payload, good or bad."""
    head = bytes([0xF0, len(payload)]) + payload
    return head + bytes([lnp_checksum(head)])


def lnp_cases() -> dict:
    """What the host hears through the IR tower (its own echo first), what
    the brick's side hears, and which frames each must take from it."""
    db, fid = defs.db(), defs.frame_id
    ping_data = db.encode_message("Ping", {"node": 1, "seq": 7, "host_version": 1})
    ping = lnp_encode(fid("Ping"), ping_data)
    pong_data = db.encode_message(
        "Pong",
        {
            "node": 1,
            "seq": 7,
            "protocol_version": defs.PROTOCOL_VERSION,
            "firmware_version": 1,
            "n_states": 24,
            "n_actions": 9,
            "running": 0,
            "mode": 0,
            "paired": 1,
            "task": 0,
            "host_version_seen": 1,
            "counter": 1234,
        },
    )
    ack_data = db.encode_message(
        "Ack", {"node": 1, "seq": 7, "cmd": fid("Control") & 0xFF, "status": 0, "detail": 0}
    )
    pong, ack = lnp_encode(fid("Pong"), pong_data), lnp_encode(fid("Ack"), ack_data)
    bad_sum = pong[:-1] + bytes([pong[-1] ^ 0x01])
    pong_id = fid("Pong").to_bytes(2, "big")
    plain = bytearray(pong_id + pong_data + crc16(pong_id + pong_data).to_bytes(2, "big"))
    plain[-1] ^= 0x01
    p = _enc(bytes(plain))
    bad_crc = _wrap(p)
    garbled_echo = ping[:1] + bytes([ping[1] ^ 0x40]) + ping[2:]
    good = [[fid("Ack"), ack_data.hex()]]
    streams = [
        ("a clean echo, then the reply", ping, pong, [[fid("Pong"), pong_data.hex()]]),
        (
            "an echo garbled in its second byte, then the reply",
            garbled_echo,
            pong,
            [[fid("Pong"), pong_data.hex()]],
        ),
        ("a reply with a bad LNP checksum, then a good one", ping, bad_sum + ack, good),
        (
            "a reply whose LNP checksum holds but its CRC-16 does not, then a good one",
            ping,
            bad_crc + ack,
            good,
        ),
        # the whole one began inside the bytes the cut one claimed: dropped with
        # them (a frame is never read out of a failed one's bytes; the host asks again)
        ("a reply cut short, then a whole one", ping, pong[:-3] + ack, []),
        ("a reply cut short, the bytes it claimed, then a whole one", ping, pong[:-3] + b"U" * 3 + ack, good),
        ("noise, then a reply", ping, b"\x55\xaa\xf0" + ack, good),
        # the brick spoke first: its F0 is not taken for the echo's
        (
            "the reply before the echo",
            b"",
            pong + ping,
            [[fid("Pong"), pong_data.hex()], [fid("Ping"), ping_data.hex()]],
        ),
    ]
    long_ok = lnp_payload(0x6FF, bytes(range(64)))  # any 11-bit id: the codec knows no messages
    body = bytes([0x08, 0x00, 1, 2])
    payloads = [
        ("a Pong", lnp_payload(fid("Pong"), pong_data), [fid("Pong"), pong_data.hex()]),
        ("64 data bytes, the most", long_ok, [0x6FF, bytes(range(64)).hex()]),
        ("a CRC-16 off by one bit", p, None),
        ("an id over 11 bits", _enc(body + crc16(body).to_bytes(2, "big")), None),
        ("four bytes, under code, id and CRC", lnp_payload(fid("Pong"), b"")[:4], None),
        (
            "65 data bytes, one too many",
            _enc(pong_id + bytes(65) + crc16(pong_id + bytes(65)).to_bytes(2, "big")),
            None,
        ),
        (
            "the plain payload, not encoded",
            pong_id + pong_data + crc16(pong_id + pong_data).to_bytes(2, "big"),
            None,
        ),
        ("an F0 inside the encoding", bytes([long_ok[0]]) + b"\xf0" + long_ok[2:], None),
        ("a code that runs past the end", bytes([0x30 ^ 0xF0]) + long_ok[1:20], None),
    ]
    return {
        "streams": [
            {"what": w, "sent": ping.hex(), "echo": echo.hex(), "from_brick": brick.hex(), "frames": frames}
            for w, echo, brick, frames in streams
        ],
        "payloads": [{"what": w, "payload": pl.hex(), "frame": fr} for w, pl, fr in payloads],
    }


def signed_cases() -> list[dict]:
    """Signed frames (AuthTrailer): a host's commands, the brick's answers
    bound to them, an unasked frame and a signed upload, under one key."""
    db, fid = defs.db(), defs.frame_id
    key = bytes(range(0x10, 0x20))
    mac = MacKey(key)
    out = []

    def case(
        what: str, direction: int, name: str, body: bytes, counter: int, bind: bytes = auth.UNBOUND
    ) -> bytes:
        frame = auth.seal(mac, direction, fid(name), body, counter, bind)
        out.append(
            {
                "what": what,
                "key": key.hex(),
                "direction": direction,
                "id": fid(name),
                "body": body.hex(),
                "counter": counter,
                "bind": bind.hex(),
                "frame": frame.hex(),
            }
        )
        return frame[-auth.TAG :]

    params = db.encode_message(
        "SetParams",
        {"node": 1, "seq": 3, "algo": 0, "rounding": 0, "alpha": 32, "gamma": 115, "epsilon": 25, "task": 0},
    )
    asked = case("SetParams from the host", auth.TO_BRICK, "SetParams", params, 1000)
    ack = db.encode_message(
        "Ack", {"node": 1, "seq": 3, "cmd": fid("SetParams") & 0xFF, "status": 0, "detail": 0}
    )
    case("its Ack, bound to its tag", auth.TO_HOST, "Ack", ack, 77, asked)
    ping = db.encode_message("Ping", {"node": 1, "seq": 4, "host_version": defs.PROTOCOL_VERSION})
    case("a Ping, its counter a nonce", auth.TO_BRICK, "Ping", ping, 0xDEADBEEF)
    tele = db.encode_message(
        "Telemetry", {"node": 1, "step": 41, "state": 7, "action": 3, "reward": -1, "explored": 1}
    )
    case("an unasked Telemetry", auth.TO_HOST, "Telemetry", tele, 78)
    case("a table upload, signed whole", auth.TO_BRICK, "TableHeader", pack_table(bytes(216), 24, 9, 6), 1001)
    return out


def pairing_case() -> dict:
    """One pairing over the air, every random byte fixed: the brick's
    entropy (code, secret, the top bit of its masked key) and the host's
    secret and top bit; the frames both ways and the key both derive."""
    from cryptography.hazmat.primitives.asymmetric.x25519 import X25519PrivateKey
    from cryptography.hazmat.primitives.serialization import Encoding, PublicFormat

    db, fid = defs.db(), defs.frame_id
    raw_code = 0x12345678  # under 4294000000: taken, not redrawn
    brick_secret = bytes(range(0x40, 0x60))
    entropy = raw_code.to_bytes(4, "little") + brick_secret + b"\x80"  # the last: a top bit of 1
    code = raw_code % pairing.CODES
    host = pairing.HostPairing(code, secret=bytes(range(0x80, 0xA0)), top_bit=0)
    brick_key = X25519PrivateKey.from_private_bytes(brick_secret)
    brick_public = brick_key.public_key().public_bytes(Encoding.Raw, PublicFormat.Raw)
    said = pairing.mask(brick_public[:31] + bytes([brick_public[31] | 0x80]), pairing.BRICK, code)
    key = host.key_from(said)

    def msg(name: str, seq: int, op: int, extra: bytes = b"") -> bytes:
        body = db.encode_message(name, {"node": 1, "seq": seq, "op": op}) + extra
        return body + bytes(fd_length(len(body)) - len(body))

    confirm = auth.seal(MacKey(key), auth.TO_BRICK, fid("Pair"), msg("Pair", 7, 2), 1)
    return {
        "what": "a pairing over the air (protocol/README.md, Pairing)",
        "brick_entropy": entropy.hex(),
        "code": code,
        "host_public": host.public.hex(),
        "brick_public": brick_public.hex(),
        "frames": [
            {"what": "Pair code", "id": fid("Pair"), "frame": msg("Pair", 5, 0).hex()},
            {"what": "PairReply code", "id": fid("PairReply"), "frame": msg("PairReply", 5, 0).hex()},
            {"what": "Pair key", "id": fid("Pair"), "frame": msg("Pair", 6, 1, host.sent).hex()},
            {"what": "PairReply key", "id": fid("PairReply"), "frame": msg("PairReply", 6, 1, said).hex()},
            {"what": "Pair confirm, signed with the key", "id": fid("Pair"), "frame": confirm.hex()},
        ],
        "key": key.hex(),
    }


def main() -> None:
    out = {
        "protocol_version": defs.PROTOCOL_VERSION,
        "messages": [],
        "lnp": lnp_cases(),
        "signed": signed_cases(),
        "pairing": pairing_case(),
    }
    for msg in defs.db().messages:
        for sig in samples(msg):
            data = msg.encode(sig)
            out["messages"].append(
                {
                    "name": msg.name,
                    "id": msg.frame_id,
                    "signals": sig,
                    "data": data.hex(),
                    "stream": stream_encode(msg.frame_id, data).hex(),
                    "lnp": lnp_encode(msg.frame_id, data).hex(),
                }
            )
    path = Path(__file__).with_name("vectors.json")
    path.write_text(json.dumps(out, indent=1) + "\n")
    print(f"{len(out['messages'])} vectors written to {path}")


if __name__ == "__main__":
    main()
