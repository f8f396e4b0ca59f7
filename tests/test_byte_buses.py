"""The byte-link buses behave like every other python-can bus: logs in
every format read back (can.LogReader, cantools decode) with direction,
time and a channel name; CAN FD reported; a pty opened any number of
times; devices that are not ttys (the USB IR tower) opened as files;
ports found by can.detect_available_configs; frames the links cannot
carry refused."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import can
import pytest

from brickrl.paths import ROOT
from brickrl.protocol import defs, lines
from brickrl.protocol.loopback import open_link
from brickrl.protocol.traffic import decode_log


@pytest.mark.parametrize("suffix", [".log", ".asc", ".blf", ".trc", ".csv"])
@pytest.mark.parametrize("kind", ["pty", "lnp"])
def test_a_pty_links_traffic_log_reads_back_in_every_format(tmp_path: Path, kind: str, suffix: str) -> None:
    log = tmp_path / f"traffic{suffix}"
    with open_link(kind, log=log) as link:
        link.client.ping()
        link.client.control("stop")
        channel = link.bus.channel
    assert " " not in channel and channel.startswith("/dev/")
    msgs = list(can.LogReader(str(log)))
    names = {m.frame_id: m.name for m in defs.db().messages}
    if suffix == ".csv":  # python-can's .csv keeps no direction: every frame reads back as heard
        assert {"Ping", "Control", "Pong", "Ack"} <= {names.get(m.arbitration_id) for m in msgs}
        for m in msgs:
            m.is_rx = names.get(m.arbitration_id) not in ("Ping", "Control")
    sent = [m for m in msgs if not m.is_rx]
    got = [m for m in msgs if m.is_rx]
    said = [names[m.arbitration_id] for m in sent]
    assert [n for i, n in enumerate(said) if i == 0 or said[i - 1] != n][:2] == [
        "Ping",
        "Control",
    ]  # retries once
    assert "Pong" in [names.get(m.arbitration_id) for m in got]
    assert "Ack" in [names.get(m.arbitration_id) for m in got]
    if suffix == ".log":  # .asc, .blf and .trc keep channels as numbers, .csv none
        assert {str(m.channel) for m in msgs} == {channel}
    if suffix == ".log":  # .asc and .blf keep times relative to the log's start
        assert all(m.timestamp > 1e9 for m in msgs)
    assert [m.timestamp for m in msgs] == sorted(m.timestamp for m in msgs)
    # the frames are signed (the link is paired): each ends in its AuthTrailer
    trailer = defs.db().get_message_by_name("AuthTrailer").length
    lengths = {m.frame_id: m.length for m in defs.db().messages}
    assert all(len(m.data) == lengths[m.arbitration_id] + trailer for m in msgs)
    decoded = [d for d in decode_log(log) if d.name not in ("Status", "Telemetry", "Sensors")]
    # a request sent again (no answer within its wait, as on a loaded machine) and each answer
    # it then gets stand once: the exchange is the log's whatever the retries
    names = [n for i, n in enumerate(d.name for d in decoded) if i == 0 or decoded[i - 1].name != n]
    assert names == ["Ping", "Pong", "Control", "Ack"] and len(decoded) <= 8, [d.name for d in decoded]
    assert all("error" not in d.signals for d in decoded)
    pong = next(d for d in decoded if d.name == "Pong")
    assert decoded[-1].signals["status"] == "ok" and pong.signals["paired"] == 1
    if suffix == ".log":
        # cantools reads the DBC's bytes and, not strict, leaves the trailer after them
        dbc = str(ROOT / "protocol" / "brickrl.dbc")
        out = subprocess.run(
            [sys.executable, "-m", "cantools", "decode", "--no-strict", dbc],
            input=log.read_text(),
            capture_output=True,
            text=True,
            check=True,
        ).stdout
        assert "Ping(" in out and "Pong(" in out and "Ack(" in out and "status: ok" in out
        assert "Wrong data size" not in out


def test_byte_buses_say_they_carry_64_byte_frames() -> None:
    with open_link("pty") as link:
        assert link.bus.protocol == can.CanProtocol.CAN_FD
    with open_link("lnp") as link:
        assert link.bus.protocol == can.CanProtocol.CAN_FD


def test_an_odd_parity_pty_opens_any_number_of_times() -> None:
    master, slave = os.openpty()
    try:
        for _ in range(4):
            bus = can.Bus(interface="brickrl-lnp", channel=os.ttyname(slave), keepalive=None)
            bus.shutdown()
    finally:
        os.close(slave)
        os.close(master)


def test_a_device_that_is_not_a_tty_is_opened_as_a_file() -> None:
    # /dev/null: a character device without termios, like the USB IR tower
    for interface in ("brickrl-stream", "brickrl-lnp"):
        bus = can.Bus(interface=interface, channel="/dev/null", keepalive=None)
        try:
            bus.send(can.Message(arbitration_id=0x100, data=b"\x01\x02\x03", is_extended_id=False))
            assert bus.recv(0.05) is None
        finally:
            bus.shutdown()


def test_a_fifo_carries_frames_like_a_line(tmp_path: Path) -> None:
    fifo = tmp_path / "line"
    os.mkfifo(fifo)
    bus = can.Bus(interface="brickrl-stream", channel=str(fifo))
    try:
        bus.send(can.Message(arbitration_id=0x102, data=bytes(range(40)), is_extended_id=False))
        back = bus.recv(1.0)
        assert back is not None and back.arbitration_id == 0x102 and bytes(back.data) == bytes(range(40))
        assert back.channel == str(fifo) and back.is_fd
    finally:
        bus.shutdown()


def test_available_ports_are_detected(monkeypatch: pytest.MonkeyPatch) -> None:
    class Port:
        def __init__(self, device: str) -> None:
            self.device = device

    monkeypatch.setattr(lines.list_ports, "comports", lambda: [Port("/dev/ttyUSB7"), Port("/dev/ttyS3")])
    found = can.detect_available_configs(interfaces=["brickrl-stream", "brickrl-lnp"])
    assert {"interface": "brickrl-stream", "channel": "/dev/ttyUSB7"} in found
    assert {"interface": "brickrl-lnp", "channel": "/dev/ttyS3"} in found


@pytest.mark.parametrize(
    "msg, what",
    [
        (can.Message(arbitration_id=0x100, is_remote_frame=True, is_extended_id=False), "remote"),
        (can.Message(arbitration_id=0x100, is_error_frame=True, is_extended_id=False), "error"),
        (can.Message(arbitration_id=0x100, data=b"\x01", is_extended_id=True), "extended"),
        (can.Message(arbitration_id=0x900, data=b"\x01", is_extended_id=False), "11-bit"),
    ],
)
def test_frames_a_byte_link_cannot_carry_are_refused(msg: can.Message, what: str) -> None:
    bus = can.Bus(interface="brickrl-stream", channel="loop://")
    try:
        with pytest.raises(can.CanOperationError, match=what):
            bus.send(msg)
        assert bus.recv(0.05) is None  # nothing went out in its place
    finally:
        bus.shutdown()


def test_byte_buses_report_their_state_as_python_can_defines_it() -> None:
    with open_link("pty") as link:
        bus = link.bus  # the link's wrapper: it passes the real bus's state on
        assert bus.state == can.BusState.ACTIVE
        bus.state = can.BusState.ACTIVE
        with pytest.raises(can.CanOperationError, match="always ACTIVE; it cannot be PASSIVE"):
            bus.state = can.BusState.PASSIVE
        with pytest.raises(NotImplementedError):  # python-can's word for "poll recv()"
            bus.fileno()
        link.client.ping()  # still a working bus
