"""`flaptaichi sensitivity`: Sobol' indices of a per-sample output (--output), or reliability sensitivities of an
existing result (--reliability FILE.h5 --limit NAME|both [--scale NAME=FACTOR,...]); flaptaichi.api.sensitivity
does the work.

Exit codes: 0 done; 1 --limit both and a table had too few failures (the others written), or a block failed on
the cluster; 2 bad input (nothing written); 130 interrupted (finished blocks kept for --resume).
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from flaptaichi import api
from flaptaichi.cli.cluster_options import (
    WORKER_TIMEOUT_DEFAULT,
    SchedulerOption,
    WorkerTimeoutOption,
    worker_timeout_value,
)
from flaptaichi.cli.errors import fail
from flaptaichi.cli.options import (
    ConfigOption,
    QuietOption,
    SetOption,
    StepsOption,
    ThreadsOption,
    command_line,
)
from flaptaichi.model.options import SAMPLES_MEANING
from flaptaichi.run.cluster import TaskFailed  # (no Dask import)
from flaptaichi.sensitivity.options import (
    DEFAULT_BOOTSTRAP,
    DEFAULT_SAMPLES,
    DEFAULT_SEED,
    RELIABILITY_CHUNK,
    SOBOL_CHUNK,
)
from flaptaichi.storage.checkpoints import partial_dir


def sensitivity(
    ctx: typer.Context,
    output: Optional[str] = typer.Option(None, "--output", help="Sobol' indices of this per-sample output, e.g. "
                                         "takeoff_deflection_error_deg, seizure_torque, peak_hinge_C_force."),
    reliability: Optional[Path] = typer.Option(None, "--reliability", help="Reliability sensitivities from the "
                                               "samples of this flaptaichi mc result (no new model run)."),
    limit: Optional[str] = typer.Option(None, "--limit", help="With --reliability: deflection_accuracy, seizure or "
                                        "both (a table per limit state the file holds and, if it holds both, the "
                                        "series system's; with --out PATH-<limit>.h5 and PATH-series.h5)."),
    scale: Optional[str] = typer.Option(None, "--scale", help="With --reliability: what-if of scaled tolerances, "
                                        "e.g. l3=0.5,w3=0.8 (sigma_i -> factor * sigma_i)."),
    samples: Optional[str] = typer.Option(None, "--samples", help=f"{SAMPLES_MEANING}: the base samples N of the "
                                          f"Saltelli design (default {DEFAULT_SAMPLES}); model evaluations: "
                                          "N (2 + inputs + groups)."),
    wear: Optional[str] = typer.Option(None, "--wear", help="Total wear Delta (m): lowers the mean of w3."),
    mu: Optional[str] = typer.Option(None, "--mu", help="Track friction coefficient."),
    config: ConfigOption = None,
    set_: SetOption = None,
    steps: StepsOption = None,
    seed: Optional[str] = typer.Option(None, "--seed", help=f"Seed of the design and the bootstrap (default "
                                       f"{DEFAULT_SEED})."),
    sequence: Optional[str] = typer.Option(None, "--sequence", help="random (Philox) or sobol (scrambled, N a "
                                           "power of two); default random."),
    bootstrap: Optional[str] = typer.Option(None, "--bootstrap", help=f"Bootstrap resamples (default "
                                            f"{DEFAULT_BOOTSTRAP})."),
    chunk: Optional[str] = typer.Option(None, "--chunk", help="Base rows per kernel launch (all blocks of those "
                                        f"rows in one launch; default {SOBOL_CHUNK}, {RELIABILITY_CHUNK} with "
                                        "--reliability)."),
    threads: ThreadsOption = None,
    force: bool = typer.Option(False, "--force", help="Overwrite an existing result."),
    resume: bool = typer.Option(False, "--resume", help="With --output: finish an interrupted run (same command "
                                "line); its finished blocks are kept in PATH.h5.partial/."),
    quiet: QuietOption = False,
    out: Optional[Path] = typer.Option(None, "--out", help="Result file PATH.h5 (CSV and PNG beside it); "
                                       "required with --output, optional with --reliability."),
    scheduler: SchedulerOption = None,
    worker_timeout: WorkerTimeoutOption = WORKER_TIMEOUT_DEFAULT,
) -> None:
    """Which inputs drive the outputs (Sobol' indices) or the failures (score-function sensitivities, what-if)."""
    try:
        run = api.sensitivity(output=output, reliability=reliability, limit=limit, scale=scale, samples=samples,
                              wear=wear, mu=mu, config=config, set=set_, steps=steps, seed=seed, sequence=sequence,
                              bootstrap=bootstrap, chunk=chunk, threads=threads, force=force, resume=resume,
                              quiet=quiet, out=out, scheduler=scheduler,
                              worker_timeout=worker_timeout_value(ctx, worker_timeout, scheduler),
                              command=command_line())
    except KeyboardInterrupt:
        if out is None or output is None or not partial_dir(out).exists():  # no checkpoint: nothing to resume
            raise
        fail(f"interrupted: finished blocks are kept in {partial_dir(out)}; "
             "run the same command with --resume to finish", code=130)
    except TaskFailed as exc:  # a block failed for good on the cluster, or no worker came
        fail(f"{exc}; the finished blocks are kept in {partial_dir(out)}; "
             "fix the cause and run the same command with --resume to finish", code=1)
    typer.echo(run.summary())
    if not run.complete:  # --limit both: a limit state with too few failures for a table
        raise typer.Exit(1)
