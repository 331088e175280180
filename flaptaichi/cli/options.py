"""The options several commands share, declared once (typer annotations), and what they are read as: the
configuration of --config, --set and the dedicated options, the command line the files record."""
from __future__ import annotations

import shlex
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from flaptaichi import api
from flaptaichi.model.config import Config
from flaptaichi.model.options import SAMPLES_MEANING

ConfigOption = Annotated[Optional[Path], typer.Option("--config", help="TOML file layered over the shipped config.")]
SetOption = Annotated[Optional[list[str]], typer.Option("--set", help="Set one config key, validated like the TOML, "
                                                        "e.g. --set friction.mu=0.1 --set "
                                                        "mechanism.l3.tolerance=0.003 (repeatable; over --config).")]
SamplesOption = Annotated[str, typer.Option("--samples", help=f"{SAMPLES_MEANING} (in a sweep: per point): 1e5, "
                                            "100000 or 100_000.")]
SeedOption = Annotated[str, typer.Option("--seed", help="Seed; sample i depends on (seed, i) only (in a sweep every "
                                         "point sees the same samples: common random numbers).")]
StepsOption = Annotated[Optional[str], typer.Option("--steps", help="Time steps over the stroke (default: config).")]
ChunkOption = Annotated[str, typer.Option("--chunk", help="Samples per kernel launch and checkpoint.")]
ThreadsOption = Annotated[Optional[str], typer.Option("--threads", help="CPU threads (default: all cores).")]
QuietOption = Annotated[bool, typer.Option("--quiet", help="No progress bar.")]
OnlyOption = Annotated[str, typer.Option("--only", help="all (the full stroke: curves, statistics, family) or "
                                         "limit-states (the limit-state outputs alone, 10-100x faster).")]


def layered_config(path: Optional[Path], mu: Optional[str] = None, wear: Optional[str] = None,
                   steps: Optional[str] = None, stroke: Optional[str] = None,
                   sets: Optional[list[str]] = None) -> Config:
    """The --config layer, then each --set, then the --mu, --wear, --steps and --stroke options (each validated)."""
    return api.load_config(path, set=sets, mu=mu, wear=wear, steps=steps, stroke=stroke)


def command_line() -> str:
    """The command line as typed, as the files record it."""
    return "flaptaichi " + " ".join(shlex.quote(a) for a in sys.argv[1:])
