"""`flaptaichi wear`: hinge C wear projected on the track wear direction (paper Fig. 9; flaptaichi.studies.wear)."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import typer

from flaptaichi.cli.errors import refuse_unused
from flaptaichi.cli.options import SetOption, layered_config
from flaptaichi.model import constraints
from flaptaichi.model.options import number


def wear_projection(
    ctx: typer.Context,
    file: Optional[Path] = typer.Argument(None, help="A result file (its mean curves give gamma); "
                                          "without it, a nominal simulation of --config."),
    hinge: str = typer.Option(..., "--hinge", help="Hinge C wear |e| (m)."),
    track: str = typer.Option(..., "--track", help="Track and roller wear Delta2 (m)."),
    config: Optional[Path] = typer.Option(None, "--config", help="TOML file layered over the shipped config "
                                          "(without FILE)."),
    set_: SetOption = None,
    steps: Optional[str] = typer.Option(None, "--steps", help="Time steps of the nominal simulation (without FILE)."),
) -> None:
    """Project hinge C wear on the track wear direction (paper Fig. 9): gamma, Delta1, Delta and the w3 shift."""
    from flaptaichi.storage import store
    from flaptaichi.studies.convergence import result_config
    from flaptaichi.studies.wear import contact_direction_deg, projection_for

    e = number("--hinge", hinge, constraints.WEAR)
    d2 = number("--track", track, constraints.WEAR)
    names = ("hinge_C_force", "hinge_C_angle_deg")
    if file is not None:
        refuse_unused(ctx, ("config", "set_", "steps"),
                      f"with FILE (the mean curves of {str(file)!r} are used as computed)")
        result = store.read_mc(file)
        cfg = result_config(result)
        channels = {name: result.stats[name]["mean"] for name in names}
        source = f"the mean curves of {file} (mu = {cfg.friction.mu:g}, wear = {cfg.wear.delta:g} m)"
    else:
        from flaptaichi.model.layout import C
        from flaptaichi.run import engine

        cfg = layered_config(config, steps=steps, sets=set_)
        run = engine.nominal(cfg)
        channels = {name: run.channels[0, :, C[name]] for name in names}
        source = f"a nominal simulation (mu = {cfg.friction.mu:g})"
    w = projection_for(channels, cfg, e, d2)
    typer.echo(f"contact force direction at C: {contact_direction_deg(channels):.2f} deg from +X (force-weighted "
               f"mean over the stroke, from {source})")
    typer.echo(f"gamma = {w.gamma_deg:.2f} deg (from the downward chord normal, on the side of the track's "
               f"inward normal, which is at alpha = {w.alpha_deg:g} deg)")
    cosine = math.cos(math.radians(w.gamma_deg - w.alpha_deg))
    typer.echo(f"Delta1 = |e| cos(gamma - alpha) = {w.hinge_wear:g} * {cosine:.5f}"
               f" = {w.delta1:.6f} m")
    typer.echo(f"Delta = Delta1 + Delta2 = {w.delta1:.6f} + {w.track_wear:g} = {w.delta:.6f} m")
    typer.echo(f"w3 mean: {w.w3_nominal:.6f} -> {w.w3_mean_after:.6f} m (lowered by Delta; "
               f"run flaptaichi mc --wear {w.delta:.6f})")
