"""The application loop (firmware/app/tony_app.c) replayed in Python on
recorded sensor readings, printing the same golden trace as tony_trace."""

from __future__ import annotations

import binascii
from collections.abc import Iterable

from brickrl.core import fixedpoint as fp
from brickrl.core.mirror import QCore
from brickrl.tasks.tony import ACTIONS, STATES, Sense, TonyTask

# tony_app.h
APP_ALPHA = 115
APP_EPSILON = 38
APP_TOLERANCE = 3
APP_PERIOD_MS = 100


def app_params(seed: int) -> fp.Params:
    return fp.Params(fp.QLEARN, fp.ROUND_STOCHASTIC, APP_ALPHA, fp.GAMMA_ONE, APP_EPSILON, seed)


def parse_readings(text: str) -> list[Sense]:
    out = []
    for line in text.splitlines():
        w = line.split()
        if len(w) == 4 and all(x.isdigit() for x in w):
            left, right, f, b = (int(x) for x in w)
            out.append(Sense(min(left, 100), min(right, 100), f != 0, b != 0))
    return out


def replay(readings: Iterable[Sense], seed: int = 1) -> str:
    core = QCore(STATES, ACTIONS, app_params(seed))
    task = TonyTask(APP_TOLERANCE)
    lines = []
    for step, sense in enumerate(readings):
        state, reward = task.observe(sense)
        out = core.step(state, reward)
        assert out is not None
        action, explored = out
        task.act(action)
        t = step * APP_PERIOD_MS  # shown before the loop waits
        kind = "explore" if explored else "greedy"
        lines.append(f"step {step} t {t} state {state} action {action} reward {reward} {kind}")
    table = core.table_bytes()
    lines.append(f"table {binascii.crc_hqx(table, 0xFFFF):04x} {table.hex()}")
    return "\n".join(lines) + "\n"
