"""Arguments into typed settings: the one place an argparse Namespace turns
into the dataclasses the layers below take (training.light.LightSettings,
training.cliff.CliffSettings, brick.run.RunSettings), so nothing below the
CLI sees argparse or guesses at an attribute."""

from __future__ import annotations

import argparse
from pathlib import Path

from brickrl.brick.run import RunSettings
from brickrl.core import fixedpoint as fp
from brickrl.training.cliff import CliffSettings
from brickrl.training.light import LightSettings


def params(args: argparse.Namespace) -> fp.Params:
    """The learner's bytes from the rates (ValueError for a rate the core cannot hold)."""
    return fp.Params.from_rates(args.algo, args.rounding, args.alpha, args.gamma, args.epsilon, args.seed)


def light(args: argparse.Namespace) -> LightSettings:
    return LightSettings(
        params=params(args),
        steps=args.steps,
        dump_every=args.dump_every,
        out=Path(args.out),
        task=args.task,
        room=args.room,
        backend=args.backend,
        eval_starts=args.eval_starts,
        curve_seeds=args.curve_seeds,
        quiet=args.quiet,
        json=bool(getattr(args, "json", False)),
    )


def cliff(args: argparse.Namespace) -> CliffSettings:
    return CliffSettings(
        params=params(args),
        episodes=args.episodes,
        out=Path(args.out),
        log_every=args.log_every,
        mirror=args.mirror,
        quiet=args.quiet,
    )


def run(args: argparse.Namespace) -> RunSettings:
    return RunSettings(
        params=params(args),
        channel=args.channel,
        steps=args.steps,
        dump_every=args.dump_every,
        out=Path(args.out),
        node=args.node,
        fd=args.fd,
        timeout=args.timeout,
        key_file=Path(args.key_file) if args.key_file is not None else None,
        reset=args.reset,
        quiet=args.quiet,
    )
