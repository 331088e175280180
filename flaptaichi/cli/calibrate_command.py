"""`flaptaichi calibrate` (fit config keys to target tables) and `flaptaichi compare` (targets beside configs)."""
from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from flaptaichi import api
from flaptaichi.calibration.targets import TargetPoint
from flaptaichi.cli.app import (
    ConfigOption,
    QuietOption,
    SamplesOption,
    SetOption,
    StepsOption,
    ThreadsOption,
    _config,
    _threads,
    app,
    user_errors,
)
from flaptaichi.cli.options import SAMPLES_MEANING, count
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
    out: Path = typer.Option(Path("results/calibrated.toml"), "--out", help="The TOML overlay to write (use it as "
                             "--config)."),
    samples: str = typer.Option("2e4", "--samples", help=f"{SAMPLES_MEANING} per condition, the same at every "
                                "evaluation (common random numbers)."),
    seed: str = typer.Option("0", "--seed", help="Seed of the common random numbers."),
    config: ConfigOption = None,
    set_: SetOption = None,
    steps: StepsOption = None,
    threads: ThreadsOption = None,
    max_steps: str = typer.Option("40", "--max-steps", help="Most least-squares steps before giving up."),
    force: bool = typer.Option(False, "--force", help="Overwrite an existing --out."),
    quiet: QuietOption = False,
) -> None:
    """Fit config keys so the model matches target reliabilities or output statistics (bounded least squares in
    probit space, the limit-state kernel, common random numbers); write the fitted values as a TOML overlay."""
    run = api.calibrate(target=target, vary=vary, out=out, samples=samples, seed=seed, config=config, set=set_,
                        steps=steps, threads=threads, max_steps=max_steps, force=force, quiet=quiet)
    typer.echo(run.summary())


@app.command()
@user_errors
def compare(
    target: TargetOption,
    config: Annotated[Optional[list[Path]], typer.Option("--config", help="A TOML layer to compare (e.g. a "
                                                         "calibrate overlay); repeat for several.")] = None,
    set_: SetOption = None,
    samples: SamplesOption = "1e5",
    seed: str = typer.Option("1", "--seed", help="Seed (choose another than the calibration's to test the fit "
                             "on fresh samples)."),
    steps: StepsOption = None,
    threads: ThreadsOption = None,
    out: Path = typer.Option(Path("results/compare.md"), "--out", help="The Markdown tables (also printed)."),
    force: bool = typer.Option(False, "--force", help="Overwrite an existing --out."),
) -> None:
    """Targets beside the model (the shipped config and each --config, each with every --set): crude Monte Carlo
    reliabilities with their Clopper-Pearson intervals and c.o.v., or the output statistics, as Markdown tables."""
    from flaptaichi.calibration.compare import comparison_lines
    from flaptaichi.calibration.targets import check_expressible
    from flaptaichi.run import engine
    from flaptaichi.storage import store

    models = {"shipped default": _config(None, None, None, steps, sets=set_)}
    stems = [path.stem for path in config or []]
    for path in config or []:  # a config is named by its file's stem, by its path where two stems are equal
        models[path.stem if stems.count(path.stem) == 1 else str(path)] = _config(path, None, None, steps, sets=set_)
    points = _targets(target, models["shipped default"])
    for cfg in models.values():
        check_expressible(points, cfg)
    n = count("--samples", samples, 1, MAX_SAMPLES)
    n_seed = count("--seed", seed, 0, 2**63 - 1)
    api.check_writable(out, force)
    engine.init_taichi("cpu", _threads(threads))
    steps_used = next(iter(models.values())).time.steps
    lines = comparison_lines(points, models, n, n_seed, steps_used)
    store.write_text(out, "\n".join(lines) + "\n")
    for line in [*lines, f"wrote {out}"]:
        typer.echo(line)
