"""`flaptaichi calibrate` (fit config keys to target tables) and `flaptaichi compare` (targets beside configs)."""
from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from flaptaichi.calibration.targets import TargetPoint
from flaptaichi.cli.app import (
    ConfigOption,
    QuietOption,
    SamplesOption,
    StepsOption,
    ThreadsOption,
    _config,
    _threads,
    app,
    fail,
    user_errors,
)
from flaptaichi.cli.options import count
from flaptaichi.model.config import Config
from flaptaichi.run.montecarlo import MAX_SAMPLES

TargetOption = Annotated[list[str], typer.Option("--target", help="Target table (CSV: limit_state, wear, mu, "
                                                 "threshold, statistic, value, samples), or a shipped one: "
                                                 "paper_table2, paper_table3. Repeat for several.")]


def _targets(files: list[str], cfg: Config) -> list[TargetPoint]:
    """The points of every --target file, each condition checked against the configuration."""
    from flaptaichi.calibration.targets import check_expressible, read_targets

    points = [point for name in files for point in read_targets(name)]
    check_expressible(points, cfg)
    return points


@app.command()
@user_errors
def calibrate(
    target: TargetOption,
    vary: Annotated[list[str], typer.Option("--vary", help="Config key to fit (dotted TOML path, e.g. "
                                            "friction.mu_cov=0:0.15); without =LOW:HIGH, ±50 % of its value.")],
    out: Path = typer.Option(..., "--out", help="The TOML overlay to write (use it as --config)."),
    samples: str = typer.Option("2e4", "--samples", help="Samples per condition, the same at every evaluation "
                                "(common random numbers)."),
    seed: str = typer.Option("0", "--seed", help="Seed of the common random numbers."),
    config: ConfigOption = None,
    steps: StepsOption = None,
    threads: ThreadsOption = None,
    max_steps: str = typer.Option("40", "--max-steps", help="Most least-squares steps before giving up."),
    force: bool = typer.Option(False, "--force", help="Overwrite an existing --out."),
    quiet: QuietOption = False,
) -> None:
    """Fit config keys so the model matches target reliabilities or output statistics (bounded least squares in
    probit space, the limit-state kernel, common random numbers); write the fitted values as a TOML overlay."""
    from flaptaichi.calibration.fit import calibrate as fit_targets
    from flaptaichi.calibration.overlay import overlay_text, parameter_lines, point_lines, summary_lines
    from flaptaichi.calibration.parameters import parse_vary
    from flaptaichi.run import engine
    from flaptaichi.storage.files import atomic_write_text
    from flaptaichi.storage.outputs import check_outputs

    cfg = _config(config, None, None, steps)
    points = _targets(target, cfg)
    params = [parse_vary(text, cfg) for text in vary]
    keys = [p.key for p in params]
    for key in keys:
        if keys.count(key) > 1:
            fail(f"--vary {key}: given more than once")
    n = count("--samples", samples, 100, MAX_SAMPLES)
    n_seed = count("--seed", seed, 0, 2**63 - 1)
    n_steps = count("--max-steps", max_steps, 1, 10_000)
    check_outputs(out)  # not '', '/', a directory, a device or a FIFO, with or without --force
    if not out.parent.is_dir():
        fail(f"--out {str(out)!r}: must be a file in an existing directory")
    if out.exists() and not force:
        fail(f"--out {str(out)!r}: exists; use --force to overwrite it")
    base_layer = None
    if config is not None:
        from flaptaichi.model.config import read_layer

        base_layer = read_layer(config)
    engine.init_taichi("cpu", _threads(threads))

    def progress(evaluation: int, chi2: float) -> None:
        if not quiet:
            typer.echo(f"evaluation {evaluation}: chi2 = {chi2:.4g}", err=True)

    fit = fit_targets(cfg, points, params, n, n_seed, cfg.time.steps, max_steps=n_steps, progress=progress)
    base = str(config) if config is not None else "the shipped configs/flap_mechanism.toml"
    atomic_write_text(out, overlay_text(fit, base, base_layer))  # first: the fit is kept whatever stdout
    for line in [*summary_lines(fit), *parameter_lines(fit), *(f"warning: {w}" for w in fit.warnings),
                 *point_lines(fit), f"wrote {out}"]:
        typer.echo(line)


@app.command()
@user_errors
def compare(
    target: TargetOption,
    config: Annotated[Optional[list[Path]], typer.Option("--config", help="A TOML layer to compare (e.g. a "
                                                         "calibrate overlay); repeat for several.")] = None,
    samples: SamplesOption = "1e5",
    seed: str = typer.Option("1", "--seed", help="Seed (choose another than the calibration's to test the fit "
                             "on fresh samples)."),
    steps: StepsOption = None,
    threads: ThreadsOption = None,
) -> None:
    """Targets beside the model (the shipped config and each --config): crude Monte Carlo reliabilities with
    their Clopper-Pearson intervals and c.o.v., or the output statistics, as Markdown tables."""
    from flaptaichi.calibration.compare import comparison_lines
    from flaptaichi.calibration.targets import check_expressible
    from flaptaichi.run import engine

    models = {"shipped default": _config(None, None, None, steps)}
    stems = [path.stem for path in config or []]
    for path in config or []:  # a config is named by its file's stem, by its path where two stems are equal
        models[path.stem if stems.count(path.stem) == 1 else str(path)] = _config(path, None, None, steps)
    points = _targets(target, models["shipped default"])
    for cfg in models.values():
        check_expressible(points, cfg)
    n = count("--samples", samples, 1, MAX_SAMPLES)
    n_seed = count("--seed", seed, 0, 2**63 - 1)
    engine.init_taichi("cpu", _threads(threads))
    steps_used = next(iter(models.values())).time.steps
    for line in comparison_lines(points, models, n, n_seed, steps_used):
        typer.echo(line)
