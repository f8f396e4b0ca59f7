"""The light-seeker tasks a brick can run, by name and by the id the DBC's
SetParams carries: the seed's own Tony Tank task (the reference, kept as
the lecture defines it) and the improved seeker (brickrl.tasks.seek)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from brickrl.core import fixedpoint as fp
from brickrl.tasks import reflex, seek, tony
from brickrl.tasks.tony_vec import VecTonyTask

# `brickrl train`'s light-room rates (cli/main.py): alpha 0.45, gamma 0.9, epsilon 0.15.
LIGHT_DEFAULTS = fp.Params.from_rates("qlearn", "stochastic", 0.45, 0.9, 0.15, 1)


@dataclass(frozen=True)
class TaskSpec:
    name: str
    id: int  # SetParams.task, firmware TONY_TASK_* / tony_app
    n_states: int
    n_actions: int
    vec: Callable[[int, int], Any]  # (robots, tolerance) -> a vectorised task
    state_name: Callable[[int], str]
    summary: str
    # the rates after so many training steps: the brick's own schedule (the
    # reflex task's; the others keep what SetParams gave)
    rates_after: Callable[[fp.Params, int], fp.Params] = lambda p, _steps: p


def _seek_state_name(state: int) -> str:
    rel_lvl, rest = divmod(state, 8)
    rel, lvl = divmod(rel_lvl, 3)
    return " ".join(
        (
            tony.LIGHT_NAMES[rel],
            seek.LEVEL_NAMES[lvl],
            "front-hit" if rest & 4 else "front-free",
            "rear-hit" if rest & 2 else "rear-free",
            "repeat" if rest & 1 else "no-repeat",
        )
    )


TASKS: dict[str, TaskSpec] = {
    "tony": TaskSpec(
        "tony",
        0,
        tony.STATES,
        tony.ACTIONS,
        VecTonyTask,
        tony.state_name,
        "the seed's Tony Tank: 24 states, reward = light change, -2 touch, -3 long repeat",
    ),
    "seeker": TaskSpec(
        "seeker",
        1,
        seek.STATES,
        seek.ACTIONS,
        seek.VecSeekTask,
        _seek_state_name,
        "72 states (light relation x brightness level x touch x repeat), reward = light change - 2 a step",
    ),
    "reflex": TaskSpec(
        "reflex",
        2,
        reflex.STATES,
        reflex.ACTIONS,
        reflex.VecReflexTask,
        reflex.state_name,
        "24 states, 3 of them learned (the light relation), a scripted escape from bumps, reward = light "
        "change - 2 a step + 3 driving straight on, epsilon and alpha falling on the brick",
        reflex.rates_after,
    ),
}
REFLEX_ID = TASKS["reflex"].id
TASKS_BY_ID = {t.id: t for t in TASKS.values()}
# A shape names a task only where no record or brick says which: the reflex
# task's table has the seed's shape, and the seed's task is kept for it.
TASKS_BY_SHAPE: dict[tuple[int, int], TaskSpec] = {}
for _t in TASKS.values():
    TASKS_BY_SHAPE.setdefault((_t.n_states, _t.n_actions), _t)


def task_named(name: str) -> TaskSpec:
    try:
        return TASKS[name]
    except KeyError:
        raise ValueError(f"no task named {name!r}; tasks: {', '.join(TASKS)}") from None


def task_for(n_states: int, n_actions: int, task_id: object, where: str = "table") -> TaskSpec:
    """The task a table or brick says it has (a record's params, a Pong),
    checked against its shape; by shape alone where it says none."""
    if task_id is None:
        return task_for_shape(n_states, n_actions, where)
    spec = TASKS_BY_ID.get(task_id) if isinstance(task_id, int) else None
    if spec is None:
        known = ", ".join(f"{t.id} {t.name}" for t in TASKS.values())
        raise ValueError(f"{where}: task {task_id!r} is none of {known}")
    if (spec.n_states, spec.n_actions) != (n_states, n_actions):
        shape = f"{spec.n_states}x{spec.n_actions}"
        raise ValueError(f"{where}: a {n_states}x{n_actions} table is not the {spec.name} task's {shape}")
    return spec


def task_for_shape(n_states: int, n_actions: int, where: str = "table") -> TaskSpec:
    try:
        return TASKS_BY_SHAPE[(n_states, n_actions)]
    except KeyError:
        shapes = ", ".join(f"{t.name} {t.n_states}x{t.n_actions}" for t in TASKS.values())
        raise ValueError(
            f"{where}: a {n_states}x{n_actions} table fits no light-seeker task ({shapes})"
        ) from None
