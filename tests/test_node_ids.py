"""Two bricks on one bus (two copies of the brick library, each with its
own statics, on a virtual CAN bus): SetNode refuses an id another brick
answers on (its Status heartbeats and Pongs are overheard), and the host
warns when two bricks answer one node."""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from itertools import count

import can
import pytest

from brickrl.protocol.cbrick import CBrick, attach_bus
from brickrl.protocol.client import BrickClient, ProtocolError

_channels = count()
KEY = bytes(range(16))
FD = can.CanProtocol.CAN_FD


@contextmanager
def two_bricks(node_a: int, node_b: int) -> Iterator[tuple[BrickClient, CBrick, CBrick]]:
    ch = f"brickrl-two-{next(_channels)}"
    # both paired with one key: one host's two bricks
    a, b = CBrick(node=node_a, frame_len=64, key=KEY), CBrick(node=node_b, frame_len=64, key=KEY, copy=1)
    sides = [can.Bus(interface="virtual", channel=ch, protocol=FD) for _ in range(2)]
    pumps = [attach_bus(a, sides[0]), attach_bus(b, sides[1])]
    host = can.Bus(interface="virtual", channel=ch, protocol=FD)
    client = BrickClient(host, node=node_a, fd=True, timeout=0.3, key=KEY)
    try:
        time.sleep(0.3)  # each brick's first Status heartbeat is out and overheard
        yield client, a, b
    finally:
        client.close()
        for p in pumps:
            p.stop()
        for bus in [*sides, host]:
            bus.shutdown()


def test_set_node_refuses_an_id_another_brick_answers_on() -> None:
    with two_bricks(1, 2) as (client, a, b):
        with pytest.raises(ProtocolError, match="node_taken"):
            client.set_node(2)
        assert a.so.bs_node() == 1 and b.so.bs_node() == 2
        client.set_node(3)  # a free id is taken
        assert a.so.bs_node() == 3
        client.node = 3
        assert client.ping()["n_states"] == 24
        assert not client.twins


def test_the_host_warns_when_two_bricks_answer_one_node() -> None:
    with two_bricks(1, 1) as (client, _a, _b):
        with pytest.warns(UserWarning, match="two bricks answer node 1"):
            client.ping()
            time.sleep(0.2)  # the second Pong
        assert client.twins
