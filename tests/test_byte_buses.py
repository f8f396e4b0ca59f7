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


def test_cantools_reads_the_traffic_exactly_as_the_docs_show(tmp_path: Path) -> None:
    """docs/protocol.md's two cantools lines, run as they stand there (from
    the checkout's root, the log on stdin) on a log of signed traffic."""
    doc = (ROOT / "docs" / "protocol.md").read_text()
    lines = [ln.strip().split("  #")[0].strip() for ln in doc.splitlines() if "python -m cantools" in ln]
    assert lines[:2] == [
        "python -m cantools dump protocol/brickrl.dbc",
        "python -m cantools decode --no-strict protocol/brickrl.dbc < traffic.log",
    ]
    lines = lines[:2]  # monitor: the next test
    log = tmp_path / "traffic.log"
    with open_link("pty", log=log) as link:
        link.client.ping()
        link.client.control("stop")
        link.client.dump_table()
    for line in lines:
        cmd = line.split(" < ")[0].split()
        cmd[0] = sys.executable
        feed = log.read_text() if " < " in line else None
        p = subprocess.run(cmd, input=feed, capture_output=True, text=True, cwd=ROOT, timeout=120)
        assert p.returncode == 0, p.stderr
        if feed is None:
            assert "Ack" in p.stdout and "SetParams" in p.stdout
        else:
            out = p.stdout
            assert "Ping(" in out and "Pong(" in out and "status: ok" in out and "DownChunk(" in out
            assert "Wrong data size" not in out and "Traceback" not in p.stderr


def _in_a_terminal(argv: list[str], seconds: float) -> tuple[int, str]:
    """argv run on a pty of 40 x 120 for `seconds`, then `q` typed: its exit
    status and the screen's text (escape sequences blanked)."""
    import pty
    import re
    import select
    import time

    pid, fd = pty.fork()
    if pid == 0:  # the child: a curses program needs a terminal it can size
        os.chdir(ROOT)
        os.execve(argv[0], argv, os.environ | {"TERM": "xterm", "LINES": "40", "COLUMNS": "120"})
    screen = b""

    def read_for(t: float) -> None:
        nonlocal screen
        end = time.monotonic() + t
        while time.monotonic() < end:
            if select.select([fd], [], [], 0.1)[0]:
                try:
                    screen += os.read(fd, 65536)
                except OSError:  # the child closed its terminal
                    return

    try:
        read_for(seconds)
        os.write(fd, b"q")
        read_for(2)
    finally:
        _, status = os.waitpid(pid, 0)
        os.close(fd)
    return os.waitstatus_to_exitcode(status), re.sub(rb"\x1b[\[(][0-9;?]*[a-zA-Z]?", b" ", screen).decode(
        errors="replace"
    )


def test_cantools_monitor_shows_a_brick_live_as_the_docs_show(tmp_path: Path) -> None:
    """docs/protocol.md's monitor line, CHANNEL an emulated brick's TCP
    port, in a terminal: the brick's signed Status decoded on the screen."""
    from brickrl.brick.emulator import Emulator
    from brickrl_sim.lightroom import load_room

    doc = (ROOT / "docs" / "protocol.md").read_text()
    (line,) = [ln.strip().split("  #")[0].strip() for ln in doc.splitlines() if "cantools monitor" in ln]
    assert line == "python -m cantools monitor -i brickrl-stream -c CHANNEL --fd protocol/brickrl.dbc"
    with Emulator(load_room("small"), 1000, tcp=True, realtime=True) as emu:
        argv = line.replace("CHANNEL", emu.link).split()
        argv[0] = sys.executable
        code, screen = _in_a_terminal(argv, 5)
    assert code == 0, screen
    assert "Status( node: 1, running: 0" in screen, screen
    assert "Traceback" not in screen and "Error" not in screen.replace("Errors: 0", ""), screen


def test_every_frame_of_a_session_has_a_can_fd_length_and_asc_reads_it_quietly(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    """Commands, answers, telemetry, an upload and a dump (chunks, the last
    one padded), on the stream and LNP links: every frame 0-8, 12, 16, 20,
    24, 32, 48 or 64 bytes; python-can's .asc reader says nothing about it."""
    import logging

    from brickrl.protocol.framing import is_fd_length

    for kind in ("pty", "lnp"):
        log = tmp_path / f"{kind}.asc"
        with open_link(kind, log=log) as link:
            c = link.client
            c.ping()
            c.control("start")
            table = bytes((i * 5) & 0xFF for i in range(24 * 9))
            c.control("stop")
            c.upload_table(table, 24, 9)
            assert c.dump_table().table == table
        with caplog.at_level(logging.DEBUG, logger="can"):
            caplog.clear()
            msgs = list(can.LogReader(str(log)))
        assert not [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING]
        names = {m.frame_id: m.name for m in defs.db().messages}
        kinds = {names.get(m.arbitration_id) for m in msgs}
        assert {"UpChunk", "DownChunk", "Ack", "Pong"} <= kinds, kinds
        bad = [(names.get(m.arbitration_id), len(m.data)) for m in msgs if not is_fd_length(len(m.data))]
        assert not bad, bad


def test_a_frame_of_no_can_fd_length_is_refused_unanswered_both_ways(tmp_path: Path) -> None:
    """The brick leaves a signed Ping of 11 bytes (3 + the trailer: no CAN FD
    length) unanswered and counts it; the same Ping padded to 12 is
    answered. The host refuses a brick's frame of 15 bytes."""
    import time

    with open_link("pty") as link:
        c, b = link.client, link.brick
        c.ping()
        ping = defs.frame_id("Ping")
        pong = defs.frame_id("Pong")
        assert c.auth is not None
        before = b.errors()
        head = {"node": 1, "seq": 77, "host_version": defs.PROTOCOL_VERSION}
        short = defs.db().encode_message("Ping", head)[:3]
        link.bus.send(
            can.Message(arbitration_id=ping, data=c.auth.sign(ping, short), is_fd=True, is_extended_id=False)
        )
        time.sleep(0.5)
        assert b.errors() == before + 1
        assert not [m for m in list(c._replies.queue) if m.arbitration_id == pong and m.data[1] == 77]
        refused = c.refused
        c._on_message(
            can.Message(arbitration_id=pong, data=bytes([1]) + bytes(14), is_fd=True, is_extended_id=False)
        )
        assert c.refused == refused + 1
        assert c.ping()["node"] == 1  # the link is as it was
