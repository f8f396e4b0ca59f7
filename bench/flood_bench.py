"""What bad frames cost a paired brick's owner, and how fast tags can be
guessed (issue 23; protocol/README.md, "Refusals are silent", "Guessing").

Flood: the emulated brick behind the IR medium (tests/ir_medium.py: 2400
baud, air time, echoes, collisions), the owner's host on the tower's pty
through brickrl-lnp sending Control commands, and an outsider on the same
pty sending bad frames at a seeded, jittered rate, as a second tower would.
Guessing: an outsider over TCP to a stopped emulated brick, wrong-key
frames as fast as the socket takes them; the brick's own count of tags
it checked (brick_emu's stats) against the frames sent.

    python -m bench.auth_bench    (bench/results/auth.md carries these sections)
    python -m bench.flood_bench   (these sections alone, printed)
"""

from __future__ import annotations

import platform
import random
import socket
import statistics
import threading
import time
from datetime import date

import can

from bench.link_bench import ir_rig
from brickrl.brick.emulator import Emulator
from brickrl.protocol import auth, defs
from brickrl.protocol.errors import ProtocolError
from brickrl.protocol.framing import fd_length, lnp_encode, stream_encode
from brickrl_sim.lightroom import load_room

OUTSIDER = auth.MacKey(bytes(range(0x70, 0x80)))
SECONDS = 15.0


def bad_frame(kind: str, n: int) -> tuple[int, bytes]:
    """An outsider's frame: an unsigned Ping (the shortest a brick reads) or a
    SetParams signed with a key of its own (as long as the owner's)."""
    db = defs.db()
    if kind == "unsigned Ping":
        return defs.frame_id("Ping"), db.encode_message(
            "Ping", {"node": 1, "seq": n & 0xFF, "host_version": defs.PROTOCOL_VERSION}
        )
    fid = defs.frame_id("SetParams")
    rates = {"algo": 0, "rounding": 0, "alpha": 1, "gamma": 1, "epsilon": 1, "task": 0}
    body = db.encode_message("SetParams", {"node": 1, "seq": n & 0xFF, **rates})
    body += bytes(fd_length(len(body) + auth.TRAILER) - auth.TRAILER - len(body))
    return fid, auth.seal(OUTSIDER, auth.TO_BRICK, fid, body, 10**6 + n)


def flood(rate: float, kind: str, seed: int = 1) -> dict[str, float]:
    """The owner's Control commands for SECONDS while bad frames come at
    `rate` a second: how many were answered, and how fast."""
    with ir_rig(seed=seed) as rig:
        brick = rig.brick
        assert brick is not None
        brick.ping()
        stop = threading.Event()
        sent = [0]
        tower = rig.ir.add_tower()

        def outsider() -> None:
            # a second tower whose host listens before it talks, as every
            # brickrl host does: a jammer that does not is DoS no protocol stops
            rng = random.Random(seed)
            bus = can.Bus(interface="brickrl-lnp", channel=tower, lbt_seed=seed + 1)
            ears = can.Notifier(bus, [], timeout=0.01)  # it hears the air, so it can wait for quiet
            try:
                while not stop.wait(rng.uniform(0.5, 1.5) / rate):
                    fid, data = bad_frame(kind, sent[0])
                    bus.send(can.Message(arbitration_id=fid, data=data, is_extended_id=False, is_fd=True))
                    sent[0] += 1
            finally:
                ears.stop()
                bus.shutdown()

        attacker = threading.Thread(target=outsider, daemon=True)
        if rate:
            attacker.start()
        took: list[float] = []
        end = time.monotonic() + SECONDS
        ops = ("learn", "greedy")
        while time.monotonic() < end:
            t0 = time.monotonic()
            try:
                brick.control(ops[len(took) % 2])
                took.append(time.monotonic() - t0)
            except ProtocolError:
                took.append(float("inf"))
            time.sleep(0.1)
        stop.set()
        if rate:
            attacker.join(5)
    answered = [t for t in took if t != float("inf")]
    return {
        "commands": len(took),
        "answered": len(answered),
        "within_1s": sum(t <= 1.0 for t in took),
        "median": statistics.median(took) if took else float("nan"),
        "bad_sent": sent[0],
    }


