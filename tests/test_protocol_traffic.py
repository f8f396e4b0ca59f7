"""Traffic logs in python-can's formats, decoded with the DBC; the IR
tower kept awake by the host."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from brickrl.protocol.loopback import open_link
from brickrl.protocol.traffic import decode_log


@pytest.mark.parametrize("suffix", [".log", ".asc", ".blf"])
def test_traffic_is_logged_and_decoded(tmp_path: Path, suffix: str) -> None:
    path = tmp_path / f"traffic{suffix}"
    with open_link("vcan", log=path) as link:
        link.client.ping()
        link.client.set_params(algo=1, rounding=1, alpha=9, gamma=128, epsilon=3)
        link.client.dump_table()
    rows = list(decode_log(path))
    names = [r.name for r in rows]
    assert {"Ping", "Pong", "SetParams", "Ack", "Control"} <= set(names)
    assert any(n.startswith("isotp-to-host-1") for n in names)
    assert any(n.startswith("isotp-to-brick-1") for n in names)  # the flow control frame
    sp = next(r for r in rows if r.name == "SetParams")
    assert sp.signals["algo"] == "sarsa" and sp.signals["alpha"] == 9
    assert all(r.name != "unknown" for r in rows)


def test_ir_tower_is_kept_awake(tmp_path: Path) -> None:
    with open_link("lnp-fd", keepalive=0.1) as link:
        link.client.ping()
        before = link.counters["host_bytes"]
        time.sleep(0.5)
        link.client.ping()  # still answered: the brick skips the keepalive bytes
        assert link.counters["host_bytes"] - before > 10 + 2


def test_tower_echo_is_dropped_even_when_garbled() -> None:
    from brickrl.protocol.buses import LnpBus
    from brickrl.protocol.framing import lnp_encode

    bus = LnpBus("loop://", keepalive=None)
    try:
        sent = lnp_encode(0x100, b"\x01\x02\x03")
        reply = lnp_encode(0x181, b"\x01" * 8)
        bus._echo += sent  # as if just written
        assert bus._drop_echo(sent + reply) == reply  # a clean echo, then the brick
        bus._echo += sent
        garbled = bytes([sent[0], sent[1] ^ 0x40]) + sent[2:]
        # the echo broke after one byte: all of it goes to the parser, which rejects it
        rest = bus._drop_echo(garbled + reply)
        assert rest == garbled + reply and not bus._echo
        frames = bus._deframer.feed(rest)
        assert frames == [(0x181, b"\x01" * 8)]
        # the brick spoke before the echo came: its F0 is not lost to the echo
        bus._echo += sent
        rest = bus._drop_echo(reply + sent)
        assert rest == reply + sent and not bus._echo
        assert bus._deframer.feed(rest) == [(0x181, b"\x01" * 8), (0x100, b"\x01\x02\x03")]
    finally:
        bus.shutdown()
