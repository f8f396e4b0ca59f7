"""The Python side's copies of the core's constants must match the headers."""

from __future__ import annotations

import re

from brickrl.core import fixedpoint as fp
from brickrl.paths import FIRMWARE
from brickrl.tasks import app_loop as trace
from brickrl.tasks import tony


def defines(header: str) -> dict[str, int]:
    text = (FIRMWARE / header).read_text()
    out = {}
    for name, value in re.findall(r"^#define\s+(\w+)\s+\(?(-?(?:0x[0-9A-Fa-f]+|\d+))[uUlL]*\)?", text, re.M):
        out[name] = int(value, 0)
    return out


def test_core_constants_match_qcore_h() -> None:
    d = defines("core/qcore.h") | defines("core/qrng.h")
    expected = {
        "QC_QLEARN": fp.QLEARN,
        "QC_SARSA": fp.SARSA,
        "QC_SEED": fp.SEED,
        "QC_ALGO_COUNT": len(fp.ALGO_NAMES),
        "QC_ROUND_FLOOR": fp.ROUND_FLOOR,
        "QC_ROUND_STOCHASTIC": fp.ROUND_STOCHASTIC,
        "QC_ROUND_HALF_UP": fp.ROUND_HALF_UP,
        "QC_ROUND_COUNT": len(fp.ROUND_NAMES),
        "QC_GAMMA_ONE": fp.GAMMA_ONE,
        "QC_OK": fp.OK,
        "QC_E_NULL": fp.E_NULL,
        "QC_E_SHAPE": fp.E_SHAPE,
        "QC_E_STATE": fp.E_STATE,
        "QC_E_ACTION": fp.E_ACTION,
        "QC_E_PARAM": fp.E_PARAM,
        "QRNG_ZERO_SEED": fp.RNG_ZERO_SEED,
    }
    assert {k: d[k] for k in expected} == expected
    assert defines("core/qcore.c")["FRAC_BITS"] == fp.FRAC_BITS


def test_task_constants_match_tony_h() -> None:
    d = defines("core/tony.h") | defines("app/tony_app.h")
    expected = {
        "TONY_STATES": tony.STATES,
        "TONY_ACTIONS": tony.ACTIONS,
        "TONY_LIGHT_LEFT": tony.LIGHT_LEFT,
        "TONY_LIGHT_RIGHT": tony.LIGHT_RIGHT,
        "TONY_LIGHT_EQUAL": tony.LIGHT_EQUAL,
        "TONY_FWD": tony.FWD,
        "TONY_BWD": tony.BWD,
        "TONY_STOP": tony.STOP,
        "TONY_REPEAT_LIMIT": tony.REPEAT_LIMIT,
        "TONY_R_COLLISION": tony.R_COLLISION,
        "TONY_R_REPEAT": tony.R_REPEAT,
        "TONY_REWARD_SCALE": tony.REWARD_SCALE,
        "TONY_APP_ALPHA": trace.APP_ALPHA,
        "TONY_APP_EPSILON": trace.APP_EPSILON,
        "TONY_APP_TOLERANCE": trace.APP_TOLERANCE,
        "TONY_APP_PERIOD_MS": trace.APP_PERIOD_MS,
    }
    assert {k: d[k] for k in expected} == expected


def test_seeker_constants_match_seek_h() -> None:
    from brickrl.tasks import seek
    from brickrl.tasks.registry import TASKS

    d = defines("core/seek.h") | defines("core/tony.h")
    expected = {
        "SEEK_STATES": seek.STATES,
        "SEEK_ACTIONS": seek.ACTIONS,
        "SEEK_LEVELS": len(seek.LEVEL_NAMES),
        "SEEK_LEVEL_MID": seek.LEVELS[0],
        "SEEK_LEVEL_BRIGHT": seek.LEVELS[1],
        "SEEK_R_STEP": seek.R_STEP,
        "SEEK_R_COLLISION": seek.R_COLLISION,
        "SEEK_REWARD_SCALE": seek.REWARD_SCALE,
        "TONY_TASK_TONY": TASKS["tony"].id,
        "TONY_TASK_SEEK": TASKS["seeker"].id,
        "TONY_TASK_COUNT": len(TASKS),
    }
    assert {k: d[k] for k in expected} == expected


def test_reflex_constants_match_tony_h_and_tony_app_h() -> None:
    from brickrl.tasks import reflex, seek
    from brickrl.tasks.registry import TASKS

    d = defines("core/tony.h") | defines("core/seek.h") | defines("app/tony_app.h")
    expected = {
        "TONY_TASK_REFLEX": TASKS["reflex"].id,
        "REFLEX_ESCAPE": reflex.ESCAPE,
        "REFLEX_TURN": reflex.TURN,
        "REFLEX_R_FORWARD": reflex.R_FORWARD,
        "REFLEX_EVERY_MASK": reflex.EVERY_MASK,
        "REFLEX_ALPHA_END": reflex.ALPHA_END,
        # the C task reuses the seeker's step and touch terms and the seed's light scale
        "SEEK_R_STEP": reflex.R_STEP,
        "SEEK_R_COLLISION": reflex.R_TOUCH,
        "TONY_REWARD_SCALE": reflex.LIGHT_SCALE,
    }
    assert {k: d[k] for k in expected} == expected
    assert seek.R_STEP == reflex.R_STEP
