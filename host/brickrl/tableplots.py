"""Pictures of tables and runs, as PNG files (matplotlib, no display)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from .fixedpoint import ALGO_NAMES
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


def selection_curve(report: dict, out: Path) -> None:  # type: ignore[type-arg]
    """Held-out greedy success and median time to the light against robot
    minutes: this run, the band across the other seeds (median and
    10-90%), the baselines as lines, the kept table marked."""
    minutes = np.asarray(report["minutes"])

    def series(key: str, what: str) -> list[float]:
        return [np.nan if c[what] is None else c[what] for c in report[key]]

    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    band = report.get("band")
    if band:
        bm = np.asarray(band["steps"]) * (minutes[0] / report["steps"][0])
        bs = np.asarray(band["success"], dtype=float)
        bt = np.asarray(
            [[np.nan if v is None else v for v in row] for row in band["median_all"]], dtype=float
        )
        label = f"table kept so far, {len(band['seeds'])} other seeds: median, 10-90%"
        for a, v in ((ax, bs), (ax2, bt)):
            with np.errstate(all="ignore"):
                lo, mid, hi = np.nanpercentile(v, [10, 50, 90], axis=0)
            a.fill_between(bm, lo, hi, color="tab:blue", alpha=0.2, label=label)
            a.plot(bm, mid, color="tab:blue", lw=1.5)
    seed = report["params"]["seed"]
    ax.plot(minutes, series("curve", "success_rate"), color="gray", lw=0.8, marker=".", label="each snapshot")
    ax2.plot(minutes, series("curve", "median_all"), color="gray", lw=0.8, marker=".")
    success = series("kept_curve", "success_rate")
    med = series("kept_curve", "median_all")
    ax.plot(minutes, success, color="black", lw=2, label=f"table kept so far (seed {seed})")
    ax2.plot(minutes, med, color="black", lw=2)
    k = report["chosen"]["index"]
    ax.plot(minutes[k], success[-1], "r*", ms=14, label="kept table (chosen on validation starts)")
    ax2.plot(minutes[k], med[-1], "r*", ms=14)
    styles = {"Braitenberg": "tab:green", "random": "tab:gray"}
    for name, colour in styles.items():
        b = report["baselines"][name]
        ax.axhline(b["success_rate"], color=colour, ls="--", label=name)
        if b["median_all"] is not None:
            ax2.axhline(b["median_all"], color=colour, ls="--")
    rasa = report["tabula_rasa"]
    ax.axhline(
        rasa["success_rate"], color="tab:orange", ls=":", label="tabula rasa (empty table learning online)"
    )
    if rasa["median_all"] is not None:
        ax2.axhline(rasa["median_all"], color="tab:orange", ls=":")
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("greedy success, test starts")
    ax2.set_ylabel("median time to the light (s)\n(all starts; a miss = never)")
    ax2.set_xlabel("robot minutes of training (10 steps a second)")
    p = report["params"]
    rule = ALGO_NAMES.get(p["algo"], p["algo"])
    ax.set_title(
        f"{report['task']} task, room '{report['room']}': {rule}, alpha {p['alpha']}/256, "
        f"gamma {p['gamma']}/128, epsilon {p['epsilon']}/256",
        fontsize=9,
    )
    ax.legend(fontsize=7, loc="lower right")
    _save(fig, out)
