"""Text views of tables: `inspect` and `diff` (stable plain text, so the
tests can compare it with golden files)."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from brickrl.tables.snapshot import Snapshot
from brickrl.tasks import reflex
from brickrl.tasks.registry import REFLEX_ID


def _head(s: Snapshot) -> list[str]:
    lines = [f"table: {s.label}"]
    meta = s.meta
    bits = []
    if s.step is not None:
        bits.append(f"step {s.step}")
    if "source" in meta:
        bits.append(f"source {meta['source']}")
    if "time" in meta:
        bits.append(time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime(float(meta["time"]))))
    if bits:
        lines.append("  " + ", ".join(bits))
    q = s.q
    lines.append(
        f"  shape {s.n_states} states x {s.n_actions} actions, int8 (1 LSB = 1 reward unit), "
        f"values {int(q.min())}..{int(q.max())}"
    )
    p = meta.get("params")
    if isinstance(p, dict) and p:
        lines.append("  params " + " ".join(f"{k}={v}" for k, v in p.items()))
    return lines


def greedy(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First best action per state (the core's qc_greedy) and whether it ties."""
    best = q.argmax(axis=1)
    ties = (q == q.max(axis=1, keepdims=True)).sum(axis=1) > 1
    return best, ties


def inspect(s: Snapshot) -> str:
    q = s.q
    best, ties = greedy(q)
    visits = s.visits
    names = [s.state_name(i) for i in range(s.n_states)]
    width = max(len(n) for n in names)
    lines = _head(s)
    lines.append("  actions: " + ", ".join(f"{a}={s.action_name(a)}" for a in range(s.n_actions)))
    lines.append("")
    cols = "".join(f"{a:>5}" for a in range(s.n_actions))
    vis_head = f"{'visits':>8}" if visits else ""
    lines.append(f"{'state':<{width}}{vis_head}  {'greedy':<14}{cols}")
    untouched, scripted = 0, s.task_id == REFLEX_ID
    for i in range(s.n_states):
        if scripted and i & reflex.SCRIPTED:
            g = "- (script)"  # the reflex task's escape: the app drives, the row is never learned
        elif not q[i].any() and not (visits and visits[i]):
            g = "- (never)"  # an all-zero row: no update ever reached it, not a nine-way tie
            untouched += 1
        else:
            g = s.action_name(int(best[i])) + ("*" if ties[i] else "")
        v = f"{visits[i]:>8}" if visits else ""
        lines.append(f"{names[i]:<{width}}{v}  {g:<14}" + "".join(f"{int(x):>5}" for x in q[i]))
    lines.append("")
    lines.append("* the best value is shared: the brick breaks such ties at random")
    if untouched:
        lines.append(
            f"- (never): {untouched} rows still all 0, never updated (most likely never visited); "
            "the brick's greedy mode takes action 0 there"
        )
    if scripted:
        learned = ", ".join(map(str, reflex.LEARNED))
        lines.append(f"- (script): the reflex task's escape drives in these states; only {learned} learn")
    if not visits:
        lines.append("(no visit counts: this log's records carry none)")
    return "\n".join(lines) + "\n"


def diff(a: Snapshot, b: Snapshot) -> str:
    if (a.n_states, a.n_actions) != (b.n_states, b.n_actions):
        raise ValueError(
            f"cannot compare a {a.n_states}x{a.n_actions} table with a {b.n_states}x{b.n_actions} one"
        )
    qa, qb = a.q.astype(int), b.q.astype(int)
    ga, ta = greedy(a.q)
    gb, tb = greedy(b.q)
    changed = np.argwhere(qa != qb)
    gchanged = [i for i in range(a.n_states) if ga[i] != gb[i] or ta[i] != tb[i]]
    lines = [
        f"A: {a.label}" + (f" (step {a.step})" if a.step is not None else ""),
        f"B: {b.label}" + (f" (step {b.step})" if b.step is not None else ""),
        f"cells changed: {len(changed)} of {qa.size}",
        f"greedy actions changed: {len(gchanged)} of {a.n_states}",
    ]
    for i in gchanged:
        old = a.action_name(int(ga[i])) + ("*" if ta[i] else "")
        new = b.action_name(int(gb[i])) + ("*" if tb[i] else "")
        lines.append(f"  {a.state_name(i)}: {old} -> {new}")
    if len(changed):
        lines.append("cells:")
        for i, j in changed:
            delta = qb[i, j] - qa[i, j]
            lines.append(
                f"  {a.state_name(int(i))} / {a.action_name(int(j))}: {qa[i, j]} -> {qb[i, j]} ({delta:+d})"
            )
    return "\n".join(lines) + "\n"


def _meta_doc(s: Snapshot) -> dict[str, Any]:
    meta = s.meta
    return {
        "label": s.label,
        "step": s.step,
        "source": meta.get("source"),
        "time": meta.get("time"),
        "time_utc": (
            time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(float(meta["time"]))) if "time" in meta else None
        ),
        "params": meta.get("params") if isinstance(meta.get("params"), dict) else None,
        "stats": meta.get("stats") if isinstance(meta.get("stats"), dict) else None,
        "n_states": s.n_states,
        "n_actions": s.n_actions,
    }


def inspect_doc(s: Snapshot) -> dict[str, Any]:
    """What `inspect` shows, as data (`inspect --json`)."""
    q = s.q
    best, ties = greedy(q)
    visits = s.visits
    return {
        **_meta_doc(s),
        "value_range": [int(q.min()), int(q.max())],
        "actions": [s.action_name(a) for a in range(s.n_actions)],
        "states": [
            {
                "index": i,
                "name": s.state_name(i),
                "visits": visits[i] if visits else None,
                "greedy": int(best[i]),
                "greedy_name": s.action_name(int(best[i])),
                "tied": bool(ties[i]),
                "never_updated": bool(not q[i].any() and not (visits and visits[i])),
                "q": [int(x) for x in q[i]],
            }
            for i in range(s.n_states)
        ],
    }


def diff_doc(a: Snapshot, b: Snapshot) -> dict[str, Any]:
    """What `diff` shows, as data (`diff --json`)."""
    diff(a, b)  # the same refusal for tables of different shapes
    qa, qb = a.q.astype(int), b.q.astype(int)
    ga, ta = greedy(a.q)
    gb, tb = greedy(b.q)
    changed = np.argwhere(qa != qb)
    return {
        "a": _meta_doc(a),
        "b": _meta_doc(b),
        "cells": int(qa.size),
        "cells_changed": len(changed),
        "greedy_changed": [
            {
                "state": i,
                "name": a.state_name(i),
                "from": a.action_name(int(ga[i])),
                "from_tied": bool(ta[i]),
                "to": b.action_name(int(gb[i])),
                "to_tied": bool(tb[i]),
            }
            for i in range(a.n_states)
            if ga[i] != gb[i] or ta[i] != tb[i]
        ],
        "changes": [
            {
                "state": int(i),
                "action": int(j),
                "state_name": a.state_name(int(i)),
                "action_name": a.action_name(int(j)),
                "from": int(qa[i, j]),
                "to": int(qb[i, j]),
            }
            for i, j in changed
        ],
    }
