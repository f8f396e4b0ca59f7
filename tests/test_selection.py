"""Held-out evaluation and model selection: many tables scored at once get
the scores each gets alone, the kept table is chosen on validation starts
only, the curve's numbers are `brickrl evaluate`'s, and a short training
in the small room reaches the bar on most seeds."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from brickrl.cli.main import main
from brickrl.core import fixedpoint as fp
from brickrl.tasks.registry import TASKS
from brickrl.training import evaluation as ev
from brickrl.training import selection
from brickrl.training.study import study
from brickrl_sim.lightroom import load_room

# the module's runs trained once, on one worker (pytest-xdist --dist loadgroup)
pytestmark = pytest.mark.xdist_group("selection")

PARAMS = fp.Params(fp.QLEARN, fp.ROUND_STOCHASTIC, 115, 115, 38, 3)


@pytest.fixture(scope="module")
def small_runs() -> list:
    room = load_room("small")
    return study(TASKS["tony"], PARAMS, room, range(1, 7), 4000, 500, world_seed=1, test_starts=100)


def test_tables_scored_together_score_as_they_do_alone(small_runs) -> None:  # type: ignore[no-untyped-def]
    room = load_room("small")
    tables = small_runs[0].tables[[1, 4, 7]]
    together = ev.greedy_scores(tables, TASKS["tony"], room, 40, 77)
    alone = [ev.greedy_scores(t, TASKS["tony"], room, 40, 77)[0] for t in tables]
    assert together == alone
    learning = ev.learning_scores(tables, TASKS["tony"], PARAMS, room, 20, 77)
    assert learning[1] == ev.learning_scores(tables[1:2], TASKS["tony"], PARAMS, room, 20, 77)[0]


def test_choose_refuses_the_test_starts(small_runs) -> None:  # type: ignore[no-untyped-def]
    r = small_runs[0]
    with pytest.raises(ValueError, match="test starts"):
        selection.choose(r.tables, r.steps, TASKS["tony"], load_room("small"), seed=ev.TEST_SEED)


def _train(tmp: Path, name: str) -> tuple[dict, Path]:
    out = tmp / name
    argv = ["train", "--backend", "mirror", "--room", "small", "--steps", "3000", "--dump-every", "500"]
    argv += [
        "--curve-seeds",
        "0",
        "--eval-starts",
        "40",
        "--seed",
        "4",
        "--out",
        str(out),
        "--quiet",
        "--select",
    ]
    assert main(argv) == 0
    run = next(out.iterdir())
    return json.loads((run / "evaluation.json").read_text()), run / "tables.qlog"


def test_the_kept_table_never_depends_on_the_test_starts(tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    seen: list[int] = []
    real = ev.run_starts

    def spy(brain, room, starts, seed, copies=1):  # type: ignore[no-untyped-def]
        seen.append(seed)
        return real(brain, room, starts, seed, copies)

    monkeypatch.setattr(ev, "run_starts", spy)
    real_choose = selection.choose

    def watched_choose(*a, **k):  # type: ignore[no-untyped-def]
        before = len(seen)
        c = real_choose(*a, **k)
        assert set(seen[before:]) == {ev.VALIDATION_SEED}, "selection looked at other starts"
        return c

    monkeypatch.setattr("brickrl.training.light.choose", watched_choose)
    a, _ = _train(tmp_path, "a")
    assert ev.TEST_SEED in seen
    # other test starts: other test figures, the same kept table
    monkeypatch.setattr(ev, "TEST_SEED", 6001)
    b, _ = _train(tmp_path, "b")
    assert a["chosen"] == b["chosen"]
    assert a["curve"] != b["curve"]


def test_the_curve_numbers_are_brickrl_evaluates(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    rep, log = _train(tmp_path, "c")
    assert (log.parent / "learning-curve.png").stat().st_size > 20_000
    kept = rep["kept_curve"][-1]
    assert kept == rep["curve"][rep["chosen"]["index"]]
    capsys.readouterr()
    assert main(["evaluate", str(log), "--room", "small", "--starts", "40", "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert got["frozen"] == kept
    assert got["braitenberg"] == rep["baselines"]["Braitenberg"]
    assert got["tabula_rasa"] == rep["tabula_rasa"]


def test_short_training_in_the_small_room_reaches_the_bar_on_most_seeds(small_runs) -> None:  # type: ignore[no-untyped-def]
    room = load_room("small")
    brait = ev.baseline_scores(room, 100, ev.TEST_SEED)["Braitenberg"].success_rate
    kept = np.array([r.chosen.success_rate for r in small_runs])
    assert (kept >= 0.9 * brait).sum() >= 5, f"kept {kept} vs Braitenberg {brait}"


def test_a_kept_table_scores_the_same_through_the_c_brick_in_greedy_mode(small_runs) -> None:  # type: ignore[no-untyped-def]
    """The mirror's frozen evaluation is the brick's greedy mode: the C apps
    given the kept table and switched to greedy drive the same robots to
    the same score."""
    from brickrl.tasks.brains import CBrain

    room = load_room("small")
    kept = small_runs[1].tables[small_runs[1].choice.index]
    starts = 60
    brain = CBrain(starts, PARAMS, np.arange(starts) + 1, TASKS["tony"])
    for i in range(starts):
        brain.load(i, kept.tobytes(), greedy=True)
    via_c = ev.run_starts(brain, room, starts, ev.TEST_SEED)[0]
    assert via_c == ev.greedy_scores(kept, TASKS["tony"], room, starts, ev.TEST_SEED)[0]
    assert all(brain.table(i) == kept.tobytes() for i in range(starts))  # greedy: nothing learned
