"""A DMP in integers, as a brick would play one back: 16-bit words stored, 32-bit state.

What is stored (`FixedDMP.words()`, all int16/uint16): y0 and g in Q(pos_shift), the weights
with one shared exponent (w_q = round(w * 2^w_shift)), kernel centres in Q15, widths with their
own shift, and the playback constants for one (dt, tau): the step dt/tau as a 16-bit mantissa
with a shift, the phase's decay per step exp(-alpha_x dt/tau) in Q30 (two words).

Per step, in integers only (products of 32-bit and 16-bit values kept in 64 bits, the C
`int64_t` that gcc gives the H8/300 and ARM; every shift rounds half up):
    x      Q30 phase, x <- x * decay                   (the exact exponential, no Euler drift)
    psi_i  = EXP[u] with u = h_i (x - c_i)^2, read from a 257-entry Q15 table of exp(-u),
             u in [0, 8) in steps of 1/32, linearly interpolated; u >= 8 gives 0
    f      = (sum psi_i w_i / sum psi_i) * x * (g - y0)   one division per step; where every
             psi_i is 0 (x past the last centre), the nearest kernel's weight, as the float limit
    z, y   Q(pos_shift + 8) state, the same semi-implicit Euler step as the float form
The float form (dmp.integrate) is the reference; `error` measures the difference.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .dmp import DMP, amplitude

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]

EXP_STEP_BITS = 5  # table step 1/32 in u
EXP_TABLE = np.round(32767 * np.exp(-np.arange(257) / 2**EXP_STEP_BITS)).astype(np.int64)
STATE_EXTRA = 8  # state fraction bits beyond the stored positions'
COEF_BITS = 8  # alpha_z and alpha_z * beta_z in Q8


def _rshift(v: IntArray | int, s: int) -> IntArray:
    """Arithmetic right shift, rounding half up (s >= 1)."""
    return (np.asarray(v, dtype=np.int64) + (1 << (s - 1))) >> s


def _shift_for(max_abs: float, limit: int) -> int:
    """The most fraction bits s that keep max_abs * 2^s below limit."""
    s = 0
    while max_abs * 2.0 ** (s + 1) < limit and s < 30:
        s += 1
    while s > -15 and max_abs * 2.0**s >= limit:
        s -= 1
    return s


@dataclass(frozen=True)
class FixedDMP:
    pos_shift: int
    y0: int
    g: int
    w_shift: int
    w: IntArray
    centres: IntArray  # Q15
    h_shift: int
    widths: IntArray
    alpha_z: int  # Q8
    alpha_beta: int  # Q8
    dt_tau: int  # mantissa, dt / tau = dt_tau / 2^dt_shift
    dt_shift: int
    decay: int  # Q30

    def words(self) -> npt.NDArray[np.int16]:
        """The upload image: every stored value as 16-bit words (decay as two)."""
        head = [self.pos_shift, self.y0, self.g, self.w_shift, self.h_shift, self.alpha_z, self.alpha_beta]
        tail = [self.dt_tau - (1 << 16 if self.dt_tau >= 1 << 15 else 0), self.dt_shift]
        hi, lo = self.decay >> 16, self.decay & 0xFFFF
        raw = [*head, *tail, hi, lo - (1 << 16 if lo >= 1 << 15 else 0), len(self.w)]
        body = np.concatenate([self.w, self.centres - (self.centres >= 1 << 15) * (1 << 16), self.widths])
        words = np.concatenate([np.array(raw, dtype=np.int64), body.astype(np.int64)])
        if np.any(words < -(1 << 15)) or np.any(words >= 1 << 16):
            raise OverflowError("a value does not fit a 16-bit word")
        return np.where(words >= 1 << 15, words - (1 << 16), words).astype(np.int16)


def quantise(dmp: DMP, dt: float) -> FixedDMP:
    cfg = dmp.config
    span = max(abs(dmp.y0), abs(dmp.g), abs(dmp.g - dmp.y0), 1e-3)
    pos_shift = _shift_for(4.0 * span, 1 << 15)  # room for a trajectory overshooting 4 x its span
    w_shift = _shift_for(float(np.max(np.abs(dmp.w))) or 1.0, 1 << 15)
    h = cfg.widths
    h_shift = _shift_for(float(h.max()), 1 << 16)
    ratio = dt / dmp.tau
    dt_shift = _shift_for(ratio, 1 << 16)
    return FixedDMP(
        pos_shift=pos_shift,
        y0=round(dmp.y0 * 2**pos_shift),
        g=round(dmp.g * 2**pos_shift),
        w_shift=w_shift,
        w=np.round(dmp.w * 2.0**w_shift).astype(np.int64),
        centres=np.round(cfg.centres * 2**15).astype(np.int64),
        h_shift=h_shift,
        widths=np.round(h * 2.0**h_shift).astype(np.int64),
        alpha_z=round(cfg.alpha_z * 2**COEF_BITS),
        alpha_beta=round(cfg.alpha_z * cfg.beta_z * 2**COEF_BITS),
        dt_tau=round(ratio * 2**dt_shift),
        dt_shift=dt_shift,
        decay=round(np.exp(-cfg.alpha_x * ratio) * 2**30),
    )


def _kernels(q: FixedDMP, x15: int) -> IntArray:
    d = x15 - q.centres
    # d^2 kept in Q30: the narrow late kernels (h ~ 10^4) see d ~ 0.01, which Q15 would leave
    # with three significant bits.
    u = _rshift(q.widths * (d * d), 30 + q.h_shift - 10)  # Q10
    idx = u >> (10 - EXP_STEP_BITS)
    frac = u & ((1 << (10 - EXP_STEP_BITS)) - 1)
    inside = idx < 256
    i = np.minimum(idx, 255)
    lo, hi = EXP_TABLE[i], EXP_TABLE[i + 1]
    psi = lo + _rshift((hi - lo) * frac, 10 - EXP_STEP_BITS)
    return np.where(inside, psi, 0)


def play(q: FixedDMP, n_steps: int) -> FloatArray:
    """Positions y_0 .. y_n in the primitive's units (converted back from integers at the end)."""
    sp = q.pos_shift + STATE_EXTRA
    y = q.y0 << STATE_EXTRA
    g = q.g << STATE_EXTRA
    amp = (q.g - q.y0) << STATE_EXTRA
    if amp == 0:
        amp = 1  # as amplitude() does: a shape survives a goal equal to the start
    z = 0
    x = 1 << 30
    out = np.empty(n_steps + 1, dtype=np.int64)
    for k in range(n_steps + 1):
        x15 = int(_rshift(x, 15))
        psi = _kernels(q, x15)
        den = int(psi.sum())
        num = int((psi * q.w).sum())  # psi Q15 times w_q
        # past every kernel's reach the float form's ratio tends to the nearest kernel's weight
        nearest = int(q.w[int(np.argmin(np.abs(x15 - q.centres)))]) << 8
        ratio = (num << 8) // den if den > 0 else nearest  # w * 2^(w_shift + 8)
        f = int(_rshift(_rshift(ratio * x15, 15) * amp, q.w_shift + 8))  # state Q
        acc = int(_rshift(q.alpha_beta * (g - y) - q.alpha_z * z, COEF_BITS)) + f
        out[k] = y
        z += int(_rshift(acc * q.dt_tau, q.dt_shift))
        y += int(_rshift(z * q.dt_tau, q.dt_shift))
        x = int(_rshift(x * q.decay, 30))
    return out.astype(np.float64) / 2.0**sp


def error(dmp: DMP, dt: float = 0.01, duration: float | None = None) -> tuple[float, float]:
    """(max |y_fixed - y_float|, the same over |g - y0|) over one playback."""
    n = round((dmp.tau if duration is None else duration) / dt)
    ref = dmp.rollout(dt, n * dt).y
    got = play(quantise(dmp, dt), n)
    e = float(np.max(np.abs(got - ref)))
    return e, e / abs(float(amplitude(dmp.g, dmp.y0)))
