"""The CLI's arguments taken together: upper bounds, and bounds that join two
arguments. Each argument's own type and sign are argparse's (cli.args: a
usage error, exit 2); these are refused with exit 1 before anything is
created."""

from __future__ import annotations

from typing import Any

from brickrl.tables.validate import InputError, Plain
from brickrl.training.selection import VALIDATION_STARTS  # the candidates are scored on these too

SEED_MAX = 0xFFFFFFFF
MAX_STEPS = 2**31 - 1  # the brick counts steps in 32 bits
MAX_STARTS = 100_000  # evaluation starts: one vectorised run holds them all in memory
MAX_CURVE_SEEDS = 1_000
MAX_CANDIDATES = 10_000  # --steps / --dump-every: every candidate is kept in memory and scored
MAX_EPISODES = 10_000_000
MAX_ROBOTS = 2_000_000  # the default run scores 17 x 60 x 200 = 204,000


def check_args(args: Any) -> None:
    """InputError for the first argument out of its documented range."""

    def get(name: str) -> Any:
        return getattr(args, name, None)

    def bound(name: str, lo: int, hi: int) -> None:
        v = get(name)
        if v is not None and not lo <= v <= hi:
            raise InputError("--" + name.replace("_", "-"), v, f"whole numbers {lo}..{hi}")

    bound("steps", 1, MAX_STEPS)
    bound("starts", 1, MAX_STARTS)
    bound("eval_starts", 1, MAX_STARTS)
    bound("curve_seeds", 0, MAX_CURVE_SEEDS)
    bound("episodes", 1, MAX_EPISODES)
    bound("log_every", 1, MAX_EPISODES)
    bound("seed", 0, SEED_MAX)
    if get("cmd") == "train" and get("task") != "cliff":
        steps, every = get("steps"), get("dump_every")
        if isinstance(steps, int) and isinstance(every, int) and every > 0:
            bound("dump_every", 1, steps)
            if steps // every > MAX_CANDIDATES:
                raise InputError(
                    "--steps / --dump-every",
                    f"{steps // every} candidates",
                    f"1..{MAX_CANDIDATES} candidates",
                )
            # every candidate of every seed is scored at once, one simulated robot per start
            starts = max(get("eval_starts") or 0, VALIDATION_STARTS)
            robots = (1 + (get("curve_seeds") or 0)) * (steps // every) * starts
            if robots > MAX_ROBOTS:
                raise InputError(
                    "(1 + --curve-seeds) x (--steps / --dump-every) x --eval-starts",
                    Plain(f"{robots:,} robots"),
                    f"at most {MAX_ROBOTS:,} scored at once",
                )
        seed, more = get("seed"), get("curve_seeds")
        if isinstance(seed, int) and isinstance(more, int) and seed + more > SEED_MAX:
            # the spread's seeds are seed+1 .. seed+curve_seeds, each a brick seed
            raise InputError("--seed + --curve-seeds", seed + more, f"at most {SEED_MAX}")
