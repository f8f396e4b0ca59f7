"""The core's number formats and constants, as the C headers define them.

tests/test_constants.py parses firmware/core/*.h and fails when a value
here drifts from the C side.
"""

from __future__ import annotations

from dataclasses import dataclass

# Update rules (qcore.h QC_*).
QLEARN = 0
SARSA = 1
SEED = 2
ALGO_NAMES = {QLEARN: "qlearn", SARSA: "sarsa", SEED: "seed"}

# Rounding of alpha * delta (qcore.h QC_ROUND_*).
ROUND_FLOOR = 0
ROUND_STOCHASTIC = 1
ROUND_HALF_UP = 2
ROUND_NAMES = {ROUND_FLOOR: "floor", ROUND_STOCHASTIC: "stochastic", ROUND_HALF_UP: "half-up"}
ALGOS_BY_NAME = {v: k for k, v in ALGO_NAMES.items()}
ROUNDINGS_BY_NAME = {v: k for k, v in ROUND_NAMES.items()}

GAMMA_ONE = 128  # gamma byte for 1.0 (gamma = byte / 128)
FRAC_BITS = 15  # fraction bits of alpha * delta
RNG_ZERO_SEED = 0x6D2B79F5  # qrng.h QRNG_ZERO_SEED

# Error codes (qcore.h QC_E_*).
OK = 0
E_NULL = 1
E_SHAPE = 2
E_STATE = 3
E_ACTION = 4
E_PARAM = 5
ERROR_NAMES = {
    OK: "ok",
    E_NULL: "null pointer",
    E_SHAPE: "bad table shape",
    E_STATE: "state index out of range",
    E_ACTION: "action index out of range",
    E_PARAM: "invalid parameter",
}

Q_MIN = -128
Q_MAX = 127


class CoreError(ValueError):
    """A call the core refused; .code is the core's error code."""

    def __init__(self, code: int, what: str = "") -> None:
        self.code = code
        msg = ERROR_NAMES.get(code, f"error {code}")
        super().__init__(f"{what}: {msg}" if what else msg)


def alpha_byte(alpha: float) -> int:
    """Learning rate -> byte (alpha = byte / 256), rounded to nearest."""
    if not 0.0 <= alpha < 1.0:
        raise ValueError(f"alpha {alpha} outside [0, 1)")
    return min(255, round(alpha * 256))


def epsilon_byte(epsilon: float) -> int:
    """Exploration rate -> byte (epsilon = byte / 256)."""
    if not 0.0 <= epsilon < 1.0:
        raise ValueError(f"epsilon {epsilon} outside [0, 1)")
    return min(255, round(epsilon * 256))


def gamma_byte(gamma: float) -> int:
    """Discount -> byte (gamma = byte / 128, at most 1.0)."""
    if not 0.0 <= gamma <= 1.0:
        raise ValueError(f"gamma {gamma} outside [0, 1]")
    return round(gamma * GAMMA_ONE)


@dataclass(frozen=True)
class Params:
    """The core's parameters, as the bytes the brick stores."""

    algo: int = QLEARN
    rounding: int = ROUND_STOCHASTIC  # unbiased: closest to float (bench/results/core.md)
    alpha: int = 115  # 0.449, the seed's LEARN_RATE 0.45
    gamma: int = GAMMA_ONE
    epsilon: int = 38  # 0.148, the seed's RANDOM_EXPLORATION 0.15
    seed: int = 1

    def check(self) -> int:
        """The core's own validation: an error code, 0 when valid."""
        if not (0 <= self.algo < len(ALGO_NAMES)) or not (0 <= self.rounding < len(ROUND_NAMES)):
            return E_PARAM
        if not (0 <= self.alpha <= 255 and 0 <= self.epsilon <= 255 and 0 <= self.gamma <= GAMMA_ONE):
            return E_PARAM
        if not 0 <= self.seed <= 0xFFFFFFFF:
            return E_PARAM
        return OK

    def as_dict(self) -> dict[str, int]:
        """The bytes by name, as table files and logs record them."""
        return {
            "algo": self.algo,
            "rounding": self.rounding,
            "alpha": self.alpha,
            "gamma": self.gamma,
            "epsilon": self.epsilon,
            "seed": self.seed,
        }

    @classmethod
    def from_rates(
        cls, algo: str, rounding: str, alpha: float, gamma: float, epsilon: float, seed: int
    ) -> Params:
        """From names and real rates, as a user types them."""
        return cls(
            ALGOS_BY_NAME[algo],
            ROUNDINGS_BY_NAME[rounding],
            alpha_byte(alpha),
            gamma_byte(gamma),
            epsilon_byte(epsilon),
            seed,
        )

    def describe(self) -> str:
        return (
            f"{ALGO_NAMES.get(self.algo, self.algo)} alpha={self.alpha}/256 "
            f"gamma={self.gamma}/128 epsilon={self.epsilon}/256 "
            f"rounding={ROUND_NAMES.get(self.rounding, self.rounding)} seed={self.seed}"
        )
