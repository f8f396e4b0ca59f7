"""Discrete Dynamic Movement Primitives (Ijspeert, Nakanishi, Hoffmann, Pastor, Schaal 2013).

    tau * dz = alpha_z * (beta_z * (g - y) - z) + f(x)     the second-order system
    tau * dy = z
    tau * dx = -alpha_x * x                                the phase: x = exp(-alpha_x t / tau)
    f(x) = (sum_i psi_i(x) w_i / sum_i psi_i(x)) * x * (g - y0)      the trajectory modulation
    psi_i(x) = exp(-h_i * (x - c_i)**2)

alpha_z = 25 and beta_z = alpha_z / 4 make the system critically damped; alpha_x = 2 leaves
x = exp(-2) = 0.135 at t = tau, so the kernels, spread evenly in time over [0, tau], still act at
the end of the demonstration and f fades out after it. Scaling f by (g - y0) makes a new goal
stretch the demonstrated shape instead of bending it. Learning w is one linear least-squares
regression of the demonstration's forcing term on the normalised kernels.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class DMPConfig:
    n_kernels: int = 20
    alpha_z: float = 25.0
    beta_z: float = 25.0 / 4.0
    alpha_x: float = 2.0

    @property
    def centres(self) -> FloatArray:
        """Kernel centres in phase, evenly spaced in time over [0, tau]."""
        return np.exp(-self.alpha_x * np.linspace(0.0, 1.0, self.n_kernels))

    @property
    def widths(self) -> FloatArray:
        """h_i = 2 / (c_{i+1} - c_i)^2: neighbouring kernels cross near exp(-0.5)."""
        c = self.centres
        d = np.diff(c)
        h = 2.0 / np.append(d, d[-1]) ** 2 if self.n_kernels > 1 else np.array([1.0])
        return h

    def phase(self, t: FloatArray, tau: float) -> FloatArray:
        return np.exp(-self.alpha_x * np.asarray(t, dtype=np.float64) / tau)

    def basis(self, x: FloatArray) -> FloatArray:
        """Normalised kernels times the phase: shape (len(x), n_kernels); f = basis @ w * (g - y0)."""
        x = np.asarray(x, dtype=np.float64)[:, None]
        psi = np.exp(-self.widths * (x - self.centres) ** 2)
        return psi / psi.sum(axis=1, keepdims=True) * x


@dataclass(frozen=True)
class Trajectory:
    t: FloatArray
    y: FloatArray
    dy: FloatArray
    ddy: FloatArray


def amplitude(g: float | FloatArray, y0: float) -> float | FloatArray:
    """g - y0, kept away from zero so a primitive whose goal is its start still has a shape."""
    a = np.asarray(g, dtype=np.float64) - y0
    safe = np.where(np.abs(a) < 1e-9, 1e-9, a)
    return float(safe) if safe.ndim == 0 else safe


@dataclass(frozen=True)
class DMP:
    y0: float
    g: float
    w: FloatArray
    tau: float
    config: DMPConfig = field(default_factory=DMPConfig)

    def with_goal(self, g: float) -> DMP:
        return replace(self, g=float(g))

    def with_duration(self, tau: float) -> DMP:
        return replace(self, tau=float(tau))

    def rollout(self, dt: float = 0.01, duration: float | None = None) -> Trajectory:
        """Integrate from rest at y0 for `duration` (default tau) seconds."""
        n = round((self.tau if duration is None else duration) / dt)
        y, dy, ddy = integrate(self.config, self.y0, np.array([self.g]), self.w[None, :], self.tau, dt, n)
        return Trajectory(np.arange(n + 1) * dt, y[0], dy[0], ddy[0])


def integrate(
    config: DMPConfig, y0: float, g: FloatArray, w: FloatArray, tau: float, dt: float, n_steps: int
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Many primitives at once: g (B,), w (B, n_kernels) -> y, dy, ddy each (B, n_steps + 1).

    Semi-implicit Euler (velocity first, then position with the new velocity): stable for the
    stiff alpha_z = 25 at the 10 ms steps a brick runs, where explicit Euler rings.
    """
    g = np.asarray(g, dtype=np.float64)
    b = g.shape[0]
    fx = config.basis(config.phase(np.arange(n_steps + 1) * dt, tau))  # (T, K)
    forcing = (w @ fx.T) * np.asarray(amplitude(g, y0))[:, None]  # (B, T)
    y = np.empty((b, n_steps + 1))
    dy = np.empty_like(y)
    ddy = np.empty_like(y)
    yk = np.full(b, float(y0))
    zk = np.zeros(b)
    az, bz = config.alpha_z, config.beta_z
    for k in range(n_steps + 1):
        dz = (az * (bz * (g - yk) - zk) + forcing[:, k]) / tau
        y[:, k], dy[:, k], ddy[:, k] = yk, zk / tau, dz / tau
        zk = zk + dz * dt
        yk = yk + zk / tau * dt
    return y, dy, ddy


def forcing_target(
    config: DMPConfig, y: FloatArray, dy: FloatArray, ddy: FloatArray, g: float, tau: float
) -> FloatArray:
    """The forcing term that makes the system follow (y, dy, ddy) exactly."""
    z = tau * dy
    return tau * tau * ddy - config.alpha_z * (config.beta_z * (g - y) - z)


def fit(
    t: FloatArray,
    y: FloatArray,
    config: DMPConfig | None = None,
    dy: FloatArray | None = None,
    ddy: FloatArray | None = None,
    g: float | None = None,
    ridge: float = 1e-10,
) -> DMP:
    """Learn w from one demonstration by regression; y0 is its first sample, g its last unless given.

    Velocities and accelerations are differentiated from y when not given. The ridge term only
    keeps the normal equations solvable when kernels see no samples; it is scaled to the data.
    """
    config = config or DMPConfig()
    t = np.asarray(t, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    tau = float(t[-1] - t[0])
    dy = np.gradient(y, t) if dy is None else np.asarray(dy, dtype=np.float64)
    ddy = np.gradient(dy, t) if ddy is None else np.asarray(ddy, dtype=np.float64)
    y0 = float(y[0])
    g = float(y[-1]) if g is None else float(g)
    target = forcing_target(config, y, dy, ddy, g, tau) / amplitude(g, y0)
    a = config.basis(config.phase(t - t[0], tau))
    ata = a.T @ a
    lam = ridge * np.trace(ata) / config.n_kernels
    w = np.linalg.solve(ata + lam * np.eye(config.n_kernels), a.T @ target)
    return DMP(y0=y0, g=g, w=w, tau=tau, config=config)


def fit_error(dmp: DMP, t: FloatArray, y: FloatArray) -> tuple[float, float]:
    """(RMS, max) of reproduction minus demonstration at the demonstration's samples."""
    dt = float(np.median(np.diff(t)))
    rep = dmp.rollout(dt=dt, duration=float(t[-1] - t[0]))
    n = min(len(rep.y), len(y))
    e = rep.y[:n] - np.asarray(y)[:n]
    return float(np.sqrt(np.mean(e * e))), float(np.max(np.abs(e)))
