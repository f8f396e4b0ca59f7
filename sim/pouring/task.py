"""One pour: an angle trajectory in, the mass on the scale out; many pours at once.

The episode: the given angles, one every dt (the primitive's own time), then a fixed righting
motion back to upright at `return_rate`, then `settle` seconds for the liquid in flight to land.
Liquid leaving the lip reaches the scale's pan `fall` seconds later, fall = sqrt(2 drop / g).
The scale reports the landed mass plus Gaussian noise (`noise`, kg, one draw per reading from
the caller's generator), rounded to its resolution.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from .container import Container, G

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Scale:
    noise: float = 0.0  # kg, standard deviation of one reading
    resolution: float = 1e-4  # kg (0.1 g)

    def read(self, mass: FloatArray, rng: np.random.Generator | None) -> FloatArray:
        m = np.asarray(mass, dtype=np.float64)
        if self.noise > 0.0:
            if rng is None:
                raise ValueError("a noisy scale needs a generator")
            m = m + rng.normal(0.0, self.noise, size=m.shape)
        return np.round(m / self.resolution) * self.resolution if self.resolution > 0 else m


@dataclass(frozen=True)
class PourConfig:
    container: Container = field(default_factory=Container)
    fill: float = 0.4  # kg of water in the container at the start
    density: float = 1000.0  # kg/m^3
    dt: float = 0.01  # s
    drop: float = 0.2  # m, lip to pan
    return_rate: float = 2.0  # rad/s
    settle: float = 0.5  # s
    scale: Scale = field(default_factory=Scale)

    @property
    def fall_steps(self) -> int:
        return round(np.sqrt(2.0 * self.drop / G) / self.dt)


@dataclass(frozen=True)
class PourResult:
    t: FloatArray  # (T,)
    angle: FloatArray  # (B, T) the whole episode, righting motion included
    landed: FloatArray  # (B, T) kg on the pan
    poured: FloatArray  # (B,) kg that left the container, all landed by the end
    reading: FloatArray  # (B,) the scale's final reading


def episode_angles(angles: FloatArray, config: PourConfig) -> FloatArray:
    """The commanded angles followed by the righting motion and the settling time."""
    a = np.atleast_2d(np.asarray(angles, dtype=np.float64))
    a = np.clip(a, 0.0, config.container.theta_max)
    drop = config.return_rate * config.dt
    n_back = int(np.ceil(a[:, -1].max() / drop)) + 1
    back = np.maximum(a[:, -1:] - drop * np.arange(1, n_back + 1), 0.0)
    settle = np.zeros((a.shape[0], max(round(config.settle / config.dt), config.fall_steps + 1)))
    return np.concatenate([a, back, settle], axis=1)


def pour(
    angles: FloatArray, config: PourConfig | None = None, rng: np.random.Generator | None = None
) -> PourResult:
    """Pour along angles (B, T) or (T,), sampled every config.dt."""
    config = config or PourConfig()
    ang = episode_angles(angles, config)
    b, n = ang.shape
    vol = np.full(b, config.fill / config.density)
    v0 = vol.copy()
    out = np.empty((b, n))
    for k in range(n):
        vol = config.container.step(vol, ang[:, k], config.dt)
        out[:, k] = (v0 - vol) * config.density
    f = config.fall_steps
    landed = np.concatenate([np.zeros((b, f)), out[:, : n - f]], axis=1) if f else out
    poured = out[:, -1]
    return PourResult(np.arange(n) * config.dt, ang, landed, poured, config.scale.read(landed[:, -1], rng))


@dataclass(frozen=True)
class PouringTask:
    """Pour `target` kg: the return is minus the squared relative error of the scale's reading."""

    target: float = 0.2
    config: PourConfig = field(default_factory=PourConfig)

    def rollout(self, angles: FloatArray, rng: np.random.Generator | None = None) -> PourResult:
        return pour(angles, self.config, rng)

    def returns(self, reading: FloatArray) -> FloatArray:
        e = (np.asarray(reading) - self.target) / self.target
        return -(e * e)

    def within(self, poured: FloatArray, tol: float = 0.01) -> npt.NDArray[np.bool_]:
        return np.abs(np.asarray(poured) - self.target) <= tol * self.target
