"""The cluster options of every long job (mc, sweeps, life, sensitivity, calibrate, compare, reliability):
--scheduler and --worker-timeout, declared once, and the executor they open."""
from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Annotated, Any, Optional

import typer

from flaptaichi.display import shown
from flaptaichi.model.constraints import WORKER_TIMEOUT, OptionError
from flaptaichi.model.options import number

SchedulerOption = Annotated[Optional[str], typer.Option(
    "--scheduler", help="Run the job's units on Dask: local:N (N worker processes here) or tcp://HOST:PORT (a "
    "running scheduler); needs the cluster extra. Same numbers as without it.")]
WorkerTimeoutOption = Annotated[str, typer.Option(
    "--worker-timeout", metavar="FLOAT", help="With --scheduler: seconds without any Dask worker after which the "
    "run ends (finished units kept; --resume continues).")]
WORKER_TIMEOUT_DEFAULT = "120"


def worker_timeout_value(ctx: typer.Context, text: str, scheduler: Optional[str]) -> float:
    """--worker-timeout in seconds; refused (one line) when given without --scheduler."""
    source = ctx.get_parameter_source("worker_timeout")
    if scheduler is None and source is not None and source.name != "DEFAULT":
        raise OptionError(f"--worker-timeout = {shown(text)}: does not apply without --scheduler")
    return number("--worker-timeout", text, WORKER_TIMEOUT)


@contextlib.contextmanager
def executor(ctx: typer.Context, scheduler: Optional[str], worker_timeout: str) -> Iterator[Any]:
    """The run.units.Executor of --scheduler (in this process without it), validated before any work and closed
    (the cluster connection, a local cluster) at the end."""
    from flaptaichi.run import cluster

    with cluster.open_executor(scheduler, worker_timeout_value(ctx, worker_timeout, scheduler)) as units:
        yield units
