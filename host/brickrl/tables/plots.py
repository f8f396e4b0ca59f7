"""Pictures of tables and runs, as PNG files (matplotlib, no display)."""

from __future__ import annotations

import re
import textwrap
import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import ListedColormap, Normalize
from matplotlib.patches import Patch, Rectangle

from brickrl.core.fixedpoint import ALGO_NAMES, ROUND_NAMES
from brickrl.tables.snapshot import Snapshot
from brickrl.tables.tablelog import Record
from brickrl.tables.view import greedy


def plot_name(file: str, step: int | None = None) -> str:
    """A picture's name from the run it shows: a run's `tables.qlog` gives
    its folder's name, any other file its own stem; a chosen --step is added."""
    m = re.match(r"^(.*\.qlog):(\d+)$", file)
    path = Path(m.group(1) if m else file)
    if m and step is None:
        step = int(m.group(2))
    base = path.parent.name if path.name == "tables.qlog" and path.parent.name else path.stem
    base = re.sub(r"[^\w.-]+", "_", base) or "table"
    return base + (f"-step{step}" if step is not None else "")


def _run_of(s: Snapshot) -> str:
    path = Path(s.label.split(" record ", 1)[0])
    return path.parent.name if path.name == "tables.qlog" and path.parent.name else path.name


def rule_text(p: object) -> str | None:
    """A record's params as the rule and its rates, bytes and values both."""
    if not isinstance(p, dict) or not p:
        return None
    try:
        algo, rnd, a, g, e, seed = (
            int(p[k]) for k in ("algo", "rounding", "alpha", "gamma", "epsilon", "seed")
        )
    except (KeyError, TypeError, ValueError):
        return " ".join(f"{k}={v}" for k, v in p.items())
    return (
        f"{ALGO_NAMES.get(algo, algo)}, alpha {a}/256 = {a / 256:.2f}, gamma {g}/128 = {g / 128:.2f}, "
        f"epsilon {e}/256 = {e / 256:.2f}, {ROUND_NAMES.get(rnd, rnd)} rounding, seed {seed}"
    )


BACKENDS = ("emulator", "in-process", "mirror")


def _room_of(meta: dict) -> str | None:  # type: ignore[type-arg]
    """The room from a record's source as training writes it
    (`in-process:small`, `chosen:emulator:default`); None for a brick's."""
    src = meta.get("source")
    if not isinstance(src, str):
        return None
    parts = src.removeprefix("chosen:").split(":")
    if len(parts) == 2 and parts[0] in BACKENDS and "/" not in parts[1]:
        return parts[1]
    return None


def title_of(s: Snapshot, what: str) -> str:
    """Run, room, step, source, rule and rates: what a picture shows, without the source code."""
    head = [f"{what}: {_run_of(s)}"]
    if s.step is not None:
        head.append(f"step {s.step}")
    room = _room_of(s.meta)
    if room:
        head.append(f"room '{room}'")
    src = s.meta.get("source")
    if isinstance(src, str) and src.startswith("chosen:"):
        head.append("the kept table")
    lines = [", ".join(head)]
    rule = rule_text(s.meta.get("params"))
    if rule:
        lines += textwrap.wrap(rule, 75)
    return "\n".join(lines)


def _unvisited(s: Snapshot) -> np.ndarray:
    """States the learner never met: no visits where the log counts them,
    else a row still all zero (an empty table's value: never updated)."""
    v = s.visits
    if v is not None:
        return np.asarray(v) == 0
    return ~s.q.any(axis=1)


MAX_NAMED_STATES = 80  # larger tables are drawn as colour only, in a figure of this many rows
MAX_NAMED_ACTIONS = 24


def _state_action_grid(s: Snapshot, grid: np.ndarray, **imshow: object):  # type: ignore[no-untyped-def]
    """A figure of one cell per state and action, named on both axes."""
    # a 255 x 255 table at full size is a 160-megapixel figure (minutes to draw): cap the size,
    # and name the cells only while the names can be read
    ns, na = min(s.n_states, MAX_NAMED_STATES), min(s.n_actions, MAX_NAMED_ACTIONS)
    fig, ax = plt.subplots(figsize=(max(6.5, 3 + 0.7 * na), 1.6 + 0.28 * ns))
    im = ax.imshow(grid, aspect="auto", **imshow)
    if s.n_states <= MAX_NAMED_STATES:
        ax.set_yticks(range(s.n_states), [s.state_name(i) for i in range(s.n_states)], fontsize=7)
    if s.n_actions <= MAX_NAMED_ACTIONS:
        names = [s.action_name(a) for a in range(s.n_actions)]
        ax.set_xticks(range(s.n_actions), names, fontsize=7, rotation=45, ha="right")
    ax.set_xlabel("action")
    ax.set_ylabel("state")
    return fig, ax, im


