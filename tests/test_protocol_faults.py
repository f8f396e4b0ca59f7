"""Byte damage on the stream and LNP links (drops, flips, duplicates, from
0.1% to 10% both ways): each transfer completes byte-identical or fails
with a clear error after the host's retries; the brick never applies a
damaged table and nothing hangs."""

from __future__ import annotations

import random
import time

import pytest

from brickrl.protocol.cbrick import Faults
from brickrl.protocol.client import ProtocolError
from brickrl.protocol.loopback import open_link


@pytest.mark.parametrize("kind", ["pty-fd", "lnp-fd", "pty"])
@pytest.mark.parametrize("rate", [0.001, 0.01, 0.03, 0.1])
def test_transfers_survive_or_fail_cleanly(kind: str, rate: float) -> None:
    rng = random.Random(f"{kind}{rate}")
    with open_link(kind, faults=Faults(rate, seed=rng.getrandbits(32)), timeout=0.25, retries=2) as link:
        c, b = link.client, link.brick
        c.transfer_budget = 8.0  # each transfer ends, whole or refused, within this (6 of them: under 60 s)
        applied = {b.table()}
        outcomes = {"ok": 0, "failed": 0}
        t0 = time.monotonic()
        for i in range(6):
            try:
                if i % 2 == 0:
                    table = bytes(rng.getrandbits(8) for _ in range(216))
                    applied.add(table)  # an upload whose ack was lost may still land: whole
                    c.upload_table(table, 24, 9)
                    assert b.table() == table
                else:
                    dump = c.dump_table()
                    assert dump.table == b.table()
                outcomes["ok"] += 1
            except ProtocolError as e:
                assert any(w in str(e) for w in ("failed", "did not answer", "did not complete")), str(e)
                outcomes["failed"] += 1
            assert b.table() in applied, "a damaged table was applied"
        assert time.monotonic() - t0 < 60
        if rate <= 0.001:
            assert outcomes["ok"] >= 5
