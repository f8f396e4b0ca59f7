"""Pairing over the air (protocol/README.md, "Pairing"; issue 23, point 7):
the C brick takes a key only with a hand on it and the code it shows typed
at the host, and the key never crosses the air. Attacked as an outsider
would: listening on the stream link and on LNP (the IR tower's framing and
timing), replaying a recorded pairing, guessing the code, and from the CLI
as a user pairs an emulator."""

from __future__ import annotations

import os
import select
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import can
import pytest

from brickrl.protocol import auth, defs, pairing
from brickrl.protocol.cbrick import CBrick, Faults
from brickrl.protocol.client import BrickClient, ProtocolError
from brickrl.protocol.loopback import open_link

PAIR_TRIES = defs.attr("PairTries")


def _reader(brick: CBrick, wrong: int = 0) -> tuple[list[int], Callable[[], int]]:
    """What the user types: the code on the brick's display (plus wrong)."""
    typed: list[int] = []

    def ask() -> int:
        code = brick.pair_code()
        assert code is not None, "the brick shows no code"
        typed.append((code + wrong) % pairing.CODES)
        return typed[-1]

    return typed, ask


@pytest.mark.parametrize("kind", ["pty-fd", "lnp-fd"], ids=["stream", "lnp"])
def test_a_pairing_puts_no_key_on_the_air(kind: str) -> None:
    """Every byte both ways recorded: neither the key nor the code (as it
    goes into the masks, or as digits) travels; the brick obeys the new key."""
    wire = bytearray()

    def tap(data: bytes) -> bytes:
        wire.extend(data)
        return data

    with open_link(kind, key=None, faults=tap, timeout=0.5, retries=3) as link:
        brick, host = link.brick, link.client
        brick.hand_on()
        typed, ask = _reader(brick)
        key = host.pair(ask)
        brick.hand_on(False)
        assert brick.paired() and len(key) == auth.KEY_BYTES
        host.set_params(0, 0, 42, 100, 20)
        assert brick.params()[2] == 42
        code = typed[0].to_bytes(4, "little")
        for secret, what in ((key, "the key"), (code, "the code, as it goes into the masks")):
            assert secret not in bytes(wire), f"{what} went over the air"
        assert f"{typed[0]:06d}".encode() not in bytes(wire)


@pytest.mark.parametrize("kind", ["pty-fd", "lnp-fd"], ids=["stream", "lnp"])
def test_a_pairing_completes_over_a_link_that_damages_bytes(kind: str) -> None:
    """2% of the bytes both ways dropped, flipped or doubled: lost replies
    are asked again (the same key bytes get the same answer, a repeated
    confirm its Ack again), and host and brick end with one key."""
    for seed in (1, 2, 3):
        with open_link(kind, key=None, faults=Faults(0.02, seed), timeout=0.5, retries=16) as link:
            brick, host = link.brick, link.client
            brick.hand_on()
            _, ask = _reader(brick)
            host.pair(ask)
            assert brick.paired()
            host.set_params(0, 0, 45, 100, 20)  # signed with the key the host kept
            assert brick.params()[2] == 45


def _room() -> Iterator[tuple[CBrick, BrickClient, str]]:
    """An unpaired brick and its owner on a virtual CAN FD bus (its channel
    for a stranger's bus)."""
    with open_link("vcan-fd", key=None, timeout=0.3, retries=1) as link:
        yield link.brick, link.client, str(link.bus.channel)


def _stranger(channel: str) -> BrickClient:
    bus = can.Bus(interface="virtual", channel=channel, protocol=can.CanProtocol.CAN_FD)
    return BrickClient(bus, node=1, fd=True, timeout=0.3, retries=1)


def test_a_mistyped_code_pairs_nothing_and_the_brick_shows_a_new_one() -> None:
    for brick, host, _ in _room():
        brick.hand_on()
        typed, ask = _reader(brick, wrong=1)
        for n in range(PAIR_TRIES):
            shown = brick.pair_code()
            why = "did not take the key" if n < PAIR_TRIES - 1 else "pair_closed"
            with pytest.raises(ProtocolError, match=why):
                host.pair(ask)
            assert not brick.paired()
            if n < PAIR_TRIES - 1:
                assert brick.pair_code() not in (None, typed[-1] - 1, shown)  # a new code
        assert brick.pair_code() is None  # closed: the display cleared
        _, right = _reader(brick)
        with pytest.raises(ProtocolError, match="pair_closed"):
            host.pair(right)
        brick.hand_on()  # the hand on again: pairing opens anew
        assert len(host.pair(right)) == auth.KEY_BYTES
        assert brick.paired()


