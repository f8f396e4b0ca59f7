"""inspect, diff, export, import and pictures on fixed dumps."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

from brickrl.cli.main import main
from brickrl.paths import ROOT
from brickrl.tables.snapshot import load

from .conftest import DATA


@pytest.fixture(autouse=True)
def at_root(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)  # the golden files name the fixtures by relative path


@pytest.mark.parametrize(
    "args, golden",
    [
        (["inspect", "tests/data/tony.qlog"], "inspect_tony.golden"),
        (["inspect", "tests/data/tony.qlog", "--last"], "inspect_tony.golden"),
        (["inspect", "tests/data/tony_a.json"], "inspect_tony_json.golden"),
        (["diff", "tests/data/tony.qlog:1200", "tests/data/tony.qlog:2400"], "diff_tony.golden"),
    ],
)
def test_golden_output(args: list[str], golden: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(args) == 0
    assert capsys.readouterr().out == (DATA / golden).read_text()


def test_step_picks_a_record(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["inspect", "tests/data/tony.qlog", "--step", "1200"]) == 0
    out = capsys.readouterr().out
    assert "record 1 of 2" in out and "step 1200" in out and "     100  " in out
    # no record there: the nearest one, and the output says so
    assert main(["inspect", "tests/data/tony.qlog", "--step", "999"]) == 0
    out = capsys.readouterr().out
    assert "record 1 of 2 (no record at step 999: the nearest, step 1200)" in out
    assert main(["inspect", "tests/data/tony.qlog", "--step", "2000"]) == 0
    assert "record 2 of 2 (no record at step 2000: the nearest, step 2400)" in capsys.readouterr().out
    assert main(["inspect", "tests/data/tony.qlog", "--step", "1800"]) == 0  # as near to both: the earlier
    assert "the nearest, step 1200" in capsys.readouterr().out


def test_diff_of_a_table_with_itself_is_empty(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["diff", "tests/data/tony_a.json", "tests/data/tony.qlog:1200"]) == 0
    out = capsys.readouterr().out
    assert "cells changed: 0 of 216" in out and "greedy actions changed: 0 of 24" in out


@pytest.mark.parametrize("suffix", [".npy", ".csv", ".json"])
def test_export_and_import_round_trip(tmp_path: Path, suffix: str) -> None:
    out = tmp_path / f"t{suffix}"
    assert main(["export", "tests/data/tony.qlog", str(out), "--step", "2400"]) == 0
    assert load(str(out)).table == load("tests/data/tony.qlog:2400").table


def test_imports_refuse_tables_that_do_not_fit(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    np.save(tmp_path / "big.npy", np.full((24, 9), 300))
    (tmp_path / "bad.csv").write_text("1,2,x\n")
    np.save(tmp_path / "flat.npy", np.zeros(216))
    for name, msg in [
        ("big.npy", "whole numbers in -128..127"),
        ("bad.csv", "whole numbers"),
        ("flat.npy", "shape: (216,), allowed a 2-D table"),
    ]:
        assert main(["inspect", str(tmp_path / name)]) == 1
        assert msg in capsys.readouterr().err


def _not_blank(path: Path, min_w: int, min_h: int) -> None:
    img = imread(path)
    h, w = img.shape[:2]
    assert w >= min_w and h >= min_h
    assert float(np.std(img[..., :3])) > 0.05  # more than one flat colour


def test_pictures(tmp_path: Path) -> None:
    assert main(["plot", "tests/data/tony.qlog", "--out", str(tmp_path)]) == 0
    _not_blank(tmp_path / "tony-heatmap.png", 500, 500)
    _not_blank(tmp_path / "tony-policy.png", 500, 500)
    _not_blank(tmp_path / "tony-while-training.png", 600, 300)
    assert not (tmp_path / "tony-curve.png").exists()


def test_training_run_leaves_a_log_a_table_and_a_curve(tmp_path: Path) -> None:
    assert (
        main(
            [
                "train",
                "--task",
                "cliff",
                "--episodes",
                "100",
                "--log-every",
                "20",
                "--out",
                str(tmp_path),
                "--quiet",
            ]
        )
        == 0
    )
    (run,) = tmp_path.iterdir()
    snap = load(str(run / "tables.qlog"))
    assert snap.visits is not None and sum(snap.visits) > 0
    assert json.loads((run / "table.json").read_text())["table"] == snap.table.hex()
    _not_blank(run / "learning-curve.png", 600, 300)


def test_export_to_standard_output(tmp_path: Path) -> None:
    """`-` and /dev/stdout are standard output (a pipe here, as in `| jq`), the
    format named or JSON; the line saying what went where goes to stderr."""
    import subprocess
    import sys

    def export(*argv: str) -> subprocess.CompletedProcess[bytes]:
        cmd = [sys.executable, "-m", "brickrl", "export", "tests/data/tony.qlog", *argv]
        return subprocess.run(cmd, capture_output=True, check=True)

    doc = json.loads(export("-").stdout)
    assert doc["shape"] == [24, 9] and len(bytes.fromhex(doc["table"])) == 216
    assert b"tony.qlog" in export("-").stderr
    csv = export("/dev/stdout", "--format", "csv").stdout.decode()
    assert csv.startswith("# 24 states x 9 actions") and len(csv.strip().splitlines()) == 25
    npy = export("-", "--format", "npy").stdout
    (tmp_path / "t.npy").write_bytes(npy)
    assert np.load(tmp_path / "t.npy").shape == (24, 9)
    # a file still takes its format from its suffix
    export(str(tmp_path / "t.csv"))
    assert (tmp_path / "t.csv").read_text() == csv
