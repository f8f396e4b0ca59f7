"""Pictures of primitives and of learning to pour (PNG, matplotlib's Agg backend: no display)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from .dmp_fixed import play, quantise
from .pour_learning import PourLearner
from .pour_study import Study

LABELS = {
    "goal": "goal learning (finite differences on g)",
    "fd": "finite differences (g and w)",
    "lr": "likelihood ratio (g and w)",
    "rw": "reward-weighted (g and w)",
}


def demo_figure(learner: PourLearner, path: Path) -> Path:
    dmp, dt = learner.dmp, learner.setup.dt
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.plot(learner.demo_t, learner.demo_y, "k", lw=3, alpha=0.35, label="demonstration")
    rep = dmp.rollout(dt, learner.setup.duration)
    ax.plot(rep.t, rep.y, "C0", label=f"DMP reproduction ({dmp.config.n_kernels} kernels)")
    fixed = play(quantise(dmp, dt), len(rep.t) - 1)
    ax.plot(rep.t, fixed, "C3:", label="fixed-point playback")
    new_g = dmp.with_goal(dmp.g * 1.2).rollout(dt, learner.setup.duration)
    ax.plot(new_g.t, new_g.y, "C1--", label=f"new goal g = {dmp.g * 1.2:.2f} rad")
    new_tau = dmp.with_duration(dmp.tau * 0.6).rollout(dt, learner.setup.duration)
    ax.plot(new_tau.t, new_tau.y, "C2--", label=f"new duration tau = {dmp.tau * 0.6:.1f} s")
    ax.set(
        title="Tilt primitive: demonstration and reproductions", xlabel="time (s)", ylabel="tilt angle (rad)"
    )
    ax.legend(loc="lower right")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def learning_figure(studies: Sequence[Study], path: Path) -> Path:
    """J and the true relative error of the reference rollouts against rollouts spent."""
    noises = sorted({s.setup.noise for s in studies})
    fig, axes = plt.subplots(2, len(noises), figsize=(6.5 * len(noises), 8), squeeze=False, sharex=True)
    for col, noise in enumerate(noises):
        for i, st in enumerate(s for s in studies if s.setup.noise == noise):
            # the reference rollout of iteration h is spent after the h earlier batches
            x = np.concatenate([[1], st.runs[0].history.rollouts[:-1] + 1])
            j = np.array([r.history.j_ref for r in st.runs])
            err = np.array([np.abs(r.poured - st.setup.target) / st.setup.target * 100 for r in st.runs])
            for row, v in enumerate((j, err)):
                ax = axes[row, col]
                med = np.median(v, axis=0)
                ax.plot(x, med, f"C{i}", label=LABELS.get(st.method, st.method))
                ax.fill_between(
                    x, np.percentile(v, 10, axis=0), np.percentile(v, 90, axis=0), color=f"C{i}", alpha=0.15
                )
        n = len(studies[0].runs)
        axes[0, col].set(
            title=f"scale noise {noise * 1000:g} g: J, median and 10-90% of {n} seeds",
            ylabel="J = -(relative error of the reading)^2",
        )
        # J spans 0.3 to 1e-7: linear below 1e-6 so the best rollouts (J = 0 exactly) still show
        axes[0, col].set_yscale("symlog", linthresh=1e-6)
        axes[0, col].set_ylim(top=0.0)
        axes[1, col].axhline(1.0, color="k", lw=0.8, ls="--", label="1% of the target")
        axes[1, col].set(
            title="true poured mass against the target",
            xlabel="rollouts",
            ylabel="|poured - target| / target (%)",
            yscale="log",
        )
        for r in range(2):
            axes[r, col].grid(alpha=0.3)
        axes[1, col].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def pour_figure(learner: PourLearner, thetas: dict[str, np.ndarray], path: Path) -> Path:
    """Angle and scale reading over an episode for the demonstration and learned parameters."""
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for i, (name, th) in enumerate(thetas.items()):
        res = learner.clean.rollout(learner.angles(th))
        a1.plot(res.t, res.angle[0], f"C{i}", label=name)
        a2.plot(res.t, res.landed[0] * 1000, f"C{i}", label=f"{name}: {res.poured[0] * 1000:.1f} g")
    a2.axhline(learner.setup.target * 1000, color="k", ls="--", lw=0.8, label="target")
    a1.set(title="Pouring: tilt angle (the primitive, then righting)", ylabel="tilt (rad)")
    a2.set(title="Scale", xlabel="time (s)", ylabel="mass on the scale (g)")
    for a in (a1, a2):
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
