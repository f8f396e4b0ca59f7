"""`brickrl emulate`: an emulated brick that `run`, `monitor` and `upload`
reach on the channel it prints, and that outlives the clients that leave."""

from __future__ import annotations

import os
import signal
import socket
import struct
import subprocess
import sys
import time
from pathlib import Path

import can

from brickrl.brick.emulator import Emulator, start_learning
from brickrl.cli.main import main
from brickrl.core.fixedpoint import Params
from brickrl.protocol.client import BrickClient
from brickrl.tables.tablelog import read_log
from brickrl_sim.lightroom import load_room


def _reset_close(url: str, hold: float) -> None:
    """A client that connects, reads nothing while the brick talks, and
    leaves with a reset (SO_LINGER 0): the harshest way to go."""
    host, port = url.removeprefix("socket://").split(":")
    s = socket.create_connection((host, int(port)))
    time.sleep(hold)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
    s.close()


def test_the_emulated_brick_keeps_serving_when_tcp_clients_leave() -> None:
    room = load_room("small")
    with Emulator(room, 10**9, seed=3, tcp=True) as emu:
        bus = can.Bus(interface="brickrl-stream", channel=emu.link)
        try:
            with BrickClient(bus, node=1, fd=True, timeout=2.0, key=emu.key) as brick:
                start_learning(brick, Params(0, 1, 115, 115, 38, 3))
        finally:
            bus.shutdown()  # gone while the brick runs and sends telemetry
        for _ in range(3):
            _reset_close(emu.link, 0.4)
        time.sleep(0.3)
        assert emu.proc.poll() is None, f"brick_emu died: {emu.proc.returncode}"
        bus = can.Bus(interface="brickrl-stream", channel=emu.link)
        try:
            with BrickClient(bus, node=1, fd=True, timeout=2.0, key=emu.key) as brick:
                assert brick.ping()["node"] == 1
                first = brick.dump_table()
                time.sleep(0.3)
                assert brick.dump_table().steps > first.steps, "the brick kept learning throughout"
        finally:
            bus.shutdown()
        assert emu.proc.poll() is None


def test_brickrl_emulate_prints_the_channel_run_and_monitor_use(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    env = dict(os.environ)
    proc = subprocess.Popen(
        [sys.executable, "-m", "brickrl", "emulate", "--tcp", "0", "--room", "small", "--duration", "60"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        assert proc.stdout is not None
        first = proc.stdout.readline().split()
        assert first[0] == "channel" and first[1].startswith("socket://127.0.0.1:"), first
        channel = first[1]
        out = tmp_path / "runs"
        assert (
            main(
                ["run", "--channel", channel, "--fd", "--steps", "60", "--dump-every", "1", "--out", str(out)]
            )
            == 0
        )
        (log,) = out.glob("brick-*/tables.qlog")
        assert read_log(log).records, "the run logged the emulated brick's tables"
        assert {r.meta["params"]["task"] for r in read_log(log).records} == {0}  # the brick's own: tony
        # --task switches the brick (its table starts empty); a run after that keeps the brick's task
        for k, extra in enumerate((["--task", "reflex"], [])):
            more = tmp_path / f"runs{k}"
            argv = [
                "run",
                "--channel",
                channel,
                "--fd",
                "--steps",
                "60",
                "--dump-every",
                "1",
                "--out",
                str(more),
            ]
            assert main(argv + extra) == 0
            (log,) = more.glob("brick-*/tables.qlog")
            assert {r.meta["params"]["task"] for r in read_log(log).records} == {2}, extra
        capsys.readouterr()
        assert main(["monitor", "--channel", channel, "--fd", "--duration", "2.5", "--plain"]) == 0
        assert "status" in capsys.readouterr().out
        # to a pipe or file (here: pytest's capture) lines come without --plain
        assert main(["monitor", "--channel", channel, "--fd", "--duration", "2.5"]) == 0
        assert "status: steps" in capsys.readouterr().out
        assert proc.poll() is None
    finally:
        proc.send_signal(signal.SIGINT)
        rest, err = proc.communicate(timeout=20)
    assert proc.returncode == 130, err  # stopped by Ctrl-C's signal, as a shell expects
    assert "stopped after" in rest


def test_run_ends_when_the_brick_stops_by_itself(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    """A brick that stops on its own (its button, its step limit: here the
    simulator's) ends `run` at once with the step it stopped at, not a run
    that waits for steps that will never come."""
    from brickrl.protocol import auth

    key = tmp_path / "brick.key"
    with Emulator(load_room("small"), 300, realtime=True) as emu:
        assert emu.key is not None
        auth.write_key(key, emu.key)
        argv = ["run", "--channel", emu.link, "--fd", "--key-file", str(key), "--steps", "100000"]
        t0 = time.monotonic()
        code = main([*argv, "--dump-every", "60", "--out", str(tmp_path / "runs")])
        took = time.monotonic() - t0
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "brick stopped at step 300;" in out, out
    assert took < 300 * 0.1 + 4, f"{took:.1f} s"  # 300 steps of 100 ms, then at once
    (log,) = (tmp_path / "runs").glob("brick-*/tables.qlog")
    assert read_log(log).records[-1].step == 300