def test_a_recorded_pairing_replayed_pairs_nobody() -> None:
    """An outsider records the owner's whole pairing (every frame from the
    host) and plays it to the brick again with a hand on it: the brick drew
    a new code and secret, so the recorded confirm fails; the brick keeps
    the owner's key."""
    for brick, host, _ in _room():
        heard: list[tuple[int, bytes]] = []
        send = host.bus.send

        def record(msg, timeout=None, heard=heard, send=send):  # type: ignore[no-untyped-def]
            heard.append((msg.arbitration_id, bytes(msg.data)))
            return send(msg, timeout)

        host.bus.send = record  # type: ignore[method-assign]
        brick.hand_on()
        _, ask = _reader(brick)
        host.pair(ask)
        pair_frames = [(i, d) for i, d in heard if i == defs.frame_id("Pair")]
        assert len(pair_frames) >= 3
        brick.tx_frames()
        for i, d in pair_frames:
            brick.rx_frame(i, d)
        assert brick.paired()
        host.set_params(0, 0, 43, 100, 20)  # still the owner's key
        assert brick.params()[2] == 43


def test_an_outsider_who_never_saw_the_code_gets_no_key() -> None:
    """A stranger on the bus while the owner's hand is on the brick runs the
    whole pairing with a guessed code: its confirm fails (one guess in a
    million per code), the brick draws a new code, and after PairTries
    guesses closes; the owner, who reads the display, pairs after that
    with the hand on again."""
    for brick, owner, channel in _room():
        brick.hand_on()
        stranger = _stranger(channel)
        _, guess = _reader(brick, wrong=500_000)  # a wrong guess, as all but one in a million are
        for _ in range(PAIR_TRIES):
            with pytest.raises(ProtocolError):
                stranger.pair(guess)
            assert not brick.paired()
        assert brick.pair_code() is None  # closed after PairTries bad confirms
        brick.hand_on()
        _, ask = _reader(brick)
        owner.pair(ask)
        assert brick.paired()
        with pytest.raises(ProtocolError):
            stranger.set_params(0, 0, 1, 1, 1)
        stranger.close()
        stranger.bus.shutdown()


def test_pairing_needs_frames_of_48_bytes() -> None:
    for brick, _, channel in _room():
        brick.hand_on()
        bus = can.Bus(interface="virtual", channel=channel, protocol=can.CanProtocol.CAN_FD)
        narrow = BrickClient(bus, node=1, fd=False, timeout=0.3, retries=0)
        with pytest.raises(ValueError, match="48-byte frames"):
            narrow.pair(lambda: 0)
        narrow.close()
        bus.shutdown()
        assert not brick.paired() and brick.pair_code() is None


def _lines(proc: subprocess.Popen[str], want: str, timeout: float = 20.0) -> str:
    """Read proc's stdout until a line holding want."""
    assert proc.stdout is not None
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        ready, _, _ = select.select([proc.stdout], [], [], 0.2)
        if ready:
            line = proc.stdout.readline()
            if want in line:
                return line
    raise AssertionError(f"no line with {want!r} within {timeout} s")


def test_brickrl_pair_takes_the_code_an_emulator_shows(tmp_path: Path) -> None:
    """As a user pairs: `brickrl emulate --pair-open` shows a code, the user
    types it at `brickrl pair`, which writes the key (0600); the brick then
    answers that key."""
    cli = [sys.executable, "-m", "brickrl"]
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    emu = subprocess.Popen(
        [*cli, "emulate", "--tcp", "0", "--pair-open", "--key-file", str(tmp_path / "emu.key")],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
    )
    try:
        channel = _lines(emu, "channel ").split()[1]
        key_file = tmp_path / "host.key"
        link = ["--interface", "brickrl-stream", "--channel", channel, "--fd", "--key-file", str(key_file)]
        pair = subprocess.Popen(
            [*cli, "pair", *link],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        code = _lines(emu, "pairing code").split("pairing code ")[1].split()[0]
        out, err = pair.communicate(code + "\n", timeout=30)
        assert pair.returncode == 0, err
        assert "paired" in out and key_file.stat().st_mode & 0o777 == 0o600
        assert "the code node 1 shows" in err
        key = auth.read_key(key_file)
        bus = can.Bus(interface="brickrl-stream", channel=channel, fd=True)
        try:
            with BrickClient(bus, node=1, fd=True, key=key, timeout=0.5) as host:
                assert host.ping()["paired"] == 1
                host.set_params(0, 0, 44, 100, 20)  # obeyed: signed with the key pair wrote
        finally:
            bus.shutdown()
    finally:
        emu.send_signal(signal.SIGINT)
        emu.wait(10)
