"""The CLI's conventions: --version, help with defaults, errors on stderr
(exit 1; usage errors 2) before anything is created, --json documents,
output that survives a pipe, run folders that never collide."""

from __future__ import annotations

import argparse
import json
import shutil
from importlib.metadata import version
from pathlib import Path

import numpy as np
import pytest

from brickrl import paths, rundir
from brickrl.cli import main as cli
from brickrl.cli.main import main
from brickrl.paths import ROOT
from brickrl.tables.tablelog import TableLog, read_log

FAST = ["--backend", "mirror", "--room", "small", "--curve-seeds", "0", "--eval-starts", "10", "--quiet"]


def test_version_comes_from_the_package_metadata(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.split() == ["brickrl", version("brickrl")]


def test_python_dash_m_brickrl_is_the_cli() -> None:
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-m", "brickrl", "--version"], capture_output=True, text=True)
    assert done.returncode == 0 and done.stdout.split() == ["brickrl", version("brickrl")]
    cmd = [sys.executable, "-m", "brickrl", "train", "--steps", "-5"]
    bad = subprocess.run(cmd, capture_output=True, text=True)
    assert bad.returncode == 2 and "--steps" in bad.stderr


def _parsers(ap: argparse.ArgumentParser) -> list[argparse.ArgumentParser]:
    out = [ap]
    for a in ap._actions:
        if isinstance(a, argparse._SubParsersAction):
            for p in a.choices.values():
                out += _parsers(p)
    return out


def test_every_option_and_argument_has_help_and_shows_its_default() -> None:
    ap = cli._parser()
    for p in _parsers(ap):
        for a in p._actions:
            if isinstance(a, argparse._HelpAction | argparse._VersionAction | argparse._SubParsersAction):
                continue
            assert a.help, f"{p.prog} {a.dest}: no help text"
        text = " ".join(p.format_help().split())
        for a in p._actions:
            if a.default not in (None, False, argparse.SUPPRESS) and a.help:
                shown = " ".join(f"(default: {a.default})".split())
                assert shown in text, f"{p.prog} {a.dest}: default not shown"
    assert "(default: 12000)" in " ".join(_parsers(ap)[1].format_help().split())


@pytest.mark.parametrize(
    ("argv", "what"),
    [
        (["train", "--steps", "-5"], "argument --steps: -5 is not a positive count"),
        (["train", "--steps", "0"], "argument --steps: 0 is not a positive count"),
        (["train", "--dump-every", "x"], "argument --dump-every: 'x' is not a whole number"),
        (["train", "--epsilon", "nan"], "argument --epsilon: 'nan' is not a finite number"),
        (["train", "--curve-seeds", "-1"], "argument --curve-seeds: -1 is negative"),
        (["train", "--seed", str(2**32)], "argument --seed"),
        (["evaluate", "x.qlog", "--starts", "0"], "argument --starts"),
        (["run", "--channel", "x", "--timeout", "0"], "argument --timeout"),
        (["emulate", "--tcp", "70000"], "argument --tcp"),
        (["train", "--alpha", "1.0"], "alpha 1.0 outside [0, 1)"),
    ],
)
def test_bad_counts_and_rates_are_usage_errors(
    argv: list[str], what: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main([*argv, *(["--out", str(tmp_path / "r")] if argv[0] == "train" else [])]) == 2
    got = capsys.readouterr()
    assert what in got.err and got.out == ""
    assert not (tmp_path / "r").exists()


def test_a_missing_emulator_is_reported_before_anything_is_made(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(paths, "HOST_BUILD", tmp_path / "nothing")
    monkeypatch.setattr(paths, "BUILD_FROM_ENV", str(tmp_path))
    assert main(["train", "--steps", "1000", "--out", str(tmp_path / "r")]) == 1
    got = capsys.readouterr()
    assert got.out == "", "nothing printed before the refusal"
    assert "brick_emu is missing" in got.err and "--backend mirror" in got.err
    assert not (tmp_path / "r").exists()
    assert main(["emulate", "--duration", "1"]) == 1
    assert "brick_emu is missing" in capsys.readouterr().err


def test_a_missing_room_or_device_is_reported_before_anything_is_made(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["train", "--room", "nope", "--out", str(tmp_path / "r")]) == 1
    got = capsys.readouterr()
    assert "no room named 'nope'" in got.err and got.out == ""
    assert main(["train", "--room", str(tmp_path / "gone.toml"), "--out", str(tmp_path / "r")]) == 1
    assert "no such room file" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()
    assert main(["run", "--channel", str(tmp_path / "ttyUSB9"), "--fd", "--out", str(tmp_path / "r")]) == 1
    got = capsys.readouterr()
    assert f"{tmp_path / 'ttyUSB9'}: no such device" in got.err and "brickrl emulate" in got.err
    assert got.out == ""
    assert not (tmp_path / "r").exists()


def test_train_json_is_one_document_with_the_figures_and_paths(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["train", "--steps", "1000", *FAST, "--out", str(tmp_path), "--json"]) == 0
    got = capsys.readouterr()
    doc = json.loads(got.out)  # stdout holds the document and nothing else
    assert Path(doc["log"]).exists() and Path(doc["learning_curve"]).exists()
    assert doc["steps_total"] == 1000 and doc["steps_per_second"] > 0 and doc["train_seconds"] > 0
    final = next(k for k in doc["test"] if k.startswith("final table (step 1000)"))
    assert 0 <= doc["test"][final]["success_rate"] <= 1
    assert {"Braitenberg (crossed wiring)", "random", "final table, still learning"} <= set(doc["test"])
    assert doc["scores"]["final"] == doc["test"][final] and 0 <= doc["scores"]["random"]["success_rate"] <= 1
    assert doc["chosen"] is None and "kept" not in doc["scores"]  # no model selection unless asked
    assert doc["selection_cost"]["runs"] == doc["candidates"] * 100 and not doc["selection_cost"]["measured"]
    assert "training" in got.err, "the text went to stderr"


def test_inspect_diff_and_evaluate_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = str(ROOT / "tests" / "data" / "tony.qlog")
    assert main(["inspect", log, "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert (doc["n_states"], doc["n_actions"], len(doc["states"])) == (24, 9, 24)
    assert doc["states"][0]["greedy_name"] and len(doc["states"][0]["q"]) == 9
    steps = [r.step for r in read_log(log).records]
    assert main(["diff", f"{log}:{steps[0]}", f"{log}:{steps[-1]}", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["cells"] == 216 and d["cells_changed"] == len(d["changes"])
    assert main(["evaluate", log, "--room", "small", "--starts", "20", "--json"]) == 0
    e = json.loads(capsys.readouterr().out)
    assert e["file"] == log and e["room"] == "small" and e["starts"] == 20
    assert 0 <= e["frozen"]["success_rate"] <= 1 and "median_time" in e["braitenberg"]


def test_piped_output_keeps_long_paths_whole(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    deep = tmp_path / ("a-rather-long-folder-name-" * 4) / "runs"
    assert main(["train", "--steps", "500", *FAST, "--out", str(deep)]) == 0
    out = capsys.readouterr().out
    (log,) = deep.glob("small-*/tables.qlog")
    assert f"brickrl inspect {log}\n" in out, "the path cut or wrapped"
    copy = deep / "copy.qlog"
    shutil.copy(log, copy)
    assert main(["evaluate", str(copy), "--room", "small", "--starts", "10"]) == 0
    assert str(copy) in capsys.readouterr().out


def test_runs_started_in_the_same_second_get_their_own_folders_and_logs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    frozen = rundir.time.gmtime()
    monkeypatch.setattr(rundir.time, "gmtime", lambda *a: frozen)
    for _ in range(2):
        assert main(["train", "--steps", "1000", "--dump-every", "500", *FAST, "--out", str(tmp_path)]) == 0
    runs = sorted(tmp_path.glob("small-*"))
    assert len(runs) == 2
    for r in runs:
        assert r.name.endswith(tuple("0123456789abcdef")) and "Z-" in r.name  # UTC, then the unique part
        assert len(read_log(r / "tables.qlog").records) == 3  # two candidates and the final table: its own
    with pytest.raises(FileExistsError, match="not appending"):
        TableLog(runs[0] / "tables.qlog", create=True)


def test_plots_are_named_after_their_runs_and_show_unvisited_states(tmp_path: Path) -> None:
    from brickrl.tables.plots import _unvisited, title_of
    from brickrl.tables.snapshot import load

    for seed in ("1", "2"):
        argv = ["train", "--task", "cliff", "--mirror", "--episodes", "30", "--seed", seed, "--quiet"]
        main([*argv, "--out", str(tmp_path / "runs")])  # 1 when the greedy path misses the goal: too short
    logs = sorted((tmp_path / "runs").glob("cliff-*/tables.qlog"))
    for log in logs:
        assert main(["plot", str(log), "--out", str(tmp_path / "plots")]) == 0
    made = sorted(p.name for p in (tmp_path / "plots").iterdir())
    assert made == sorted(
        f"{log.parent.name}-{k}.png" for log in logs for k in ("heatmap", "policy", "while-training")
    )
    snap = load(str(logs[0]))
    never = _unvisited(snap)
    assert never[37:47].all() and not never[36], "the cliff's cells are never visited, the start is"
    title = title_of(snap, "Q-table")
    assert logs[0].parent.name in title and "alpha 128/256 = 0.50" in title and "qlearn" in title


def test_output_to_a_file_carries_no_progress_bar(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Without --quiet, to a pipe or file (pytest's capture is one): the
    lines, and no frozen last frame of a progress bar among them."""
    fast = [a for a in FAST if a != "--quiet"]
    assert main(["train", "--steps", "1000", *fast, "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "trained 1000 steps" in out and "final table (step 1000)" in out
    assert "/1000 steps" not in out, out  # the bar's "completed/total steps" column


def test_inspect_marks_rows_never_updated_and_says_when_there_are_no_visits(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    tony = tmp_path / "tony"
    argv = ["train", "--steps", "500", "--dump-every", "500", *FAST, "--out", str(tony), "--task", "tony"]
    assert main(argv) == 0
    (log,) = tony.glob("*/tables.qlog")
    capsys.readouterr()
    assert main(["inspect", str(log)]) == 0
    out = capsys.readouterr().out
    q = np.frombuffer(read_log(log).records[-1].table, dtype=np.int8).reshape(24, 9)
    zero = int((~q.any(axis=1)).sum())
    assert zero > 0 and out.count("- (never)") == zero + 1  # each such row, and the note
    assert f"{zero} rows still all 0, never updated" in out and "no visit counts" in out
    assert "(script)" not in out
    assert main(["inspect", str(log), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert sum(st["never_updated"] for st in doc["states"]) == zero
    # the reflex task's escape rows are the script's, said so, not "never updated"
    reflex = tmp_path / "reflex"
    assert main(["train", "--steps", "500", "--dump-every", "500", *FAST, "--out", str(reflex)]) == 0
    (log,) = reflex.glob("*/tables.qlog")
    capsys.readouterr()
    assert main(["inspect", str(log)]) == 0
    out = capsys.readouterr().out
    assert out.count("- (script)") == 21 + 1 and "- (never)" not in out
