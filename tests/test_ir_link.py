"""Talking to a brick that is learning, over a link as hostile as IR: the
emulated brick runs its control loop on the wall clock with its telemetry
on, behind the IR medium (air time at 2400 baud, echoes, collisions,
damaged frames); the host talks through brickrl-lnp as it would through a
tower. The full figures are the link benchmark's (bench/link_bench.py)."""

from __future__ import annotations

import os
import tty

from bench.link_bench import exercise, ir_rig

from brickrl.cli.main import main

from .ir_medium import IrMedium


def test_the_medium_takes_air_time_echoes_and_garbles_overlaps() -> None:
    import time

    a, b = os.openpty()
    tty.setraw(b)
    os.set_blocking(a, False)
    with IrMedium(b, baud=2400) as ir:
        host = os.open(ir.host_path, os.O_RDWR | os.O_NOCTTY)
        tty.setraw(host)
        os.set_blocking(host, False)
        try:
            t0 = time.monotonic()
            os.write(host, b"0123456789")
            time.sleep(0.02)
            early = os.read(a, 100)  # 10 bytes need 46 ms of air: only the first few are through
            assert 0 < len(early) < 10
            time.sleep(0.1)
            assert early + os.read(a, 100) == b"0123456789"
            assert os.read(host, 100) == b"0123456789"  # the sender's echo
            assert time.monotonic() - t0 >= 10 * 11 / 2400
            os.write(host, b"A" * 20)
            os.write(a, b"B" * 20)
            time.sleep(0.25)
            got = os.read(a, 100)
            assert got != b"A" * 20 and ir.stats.collided >= 20
        finally:
            os.close(host)
    os.close(a)
    os.close(b)


def test_a_learning_brick_answers_over_ir() -> None:
    with ir_rig(seed=2) as rig:
        res = exercise(rig, pings=20, dumps=3, uploads=2, commands=3, seed=2)
    assert res.within(3) == 1.0, res.pings
    assert res.first_try() >= 0.9, res.pings
    assert not res.dump_failures and max(res.dumps) <= 3.0, res.dumps
    assert res.uploads_ok == 2 and not res.uploads_false_failure and not res.wrong_tables
    assert sorted(res.commands)[len(res.commands) // 2] <= 0.5, res.commands


def test_damaged_frames_never_put_a_wrong_table_on_the_brick() -> None:
    with ir_rig(damage=0.05, seed=3) as rig:
        res = exercise(rig, pings=5, dumps=3, uploads=4, commands=1, seed=3)
        damaged = rig.ir.stats.damaged if rig.ir else 0
    assert damaged > 0
    assert not res.wrong_tables
    assert res.uploads_ok + res.uploads_failed == 4 and not res.uploads_false_failure


def test_brickrl_run_over_ir_logs_the_learning_brick(tmp_path) -> None:  # type: ignore[no-untyped-def]
    with ir_rig(seed=4, client=False) as rig:
        assert rig.ir is not None
        argv = ["run", "--interface", "brickrl-lnp", "--channel", rig.ir.host_path, "--fd"]
        assert main([*argv, "--steps", "40", "--dump-every", "2", "--out", str(tmp_path), "--quiet"]) == 0
    run = next(tmp_path.iterdir())
    assert (run / "tables.qlog").stat().st_size > 216
