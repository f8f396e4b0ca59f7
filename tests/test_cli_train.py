"""The main job's command and the table files it writes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from brickrl.cli.main import main
from brickrl.tables.tablefile import read_table


def test_train_learns_a_greedy_path_and_writes_a_checked_table(tmp_path: Path) -> None:
    assert main(["train", "--task", "cliff", "--episodes", "150", "--out", str(tmp_path), "--quiet"]) == 0
    (dump,) = tmp_path.glob("*/table.json")
    table, ns, na = read_table(dump)
    assert (ns, na, len(table)) == (48, 4, 192)
    assert any(table)


def test_c_core_and_mirror_train_to_the_same_table(tmp_path: Path) -> None:
    tables = []
    for mirror in (False, True):
        out = tmp_path / str(mirror)
        main(
            ["train", "--task", "cliff", "--episodes", "60", "--algo", "sarsa", "--out", str(out), "--quiet"]
            + (["--mirror"] if mirror else [])
        )
        (dump,) = out.glob("*/table.json")
        tables.append(read_table(dump)[0])
    assert tables[0] == tables[1]


def test_corrupt_table_files_are_named_and_refused(tmp_path: Path) -> None:
    main(["train", "--task", "cliff", "--episodes", "20", "--out", str(tmp_path), "--quiet"])
    (dump,) = tmp_path.glob("*/table.json")
    doc = json.loads(dump.read_text())
    bad = tmp_path / "bad.json"
    flipped = bytearray.fromhex(doc["table"])
    flipped[5] ^= 1
    bad.write_text(json.dumps(doc | {"table": flipped.hex()}))
    with pytest.raises(ValueError, match="CRC"):
        read_table(bad)
    bad.write_text(json.dumps(doc | {"table": doc["table"][:-2]}))
    with pytest.raises(ValueError, match="191 table bytes for shape 48x4"):
        read_table(bad)
    bad.write_text(dump.read_text()[:40])
    with pytest.raises(ValueError, match="invalid JSON at byte 40"):
        read_table(bad)
    bad.write_text(json.dumps(doc | {"version": 9}))
    with pytest.raises(ValueError, match="version 9"):
        read_table(bad)


def test_out_of_range_parameters_are_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["train", "--task", "cliff", "--alpha", "1.0", "--out", str(tmp_path / "x")]) == 2
    captured = capsys.readouterr()
    assert "alpha 1.0 outside [0, 1)" in captured.err and captured.out == ""
    assert not (tmp_path / "x").exists()
    assert main(["train", "--alpha", "1.5", "--out", str(tmp_path / "x")]) == 2
    assert "argument --alpha: 1.5 is outside [0, 1]" in capsys.readouterr().err


def _light_run(out: Path, backend: str) -> Path:
    argv = ["train", "--backend", backend, "--room", "small", "--steps", "3000", "--dump-every", "700"]
    assert main([*argv, "--curve-seeds", "0", "--eval-starts", "20", "--out", str(out), "--quiet"]) == 0
    (log,) = out.glob("*/tables.qlog")
    return log


def test_the_emulator_takes_its_candidates_at_the_steps_asked_and_runs_again_byte_for_byte(
    tmp_path: Path,
) -> None:
    """The real firmware in the emulator, held by the simulator every
    --dump-every steps: candidates at exactly those steps (700 does not
    divide the step the trainers report at), the same tables as the C app
    in-process and the mirror at the same steps, and the same log bytes
    when the run is made again (no wall clock in it)."""
    from brickrl.tables.tablelog import read_log

    emu = _light_run(tmp_path / "emu", "emulator")
    records = read_log(emu).records
    assert [r.step for r in records[:-1]] == [700, 1400, 2100, 2800, 3000]
    assert records[-1].meta["source"].startswith("final:emulator")  # no --select: the table it ends with
    assert records[-1].table == records[-2].table and records[-1].step == 3000
    for backend in ("in-process", "mirror"):
        other = read_log(_light_run(tmp_path / backend, backend)).records
        assert [(r.step, r.table) for r in other] == [(r.step, r.table) for r in records], backend
    assert emu.read_bytes() == _light_run(tmp_path / "again", "emulator").read_bytes()


def test_the_room_has_a_seed_of_its_own(tmp_path: Path) -> None:
    """--room-seed sets the room's draws apart from the learner's; a room
    file's `seed` does the same, --room-seed over it; a bad one is refused."""
    from brickrl.tables.tablelog import read_log

    def tables(out: Path, *extra: str, room: str = "small") -> list[bytes]:
        argv = ["train", "--backend", "mirror", "--room", room, "--steps", "1000", "--dump-every", "500"]
        assert (
            main([*argv, "--curve-seeds", "0", "--eval-starts", "10", "--out", str(out), "--quiet", *extra])
            == 0
        )
        (log,) = out.glob("*/tables.qlog")
        return [r.table for r in read_log(log).records]

    plain = tables(tmp_path / "a")
    assert tables(tmp_path / "b", "--room-seed", "1") == plain  # the learner's seed is the default
    other = tables(tmp_path / "c", "--room-seed", "9")
    assert other != plain
    from brickrl_sim.lightroom.room import ROOMS

    text = (ROOMS / "small.toml").read_text()
    (tmp_path / "seeded.toml").write_text("seed = 9\n" + text)  # a top-level key: before the tables
    assert tables(tmp_path / "d", room=str(tmp_path / "seeded.toml")) == other
    assert tables(tmp_path / "e", "--room-seed", "1", room=str(tmp_path / "seeded.toml")) == plain
    (tmp_path / "bad.toml").write_text("seed = -3\n" + text)
    argv = [
        "train",
        "--backend",
        "mirror",
        "--room",
        str(tmp_path / "bad.toml"),
        "--out",
        str(tmp_path / "f"),
    ]
    assert main([*argv, "--quiet"]) == 1
