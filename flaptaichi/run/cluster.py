"""Units as Dask tasks: `--scheduler tcp://host:8786` (a running cluster) or `--scheduler local:N`.

`dask_source(scheduler)` is the cluster's `run.units.Executor`: `map(task, units, shared)` runs each unit of a job
(an mc chunk, a life chunk, a block of Saltelli rows, a sample block of a calibration prediction, a sweep point, a
piece of a large model call) as one task on a worker (Taichi initialised once per worker process, one CPU thread
unless --threads says otherwise) and yields the results as they complete. Called as a montecarlo.ChunkSource it
runs montecarlo.compute_chunk. The client is the only writer: every job saves each unit as it arrives, in any
order, and assembles in unit order, so the result is bit-identical to a single-process run with the same seed.

Dask itself is an optional extra (`pip install 'flaptaichi[cluster]'`): nothing here imports it at module import
time, and the single-machine path never does.
"""
from __future__ import annotations

import contextlib
import dataclasses
import importlib.util
import logging
import re
import threading
import time
import uuid
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numpy as np

from flaptaichi.display import shown
from flaptaichi.model.constraints import OptionError
from flaptaichi.run.montecarlo import NominalRun, RunError, RunSpec

INSTALL_HINT = "pip install 'flaptaichi[cluster]'"
MAX_LOCAL_WORKERS = 256
RETRIES = 3
CONNECT_TIMEOUT_S = 30
WORKER_TIMEOUT_S = 120.0  # --worker-timeout: a run with no Dask worker for this long ends (finished chunks kept)
POLL_S = 0.2              # how often a waiting client looks for finished chunks and live workers
_LOCAL = re.compile(r"^local:(\d+)$")
_ADDRESS = re.compile(r"^(tcp|tls|ucx)://([^\s/:\[\]]+|\[[0-9A-Fa-f:.]+\])(?::(\d{1,5}))?$")
MAX_PORT = 65535


class ClusterError(RunError):
    """The cluster cannot be used (Dask missing, scheduler unreachable) or a task failed for good."""


class TaskFailed(ClusterError):
    """A chunk failed on the cluster after all its retries; the chunks finished before are saved."""


def parse_scheduler(text: str) -> str:
    """Validate --scheduler: 'local:N' (1 <= N <= 256) or a tcp:// / tls:// / ucx:// address."""
    match = _LOCAL.match(text)
    if match and 1 <= int(match.group(1)) <= MAX_LOCAL_WORKERS:
        return text
    address = None if match else _ADDRESS.match(text)
    if address and (address.group(3) is None or 1 <= int(address.group(3)) <= MAX_PORT):
        return text
    raise OptionError(f"--scheduler = {shown(text)}: must be local:N with 1 <= N <= {MAX_LOCAL_WORKERS} "
                      "(a local cluster of N worker processes) or a Dask scheduler address "
                      "tcp://HOST:PORT, tls://HOST:PORT or ucx://HOST:PORT (PORT 1 to 65535)")


def check_transport(text: str) -> None:
    """ClusterError (one line) if the address's transport cannot work here: tls:// without a TLS configuration
    in the Dask config (distributed.comm.tls), ucx:// without UCX installed. Needs Dask (require_dask first)."""
    if text.startswith("tls://"):
        import dask

        tls = dask.config.get("distributed.comm.tls", {}) or {}
        if not (tls.get("ca-file") and (tls.get("client") or {}).get("cert")):
            raise ClusterError(f"--scheduler = {shown(text)}: tls:// needs a TLS security configuration "
                               "(distributed.comm.tls.ca-file and client.cert in the Dask config)")
    if text.startswith("ucx://") and not any(importlib.util.find_spec(m) for m in ("ucp", "distributed_ucxx")):
        raise ClusterError(f"--scheduler = {shown(text)}: ucx:// needs UCX (ucx-py or distributed-ucxx), which "
                           "is not installed")


def require_dask() -> None:
    """Raise ClusterError (one line, with the install command) if dask.distributed is not importable."""
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise ClusterError(f"--scheduler needs Dask (dask.distributed), which is not installed; "
                           f"install it with: {INSTALL_HINT}") from None


