"""Pictures of tables and runs, as PNG files (matplotlib, no display)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from .snapshot import Snapshot
from .tablelog import Record
from .tableview import greedy


def _state_action_grid(s: Snapshot, grid: np.ndarray, **imshow: object):  # type: ignore[no-untyped-def]
    """A figure of one cell per state and action, named on both axes."""
    fig, ax = plt.subplots(figsize=(2 + 0.7 * s.n_actions, 1 + 0.28 * s.n_states))
    im = ax.imshow(grid, aspect="auto", **imshow)
    ax.set_yticks(range(s.n_states), [s.state_name(i) for i in range(s.n_states)], fontsize=7)
    names = [s.action_name(a) for a in range(s.n_actions)]
    ax.set_xticks(range(s.n_actions), names, fontsize=7, rotation=45, ha="right")
    return fig, ax, im


def _save(fig, out: Path) -> None:  # type: ignore[no-untyped-def]
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def heatmap(s: Snapshot, out: Path) -> None:
    q = s.q.astype(int)
    lim = max(1, int(np.abs(q).max()))
    fig, ax, im = _state_action_grid(s, q, cmap="RdBu", vmin=-lim, vmax=lim)
    for i in range(s.n_states):
        for j in range(s.n_actions):
            ax.text(j, i, str(q[i, j]), ha="center", va="center", fontsize=6)
    fig.colorbar(im, ax=ax, label="Q (reward units)")
    name = s.label.rsplit("/", 1)[-1]
    ax.set_title(f"Q-table: {name}" + (f", step {s.step}" if s.step is not None else ""), fontsize=8)
    _save(fig, out)


def policy(s: Snapshot, out: Path) -> None:
    best, ties = greedy(s.q)
    grid = np.zeros((s.n_states, s.n_actions))
    grid[np.arange(s.n_states), best] = np.where(ties, 0.5, 1.0)
    fig, ax, _ = _state_action_grid(s, grid, cmap="Greens", vmin=0, vmax=1)
    ax.set_title("greedy action per state (pale: tied with another)", fontsize=8)
    _save(fig, out)


def learning_curve(records: list[Record], out: Path) -> bool:
    """Reward and success rate over steps from the records' stats; False
    when the records carry none."""
    pts = [(r.step, r.meta["stats"]) for r in records if isinstance(r.meta.get("stats"), dict)]
    if not pts:
        return False
    steps = [p[0] for p in pts]
    key = "light" if "light" in pts[0][1] else "reward"  # the light room logs its mean light level
    values = [p[1].get(key) for p in pts]
    success = [p[1].get("success") for p in pts]
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(steps, [np.nan if v is None else v for v in values], color="tab:blue", marker=".")
    ax.set_xlabel("training steps")
    ax.set_ylabel("mean light seen" if key == "light" else "mean reward", color="tab:blue")
    if any(v is not None for v in success):
        ax2 = ax.twinx()
        ax2.plot(steps, [np.nan if v is None else v for v in success], color="tab:green", marker=".")
        ax2.set_ylabel("success rate", color="tab:green")
        ax2.set_ylim(0, 1.05)
    ax.set_title("learning curve")
    _save(fig, out)
    return True
