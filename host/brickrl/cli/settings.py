"""Arguments into typed settings: the one place an argparse Namespace turns
into the dataclasses the layers below take (training.light.LightSettings,
training.cliff.CliffSettings, brick.run.RunSettings), so nothing below the
CLI sees argparse or guesses at an attribute."""

from __future__ import annotations

import argparse
from dataclasses import fields
from pathlib import Path
from typing import Any, TypeVar

from brickrl.brick.run import RunSettings
from brickrl.core import fixedpoint as fp
from brickrl.training.cliff import CliffSettings
from brickrl.training.light import LightSettings

S = TypeVar("S")


def params(args: argparse.Namespace) -> fp.Params:
    """The learner's bytes from the rates (ValueError for a rate the core cannot hold)."""
    return fp.Params.from_rates(args.algo, args.rounding, args.alpha, args.gamma, args.epsilon, args.seed)


def _settings(cls: type[S], args: argparse.Namespace, **given: Any) -> S:
    """cls from the arguments of its fields' names (what `given` converts
    wins; a field the command has no argument for keeps its default)."""
    values = {
        f.name: given[f.name] if f.name in given else getattr(args, f.name)
        for f in fields(cls)  # type: ignore[arg-type]
        if f.name in given or hasattr(args, f.name)
    }
    return cls(**values)


def light(args: argparse.Namespace) -> LightSettings:
    return _settings(
        LightSettings, args, params=params(args), out=Path(args.out), json=bool(getattr(args, "json", False))
    )


def cliff(args: argparse.Namespace) -> CliffSettings:
    return _settings(CliffSettings, args, params=params(args), out=Path(args.out))


def run(args: argparse.Namespace) -> RunSettings:
    key = Path(args.key_file) if args.key_file is not None else None
    return _settings(RunSettings, args, params=params(args), out=Path(args.out), key_file=key)