# ------------------------------------------------------------------------------------------------ worker side
_WORKER_LOCK = threading.Lock()  # one Taichi launch at a time per worker process, whatever its --nthreads


def check_scheduler(scheduler: str | None) -> None:
    """Validate --scheduler (its address, its transport) and that Dask is installed, before any work (Dask is
    imported only when a scheduler is given)."""
    if scheduler is not None:
        parse_scheduler(scheduler)
        require_dask()
        check_transport(scheduler)


def worker_threads(spec: RunSpec) -> RunSpec:
    """The spec a worker runs: one Taichi CPU thread per worker unless --threads was given."""
    return spec if spec.threads else dataclasses.replace(spec, threads=1)


def run_unit_task(task: Callable[..., Any], shared: tuple, unit: Any) -> Any:
    """The task: task(*shared, unit) on this worker; Taichi (initialised once per process) gets one CPU thread
    where the job does not name a thread count."""
    from flaptaichi.run import engine

    with _WORKER_LOCK:
        engine.use_threads_by_default(1)
        return task(*shared, unit)


def slim_nominal(nominal: NominalRun) -> NominalRun:
    """What a task needs of the nominal run (its full trace is not shipped with every task)."""
    empty = np.zeros((0,) + nominal.trace_state.shape[1:])
    return dataclasses.replace(nominal, trace_state=empty, trace_x=np.zeros((0,) + nominal.trace_x.shape[1:]))


# ------------------------------------------------------------------------------------------------ client side
def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    if len(text) > 300:
        text = text[:297] + "..."
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


class DaskSource:
    """The cluster executor (run.units.Executor) and a montecarlo.ChunkSource: each unit or chunk one Dask task,
    yielded as it completes.

    `scheduler` is 'local:N' (a LocalCluster of N worker processes, one thread each, started on first use), a
    scheduler address (tcp://HOST:PORT, tls://, ucx://), or an existing distributed.Client (used as it is and
    left open). The connection is made on the first call and kept for later calls (the points of a sweep);
    close() (or leaving a `with` block) closes what this object opened.
    """

    def __init__(self, scheduler: Any, retries: int = RETRIES, worker_timeout: float = WORKER_TIMEOUT_S):
        require_dask()
        if isinstance(scheduler, str):
            parse_scheduler(scheduler)
        self.scheduler = scheduler
        self.retries = retries
        self.worker_timeout = worker_timeout
        self._client: Any = None
        self._stack = contextlib.ExitStack()

    def __call__(self, spec: RunSpec, nominal: NominalRun, indices: list[int]) -> Iterator[dict[str, np.ndarray]]:
        from flaptaichi.run import montecarlo

        shared = (worker_threads(spec), slim_nominal(nominal))
        for _, chunk in self.map(montecarlo.compute_chunk, indices, shared, what="chunk"):
            yield chunk

    def map(self, task: Callable[..., Any], units: Sequence[Any], shared: tuple = (),
            what: str = "unit") -> Iterator[tuple[int, Any]]:
        """(position, task(*shared, unit)) for every unit, each one Dask task, as they complete (run.units)."""
        if not units:
            return
        yield from _run_tasks(self.client(), task, list(units), shared, self.retries, self.worker_timeout, what)

    @property
    def slots(self) -> int:
        """The cluster's worker threads now (at least 1)."""
        return max(1, sum(self.client().nthreads().values()))

    def client(self) -> Any:
        """The distributed.Client, connecting (or starting the local cluster) on first use."""
        if self._client is None:
            self._client = self._connect()
        return self._client

    def _connect(self) -> Any:
        from distributed import Client, LocalCluster

        if isinstance(self.scheduler, Client):
            return self.scheduler
        match = _LOCAL.match(self.scheduler)
        try:
            if match:
                logging.getLogger("distributed").setLevel(logging.ERROR)
                cluster = self._stack.enter_context(LocalCluster(
                    n_workers=int(match.group(1)), threads_per_worker=1, processes=True,
                    dashboard_address=None, silence_logs=logging.ERROR))
                return self._stack.enter_context(Client(cluster))
            return self._stack.enter_context(Client(self.scheduler, timeout=CONNECT_TIMEOUT_S))
        except (OSError, TimeoutError) as exc:
            self.close()
            raise ClusterError(f"--scheduler = {self.scheduler!r}: cannot connect to the Dask scheduler "
                               f"({_one_line(exc)})") from None

    def close(self) -> None:
        self._client = None
        self._stack.close()

    def __enter__(self) -> DaskSource:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def dask_source(scheduler: Any, retries: int = RETRIES, worker_timeout: float = WORKER_TIMEOUT_S) -> DaskSource:
    """The ChunkSource of --scheduler (see DaskSource)."""
    return DaskSource(scheduler, retries, worker_timeout)