def _grey_rows(ax, rows: np.ndarray, n_actions: int) -> None:  # type: ignore[no-untyped-def]
    for i in np.flatnonzero(rows):
        ax.add_patch(
            Rectangle((-0.5, i - 0.5), n_actions, 1, facecolor="0.85", edgecolor="0.6", hatch="///", lw=0)
        )


def _save(fig, out: Path) -> None:  # type: ignore[no-untyped-def]
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def heatmap(s: Snapshot, out: Path) -> None:
    q = s.q.astype(int)
    lim = max(1, int(np.abs(q).max()))
    cmap = plt.get_cmap("RdBu")
    norm = Normalize(-lim, lim)
    fig, ax, im = _state_action_grid(s, q, cmap=cmap, norm=norm)
    never = _unvisited(s)
    _grey_rows(ax, never, s.n_actions)
    for i in range(s.n_states if s.n_states <= MAX_NAMED_STATES and s.n_actions <= MAX_NAMED_ACTIONS else 0):
        if never[i]:
            ax.text(
                (s.n_actions - 1) / 2, i, "never visited", ha="center", va="center", fontsize=6, color="0.3"
            )
            continue
        for j in range(s.n_actions):
            r, g, b, _ = cmap(norm(q[i, j]))
            dark = 0.299 * r + 0.587 * g + 0.114 * b < 0.5  # text stays readable on the deep colours
            ax.text(
                j, i, str(q[i, j]), ha="center", va="center", fontsize=6, color="white" if dark else "black"
            )
    fig.colorbar(im, ax=ax, label="Q value (reward units, int8)")
    ax.set_title(title_of(s, "Q-table"), fontsize=8)
    _save(fig, out)


def policy(s: Snapshot, out: Path) -> None:
    best, ties = greedy(s.q)
    never = _unvisited(s)
    grid = np.zeros((s.n_states, s.n_actions))
    picked = ~never
    grid[np.flatnonzero(picked), best[picked]] = np.where(ties[picked], 1, 2)
    colours = ListedColormap(["white", "#a1d99b", "#238b45"])
    fig, ax, _ = _state_action_grid(s, grid, cmap=colours, vmin=0, vmax=2)
    _grey_rows(ax, never, s.n_actions)
    ax.set_title(title_of(s, "greedy action per state"), fontsize=8)
    legend = [
        Patch(facecolor="#238b45", label="the greedy action\n(the brick's choice\nin greedy mode)"),
        Patch(facecolor="#a1d99b", label="best value shared:\nthe first shown, the\nbrick picks at random"),
        Patch(facecolor="0.85", edgecolor="0.6", hatch="///", label="never visited:\nnothing learned"),
    ]
    ax.legend(handles=legend, fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1), frameon=False)
    _save(fig, out)


def training_record(records: list[Record], out: Path, title: str | None = None) -> bool:
    """What the log's records say of training itself: the mean light the
    robot saw (or the mean reward) and its success while exploring, against
    training steps. Not the learning curve (`train`'s learning-curve.png:
    held-out test starts, frozen tables); False when the records carry no
    stats."""
    pts = [(r.step, r.meta["stats"]) for r in records if isinstance(r.meta.get("stats"), dict)]
    if not pts:
        return False
    steps = [p[0] for p in pts]
    key = "light" if "light" in pts[0][1] else "reward"  # the light room logs its mean light level
    values = [p[1].get(key) for p in pts]
    success = [p[1].get("success") for p in pts]
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(steps, [np.nan if v is None else v for v in values], color="tab:blue", marker=".")
    ax.set_xlabel("training steps (10 a second of robot time)")
    ax.set_ylabel(
        "mean light seen (sensor units, 0-100)" if key == "light" else "mean reward (core units)",
        color="tab:blue",
    )
    if any(v is not None for v in success):
        ax2 = ax.twinx()
        pct = [np.nan if v is None else 100 * v for v in success]
        ax2.plot(steps, pct, color="tab:green", marker=".")
        ax2.set_ylabel("success while exploring (%)", color="tab:green")
        ax2.set_ylim(0, 105)
    rule = rule_text(
        next((r.meta["params"] for r in records if isinstance(r.meta.get("params"), dict)), None)
    )
    room = next((r for r in (_room_of(rec.meta) for rec in reversed(records)) if r), None)
    head = f"while training (exploring, not held out): {title or 'table log'}" + (
        f", room '{room}'" if room else ""
    )
    ax.set_title(head + (f"\n{rule}" if rule else ""), fontsize=9)
    _save(fig, out)
    return True


