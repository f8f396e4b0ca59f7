"""`monitor` and `upload` against the C brick served on a pty, the way a
user points them at a serial port."""

from __future__ import annotations

import contextlib
import os
import threading
import tty
from collections.abc import Iterator

import pytest

from brickrl.brick.keys import default_key_file, key_for_emulator, load_key
from brickrl.cli.main import main
from brickrl.paths import ROOT
from brickrl.protocol import defs
from brickrl.protocol.cbrick import CBrick, attach_fd
from brickrl.tables.snapshot import load


@contextlib.contextmanager
def brick_on_pty() -> Iterator[tuple[CBrick, str]]:
    master, slave = os.openpty()
    tty.setraw(slave)
    # paired with the key the CLI reads ($BRICKRL_KEY_FILE, made for the run);
    # what the test itself sends the brick it signs as that host
    brick = CBrick(node=1, frame_len=64, host_key=key_for_emulator(default_key_file()))
    pump = attach_fd(brick, master, lnp=False)
    try:
        yield brick, os.ttyname(slave)
    finally:
        pump.stop()
        os.close(slave)
        os.close(master)


def test_upload_applies_a_table_file(monkeypatch: pytest.MonkeyPatch, capsys) -> None:  # type: ignore[no-untyped-def]
    monkeypatch.chdir(ROOT)
    want = load("tests/data/tony.qlog:2400").table
    with brick_on_pty() as (brick, pty):
        assert main(["upload", "tests/data/tony.qlog", "--step", "2400", "--channel", pty, "--fd"]) == 0
        assert brick.table() == want
    assert "verified and applied" in capsys.readouterr().out


def test_monitor_shows_steps_and_the_table(capsys) -> None:  # type: ignore[no-untyped-def]
    with brick_on_pty() as (brick, pty):
        with brick.lock:
            brick.rx_frame(
                defs.frame_id("Control"), defs.db().encode_message("Control", {"node": 1, "seq": 9, "op": 0})
            )
        # a Telemetry every TelemetryEverySteps steps (10: one a second)
        assert (
            main(["monitor", "--channel", pty, "--fd", "--duration", "2.5", "--dump-every", "0.5", "--plain"])
            == 0
        )
    out = capsys.readouterr().out
    steps = [int(line.split()[1]) for line in out.splitlines() if line.startswith("step ")]
    every = defs.TELEMETRY_EVERY_STEPS
    assert len(steps) >= 2 and steps == list(range(0, every * len(steps), every)), out
    assert "table at step" in out


def test_monitor_tells_its_owner_of_refused_frames(capsys) -> None:  # type: ignore[no-untyped-def]
    """A paired brick refuses an outsider's frames in silence; its Status
    counts them, and monitor says so."""
    with brick_on_pty() as (brick, pty):
        t = threading.Timer(2.5, lambda: _refuse_more(brick))  # after monitor's first Status
        t.start()
        try:
            assert main(["monitor", "--channel", pty, "--fd", "--duration", "6", "--plain"]) == 0
        finally:
            t.cancel()
        assert brick.so.bs_running() == 0  # not obeyed
    out = capsys.readouterr().out
    assert "refused 3 frames since the last status" in out, out


def _refuse_more(brick: CBrick) -> None:
    """Unsigned Controls, as an outsider's tower sends them."""
    for seq in range(3):
        with brick.lock:
            data = defs.db().encode_message("Control", {"node": 1, "seq": seq, "op": 0})
            brick.so.bs_rx_frame(defs.frame_id("Control"), data, len(data))


def test_missing_port_is_one_clear_line(capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["monitor", "--channel", "/dev/no-such-tty", "--duration", "1"]) == 1
    err = capsys.readouterr().err
    assert "cannot open brickrl-stream /dev/no-such-tty" in err and len(err.strip().splitlines()) == 1


def test_silent_port_is_one_clear_line(capsys) -> None:  # type: ignore[no-untyped-def]
    key_for_emulator()  # a paired host (whatever ran before on this worker): the silence is the error
    master, slave = os.openpty()
    try:
        assert main(["monitor", "--channel", os.ttyname(slave), "--duration", "1"]) == 1
    finally:
        os.close(slave)
        os.close(master)
    assert "did not answer Ping" in capsys.readouterr().err


def test_run_against_a_brick_logs_its_tables(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    with brick_on_pty() as (brick, pty):
        brick.so.bs_set_sense(40, 20, 0, 0)
        assert (
            main(
                [
                    "run",
                    "--channel",
                    pty,
                    "--fd",
                    "--steps",
                    "12",
                    "--dump-every",
                    "0.5",
                    "--reset",
                    "--out",
                    str(tmp_path),
                    "--quiet",
                ]
            )
            == 0
        )
        assert brick.so.bs_running() == 0
    (log,) = tmp_path.glob("*/tables.qlog")
    snap = load(str(log))
    assert snap.step is not None and snap.step >= 12
    assert snap.table == brick.table()
    assert "brick stopped at step" in capsys.readouterr().out


def test_evaluate_command(monkeypatch, capsys) -> None:  # type: ignore[no-untyped-def]
    monkeypatch.chdir(ROOT)
    assert main(["evaluate", "tests/data/tony.qlog", "--room", "small", "--starts", "40"]) == 0
    out = capsys.readouterr().out
    assert "Braitenberg" in out and "random" in out and "success rate" in out


def test_upload_of_a_kept_seeker_table_switches_the_task_and_acts_greedily(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    import can

    from brickrl.protocol.client import BrickClient

    argv = ["train", "--task", "seeker", "--backend", "mirror", "--room", "small", "--steps", "1000"]
    assert main([*argv, "--curve-seeds", "0", "--eval-starts", "20", "--out", str(tmp_path), "--quiet"]) == 0
    log = str(next(tmp_path.iterdir()) / "tables.qlog")
    kept = load(log)
    assert (kept.n_states, kept.n_actions) == (72, 9) and kept.meta["stats"]["test"]
    with brick_on_pty() as (brick, pty):
        capsys.readouterr()
        assert main(["upload", log, "--channel", pty, "--fd"]) == 1
        assert "--set-task" in capsys.readouterr().err
        assert main(["upload", log, "--channel", pty, "--fd", "--set-task", "--greedy"]) == 0
        assert brick.table()[: 72 * 9] == kept.table
        bus = can.Bus(interface="brickrl-stream", channel=pty)
        try:
            with BrickClient(bus, node=1, fd=True, key=load_key(default_key_file())) as c:
                pong = c.ping()
        finally:
            bus.shutdown()
        assert (pong["n_states"], pong["mode"]) == (72, 1)


def test_run_against_a_silent_port_fails_in_one_line(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    master, slave = os.openpty()
    try:
        argv = [
            "run",
            "--channel",
            os.ttyname(slave),
            "--steps",
            "10",
            "--timeout",
            "0.2",
            "--out",
            str(tmp_path),
        ]
        assert main(argv) == 1
    finally:
        os.close(slave)
        os.close(master)
    err = capsys.readouterr().err
    assert "did not answer Ping" in err and len(err.strip().splitlines()) == 1