class NoWorkers(TaskFailed):
    """The cluster had no worker for longer than the worker timeout."""


def _completed(client: Any, futures: dict[Any, int], worker_timeout: float, what: str) -> Iterator[Any]:
    """The futures as they complete; NoWorkers once the cluster has been without any worker for `worker_timeout` s
    in all since the last chunk completed (so workers that keep dying and coming back end the run too)."""
    from distributed import as_completed

    pending = as_completed(list(futures))
    without_workers_s = 0.0
    while not pending.is_empty():
        batch = pending.next_batch(block=False)
        if batch:
            yield from batch
            without_workers_s = 0.0
            continue
        started = time.monotonic()
        workers = client.nthreads()
        time.sleep(POLL_S)
        if not workers:
            without_workers_s += time.monotonic() - started
            if without_workers_s > worker_timeout:
                raise NoWorkers(f"no Dask worker for {worker_timeout:g} s ({len(futures)} {what}s not done; "
                                "see --worker-timeout)")


def _label(what: str, unit: Any, position: int) -> str:
    return f"{what} {unit if isinstance(unit, int) else position}"


def _run_tasks(client: Any, task: Callable[..., Any], units: list[Any], shared: tuple, retries: int,
               worker_timeout: float, what: str) -> Iterator[tuple[int, Any]]:
    run = uuid.uuid4().hex[:12]
    futures = {client.submit(run_unit_task, task, shared, unit, key=f"flaptaichi-{what}-{run}-{position}",
                             pure=False, retries=retries): position for position, unit in enumerate(units)}
    try:
        for future in _completed(client, futures, worker_timeout, what):
            position = futures.pop(future)
            try:
                # result() also waits for a result recomputed because its worker died after finishing it
                chunk = future.result()
            except (KeyboardInterrupt, SystemExit, GeneratorExit):
                raise
            except BaseException as exc:  # the task's error after its retries, KilledWorker, cancelled
                yield from _finished(futures)  # keep what has already finished (the caller saves it), then stop
                raise TaskFailed(f"{_label(what, units[position], position)} failed on the cluster after "
                                 f"{retries + 1} tries: {_one_line(exc)}") from None
            future.release()
            yield position, chunk
    finally:
        if futures:
            client.cancel(list(futures))


def _finished(futures: dict[Any, int]) -> Iterator[tuple[int, Any]]:
    for future in [f for f in futures if f.status == "finished"]:
        position = futures.pop(future)
        try:
            value = future.result(timeout=60)
        except Exception:
            continue
        yield position, value


@contextlib.contextmanager
def open_executor(scheduler: str | None, worker_timeout: float = WORKER_TIMEOUT_S) -> Iterator[Any]:
    """The run.units.Executor of a job: in this process without `scheduler`, else a DaskSource (local:N or
    tcp://HOST:PORT), its connection and any local cluster closed at the end. `scheduler` is checked (address,
    Dask installed, transport) before any work."""
    from flaptaichi.run.units import IN_PROCESS

    if scheduler is None:
        yield IN_PROCESS
        return
    parse_scheduler(scheduler)
    require_dask()
    check_transport(scheduler)
    with dask_source(scheduler, worker_timeout=worker_timeout) as source:
        yield source
