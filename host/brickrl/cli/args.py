"""argparse `type=` functions for the CLI's numbers: a bad count or rate is
a usage error (exit 2, on stderr) before any work starts, not an empty run."""

from __future__ import annotations

import argparse
import math
import re

# ASCII digits only: int() also takes "1_000" and "\u0661" (Arabic-Indic), which no one means as a count
_WHOLE = re.compile(r"\s*[+-]?[0-9]{1,30}\s*", re.ASCII)


def _int(text: str) -> int:
    if not _WHOLE.fullmatch(text):
        raise argparse.ArgumentTypeError(f"{text[:40]!r} is not a whole number")
    return int(text, 10)


def _float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return v


def positive_int(text: str) -> int:
    v = _int(text)
    if v < 1:
        raise argparse.ArgumentTypeError(f"{v} is not a positive count (1 or more)")
    return v


def nonneg_int(text: str) -> int:
    v = _int(text)
    if v < 0:
        raise argparse.ArgumentTypeError(f"{v} is negative (0 or more)")
    return v


def seed(text: str) -> int:
    """A PRNG seed: the core's xorshift32 takes 32 bits."""
    v = _int(text)
    if not 0 <= v < 2**32:
        raise argparse.ArgumentTypeError(f"{v} is outside 0..{2**32 - 1}")
    return v


def port(text: str) -> int:
    v = _int(text)
    if not 0 <= v <= 65535:
        raise argparse.ArgumentTypeError(f"{v} is not a TCP port (0..65535; 0: any free one)")
    return v


def rate(text: str) -> float:
    """A probability-like rate in [0, 1]; the core's own limits (alpha and
    epsilon below 1) are checked where its bytes are made."""
    v = _float(text)
    if not 0.0 <= v <= 1.0:
        raise argparse.ArgumentTypeError(f"{v} is outside [0, 1]")
    return v


def positive_float(text: str) -> float:
    v = _float(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"{v} is not positive")
    return v