def guessing(seconds: float = 5.0) -> dict[str, float]:
    """Wrong-key frames over TCP as fast as they go, to a stopped brick (its
    clock the wall clock): frames sent, and tags the brick checked."""
    with Emulator(load_room("small"), 10, tcp=True) as emu:
        host, port = emu.link.removeprefix("socket://").split(":")
        s = socket.create_connection((host, int(port)))
        s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        n, t0 = 0, time.monotonic()
        frames = [stream_encode(*bad_frame("wrong-key SetParams", i)) for i in range(256)]
        while time.monotonic() - t0 < seconds:
            s.sendall(b"".join(frames[(n + i) & 0xFF] for i in range(64)))
            n += 64
        took = time.monotonic() - t0
        time.sleep(0.5)  # the brick reads what is still in its socket
        s.close()
        emu.close()
        stats = emu.stats()
    return {"sent": n, "seconds": took, "tags": stats["tags"], "brick_s": stats["clock_ms"] / 1000}


def sections() -> list[str]:
    """auth.md's flood and guessing sections, measured now."""
    t0 = time.monotonic()
    rows = []
    for kind, rate in [
        ("none", 0.0),
        ("unsigned Ping", 3.0),
        ("unsigned Ping", 10.0),
        ("wrong-key SetParams", 3.0),
        ("wrong-key SetParams", 10.0),
    ]:
        r = flood(rate, kind)
        rows.append((kind, rate, r))
        print(kind, rate, r, flush=True)
    g = guessing()
    print(g, flush=True)
    air = {k: len(lnp_encode(*bad_frame(k, 0))) * 11 / 2400 for k in ("unsigned Ping", "wrong-key SetParams")}
    lines = [
        "",
        f"### The owner's commands under a flood, on the IR medium (2400 baud; {date.today()}, "
        f"{platform.machine()}, protocol {defs.PROTOCOL_VERSION}: refusals silent, AuthHoldoffMs "
        f"{defs.AUTH_HOLDOFF_MS})",
        "",
        "The emulated brick behind tests/ir_medium.py; the owner sends Control (learn, greedy) for"
        f" {SECONDS:.0f} s, 0.1 s apart; an outsider on the same tower sends bad frames at the rate"
        " given (seeded jitter).",
        "",
        "| bad frames | asked a second | sent a second | their air | owner's commands | answered |"
        " within 1 s | median |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for kind, rate, r in rows:
        got = r["bad_sent"] / SECONDS
        share = got * air.get(kind, 0.0)
        lines.append(
            f"| {kind} | {rate:g} | {got:.1f} | {share:.0%} | {r['commands']} | {r['answered']} | "
            f"{r['within_1s'] / max(1, r['commands']):.0%} | {r['median']:.2f} s |"
        )
    per_s = g["sent"] / g["seconds"]
    checked = g["tags"] / g["seconds"]
    most = 1000 / defs.AUTH_HOLDOFF_MS
    shortest = len(lnp_encode(defs.frame_id("Control"), bytes(fd_length(4 + auth.TRAILER))))
    frame_s = shortest * 11 / 2400
    lines += [
        "",
        "Before protocol 4 (issue 23's measurement, the brick answering each refusal): at 3 wrong-key frames"
        " a second 4 commands in 15 s (median 4.4 s), at 10 a second none.",
        "",
        "### Guessing a tag",
        "",
        f"- Offered: {g['sent']:,} wrong-key frames in {g['seconds']:.1f} s over TCP"
        f" ({per_s:,.0f} a second).",
        f"- Checked by the brick: {g['tags']:,} tags ({checked:.1f} a second; at most 1000 /"
        f" AuthHoldoffMs = {most:.0f}); the rest refused unchecked in the hold-off.",
        f"- One chosen command takes 2^32 guesses on average: 2^32 / {most:.0f} a second"
        f" = {2**32 / most / 3.156e7:.1f} years on any link.",
        f"- On the RCX (no hold-off: its IR bounds it): the shortest signed frame is {shortest} bytes"
        f" on LNP, {frame_s * 1000:.0f} ms at 2400 baud 8O1: 2^32 guesses take"
        f" {2**32 * frame_s / 3.156e7:.0f} years.",
        f"- Flood and guessing measured in {time.monotonic() - t0:.0f} s.",
        "",
    ]
    return lines


if __name__ == "__main__":
    print("\n".join(sections()))