def selection_curve(report: dict, out: Path) -> None:  # type: ignore[type-arg]
    """Held-out greedy success and median time to the light against robot
    minutes: this run's table at each dump, the band across the other seeds
    (median and 10-90%), the baselines as lines; with model selection, the
    table kept so far and the kept one marked."""
    minutes = np.asarray(report["minutes"])

    def series(key: str, what: str) -> list[float]:
        return [np.nan if c[what] is None else c[what] for c in report[key]]

    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(11, 7), sharex=True)
    band = report.get("band")
    if band:
        bm = np.asarray(band["steps"]) * (minutes[0] / report["steps"][0])
        bs = 100 * np.asarray(band["success"], dtype=float)
        bt = np.asarray(
            [[np.nan if v is None else v for v in row] for row in band["median_all"]], dtype=float
        )
        what = band.get("what", "table kept so far")
        label = f"{what}, {len(band['seeds'])} other seeds: median, 10-90%"
        for a, v in ((ax, bs), (ax2, bt)):
            # a dump at which no other seed found the light has no median
            # time: a gap in the band, not a warning
            with np.errstate(all="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                lo, mid, hi = np.nanpercentile(v, [10, 50, 90], axis=0)
            a.fill_between(bm, lo, hi, color="tab:blue", alpha=0.2, label=label)
            a.plot(bm, mid, color="tab:blue", lw=1.5)
    seed = report["params"]["seed"]
    success = [100 * v for v in series("curve", "success_rate")]
    ax.plot(minutes, success, color="black", lw=2, marker=".", label=f"table at that step (seed {seed})")
    ax2.plot(minutes, series("curve", "median_all"), color="black", lw=2, marker=".")
    if report.get("kept_curve"):
        ax.plot(
            minutes,
            [100 * v for v in series("kept_curve", "success_rate")],
            color="tab:red",
            lw=1,
            label="table kept so far",
        )
        ax2.plot(minutes, series("kept_curve", "median_all"), color="tab:red", lw=1)
        k = report["chosen"]["index"]
        ax.plot(minutes[k], success[k], "r*", ms=14, label="kept table (chosen on validation starts)")
    styles = {"Braitenberg": "tab:green", "hand-written": "tab:olive", "random": "tab:gray"}
    for name, colour in styles.items():
        b = report["baselines"][name]
        ax.axhline(100 * b["success_rate"], color=colour, ls="--", label=name)
        if b["median_all"] is not None:
            ax2.axhline(b["median_all"], color=colour, ls="--")
    rasa = report["tabula_rasa"]
    label = "tabula rasa (empty table learning online)"
    ax.axhline(100 * rasa["success_rate"], color="tab:orange", ls=":", label=label)
    if rasa["median_all"] is not None:
        ax2.axhline(rasa["median_all"], color="tab:orange", ls=":")
    ax.set_ylim(0, 105)
    ax.set_ylabel("success on the test starts,\nfrozen (%)")
    ax2.set_ylabel("median time to the light (s)\n(all starts; a miss = never)")
    ax2.set_xlabel("robot minutes of training (10 steps a second)")
    p = report["params"]
    rule = ALGO_NAMES.get(p["algo"], p["algo"])
    ax.set_title(
        f"{out.parent.name}\n"  # the run's folder: the run this picture belongs to
        f"{report['task']} task, room '{report['room']}': {rule}, alpha {p['alpha']}/256, "
        f"gamma {p['gamma']}/128, epsilon {p['epsilon']}/256",
        fontsize=9,
    )
    # beside the axes, never over the data
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1), frameon=False)
    _save(fig, out)
