"""The documented experiments (experiments/) still stand on the benchmark
they question: their imports resolve and they name the runs they reuse.
(Running one takes minutes; `python -m experiments.cliff_int8` does.)"""

from __future__ import annotations

import importlib
import inspect


def test_the_cliff_experiment_reuses_the_benchmarks_runs() -> None:
    exp = importlib.import_module("experiments.cliff_int8")
    bench = importlib.import_module("bench.cliff_gym")
    assert exp.batch_runs is bench.batch_runs
    assert {"floor_alpha", "sarsa_gap", "main"} <= set(vars(exp))
    # the benchmark no longer carries the investigation
    assert not {"floor_alpha", "sarsa_gap", "Probe"} & set(vars(bench))
    assert "experiments" in inspect.getsource(bench.main)
