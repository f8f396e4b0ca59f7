"""`make bench` (authentication part): what signing costs (issue 16).

- Bytes: every frame of a paired brick and its host carries the 8-byte
  AuthTrailer; per command and answer on IR (LNP framing), unsigned and
  signed, from the encoder.
- A 216-byte table dump over IR at 2400 baud: the frames of one dump
  worked out from the protocol's rules for both (unsigned: 61-byte chunks,
  64-byte frames, the last padded, no trailers; signed: the request and its Ack signed, the dump signed
  whole, its 61-byte chunk frames not one by one), and the signed one measured on the real C brick over the
  LNP loopback (bench.protocol_bench), which must agree.
- The MAC on the RCX build: code size of core/mac.o and app/auth.o
  (h8300-hms-gcc 3.4.6 -Os) and the time a tag takes, from core/MAC.md's
  static instruction count (about 3.3 ms for the first 16-byte block and
  2.9 ms for each further one at 16 MHz, program in external RAM, +-25%).

    python -m bench.auth_bench
"""

from __future__ import annotations

import platform
import subprocess
import time
from datetime import date
from pathlib import Path

from brickrl.paths import RCX_BUILD
from brickrl.protocol import auth, defs
from brickrl.protocol.framing import lnp_encode

from . import flood_bench
from .protocol_bench import rows as measured_rows

OUT = Path(__file__).parent / "results" / "auth.md"
IR_BYTES_PER_S = 2400 / 11
FIRST_BLOCK_MS, NEXT_BLOCK_MS = 3.3, 2.9  # core/MAC.md, the RCX estimate
HEAD = defs.db().get_message_by_name("UpChunk").length


def lnp(name_or_id: str | int, n: int) -> int:
    fid = defs.frame_id(name_or_id) if isinstance(name_or_id, str) else name_or_id
    return len(lnp_encode(fid, bytes(n)))


def length(name: str) -> int:
    return defs.db().get_message_by_name(name).length


def dump_bytes(signed: bool) -> tuple[int, int]:
    """(frames, LNP wire bytes) of one chunked dump of a 24 x 9 table on
    64-byte frames: XferBegin, its Ack, the DownChunks."""
    t = auth.TRAILER if signed else 0
    blob = defs.HEADER_LEN + 216 + 2 + t  # the dump signed whole
    chunk = 64 - HEAD  # its chunk frames are not signed one by one
    wire = lnp("XferBegin", length("XferBegin") + t) + lnp("Ack", length("Ack") + t)
    frames = 2
    left = blob
    while left:
        n = min(chunk, left)
        wire += lnp("DownChunk", HEAD + chunk)  # the last one padded to the same CAN FD length
        frames += 1
        left -= n
    return frames, wire


def tag_ms(body: int) -> float:
    """The RCX's time for one tag over a frame of `body` bytes: the tag
    covers direction and id (3), the body, counter and bind (8)."""
    blocks = -(-(3 + body + 8) // 16)
    return FIRST_BLOCK_MS + NEXT_BLOCK_MS * (blocks - 1)


def rcx_size(obj: Path) -> str:
    if not obj.exists():
        return "not built"
    out = subprocess.run(["h8300-hms-size", str(obj)], capture_output=True, text=True, check=True).stdout
    text, data, bss = (int(x) for x in out.splitlines()[1].split()[:3])
    return f"{text} text, {data} data, {bss} bss"


def main() -> None:
    t0 = time.monotonic()
    lines = [
        "# Authentication benchmark",
        "",
        f"Made by `make bench` on {date.today()}, {platform.machine()}, Python {platform.python_version()}",
        "",
        "### Bytes on IR (LNP framing, a frame is its data bytes + 8)",
        "",
        "| exchange | unsigned | signed | air time at 2400 8O1, unsigned -> signed |",
        "|---|---|---|---|",
    ]
    for cmd in ("Ping", "Control", "SetParams", "SetSeed", "SetNode", "XferBegin"):
        answer = "Pong" if cmd == "Ping" else "Ack"
        plain = lnp(cmd, length(cmd)) + lnp(answer, length(answer))
        signed = lnp(cmd, length(cmd) + auth.TRAILER) + lnp(answer, length(answer) + auth.TRAILER)
        lines.append(
            f"| {cmd} and its {answer} | {plain} | {signed} | "
            f"{plain / IR_BYTES_PER_S * 1000:.0f} -> {signed / IR_BYTES_PER_S * 1000:.0f} ms |"
        )
    lines += ["", "### One 216-byte table dump over IR, 64-byte frames", ""]
    lines += ["| | frames | wire bytes | time at 2400 8O1 |", "|---|---|---|---|"]
    for signed in (False, True):
        frames, wire = dump_bytes(signed)
        label = "signed (worked out)" if signed else "unsigned (worked out)"
        lines.append(f"| {label} | {frames} | {wire} | {wire / IR_BYTES_PER_S:.2f} s |")
    ir = next(r for r in measured_rows() if r[0].startswith("RCX IR, LNP, 64"))
    lines.append(f"| signed, measured on the C brick (LNP loopback) | {ir[1]} | {ir[3]} | {ir[4]} |")
    _, want = dump_bytes(True)
    if int(ir[3]) != want:
        raise SystemExit(f"the measured dump ({ir[3]} B) is not the worked-out one ({want} B)")
    lines += [
        "",
        "### The MAC on the RCX (h8300-hms-gcc 3.4.6 -Os)",
        "",
        f"- core/mac.o (Chaskey-12): {rcx_size(RCX_BUILD / 'core' / 'mac.o')}",
        f"- app/auth.o (trailer, tag, check): {rcx_size(RCX_BUILD / 'app' / 'auth.o')}",
        "- the rest (counters, floors, pairing, refusals) is in app/brick_link.o and app/store.o",
        "",
        "| frame | bytes the tag covers | tag time (estimate) |",
        "|---|---|---|",
    ]
    for label, body in [
        ("Control", length("Control")),
        ("SetParams", length("SetParams")),
        ("Telemetry", length("Telemetry")),
        ("a 53-byte chunk", HEAD + 53),
        ("a whole 24 x 9 transfer", defs.HEADER_LEN + 216 + 2),
        ("a whole 72 x 9 transfer", defs.HEADER_LEN + 648 + 2),
    ]:
        lines.append(f"| {label} | {3 + body + 8} | {tag_ms(body):.1f} ms |")
    lines += [
        "",
        "- A frame's tag takes about as long as one to three bytes on the air (4.6 ms each).",
        "- unsigned: the same frames without their trailers. A dump's chunk frames are not signed one by one"
        " (the dump is, whole, bound to its request); an upload's are, so its chunks are 53 bytes, not 61.",
        f"- Made in {time.monotonic() - t0:.0f} s.",
        *flood_bench.sections(),
    ]
    OUT.write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
