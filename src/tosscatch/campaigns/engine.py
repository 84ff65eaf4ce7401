"""Campaigns on ``dask.distributed``: one task per run, rows streamed to disk as they finish.

**Cluster.** By default a :class:`distributed.LocalCluster` on this machine: ``workers``
processes (default: one per core this process may use) with one thread each, scheduler,
workers and dashboard bound to 127.0.0.1 only (the dashboard needs ``bokeh``, on a free
port, printed). With
``scheduler="tcp://host:port"`` the campaign connects to an existing cluster instead
(``dask scheduler`` on one machine, ``dask worker tcp://host:port --nthreads 1`` on each
machine, every one with tosscatch installed); the connection must succeed, and a worker
must have joined, within ``connect_timeout`` seconds, or the campaign stops with a
``--scheduler`` error instead of waiting. The local cluster's timers are slowed
(:data:`QUIET_CLUSTER`); give a remote one the same settings in the environment of
``dask scheduler`` and ``dask worker``: ``DASK_DISTRIBUTED__ADMIN__TICK__INTERVAL=1s``,
``DASK_DISTRIBUTED__ADMIN__SYSTEM_MONITOR__INTERVAL=5s``,
``DASK_DISTRIBUTED__WORKER__MEMORY__MONITOR_INTERVAL=5s``.

**Compiled kernels.** Before the first task every worker runs
:func:`~tosscatch.campaigns.runs.warm_up` once, which loads the planner's numba kernels
from numba's on-disk cache (``__pycache__`` beside ``tosscatch/planning/catch/_kernels/``, or
``NUMBA_CACHE_DIR``): the first process to need them on a machine compiles them (about
6 s) and writes the cache, every other worker process of that machine loads them from it
(well under a second). A worker restarted after a crash loads them in its first run.

**Nothing lost.** Runs are independent tasks, as many in flight as the cluster has worker
threads (recounted every second), so no run waits on a worker behind another: a worker that
dies takes only its own run with it. A run that raises comes back as a row with status
``"error"`` and its message. A run whose worker dies (``KilledWorker``: our
LocalCluster's scheduler allows 0 deaths per task, a remote scheduler its own
``distributed.scheduler.allowed-failures``) is submitted again, up to ``spec.retries``
times, then recorded as ``"error"`` with the cause. Rows
are appended to the partial folder's Parquet parts at least every ``flush_interval``
seconds and on any exit (an interrupt too), so a killed campaign loses at most that much
work and ``resume=True`` runs only the missing indices.
"""

from __future__ import annotations

import importlib.util
import logging
import os
import re
import time
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pyarrow as pa

from tosscatch.campaigns.report import summarise
from tosscatch.campaigns.runs import Runner, error_row, execute, warm_up
from tosscatch.campaigns.spec import CampaignSpec, RunTask, run_tasks
from tosscatch.campaigns.store import CampaignFolder
from tosscatch.errors import CampaignError

logger = logging.getLogger(__name__)

__all__ = [
    "CONNECT_TIMEOUT_S",
    "QUIET_CLUSTER",
    "CampaignProgress",
    "CampaignResult",
    "available_cores",
    "run_campaign",
]

#: How long a connection to ``--scheduler`` may take before the campaign gives up [s].
CONNECT_TIMEOUT_S = 10.0
#: Upper bound on ``workers`` of a local cluster.
MAX_WORKERS = 256

_ADDRESS = re.compile(r"^(tcp|tls)://[^\s:/]+:\d{1,5}$")


def available_cores() -> int:
    """Cores this process may run on (its CPU affinity where the OS reports it)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


@dataclass(frozen=True)
class CampaignProgress:
    """A progress report, after connecting and after every finished run.

    Attributes:
        done: rows recorded, including those found on resume.
        total: the campaign's runs.
        ran: runs finished in this session.
        elapsed_s: wall time since the first task was submitted [s].
        workers: worker processes connected.
        dashboard: the Dask dashboard's address, or ``None``.
    """

    done: int
    total: int
    ran: int
    elapsed_s: float
    workers: int
    dashboard: str | None

    @property
    def rate(self) -> float:
        """Runs per second in this session (0 before the first)."""
        return self.ran / self.elapsed_s if self.elapsed_s > 0 and self.ran else 0.0

    @property
    def eta_s(self) -> float | None:
        """Estimated time left [s] at the current rate, ``None`` before the first run."""
        rate = self.rate
        return (self.total - self.done) / rate if rate > 0 else None


@dataclass(frozen=True)
class CampaignResult:
    """A finished campaign.

    Attributes:
        path: the campaign folder.
        table: all rows, by index (the folder's ``runs.parquet``).
        summary: the folder's ``summary.json`` content (without the folder's own keys).
        ran: runs executed in this session (the rest were found on resume).
        retried: resubmissions after a worker died.
        timing: ``wall_s`` of this session, ``workers``, ``warm_up_s`` per worker.
    """

    path: Path
    table: pa.Table
    summary: dict[str, Any]
    ran: int
    retried: int
    timing: dict[str, Any] = field(default_factory=dict)

    @property
    def errors(self) -> int:
        """Rows with status ``"error"``."""
        return int(self.summary["counts"].get("error", 0))


def _check_workers(workers: int | None) -> int:
    if workers is None:
        return available_cores()
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= MAX_WORKERS:
        raise CampaignError(
            "--workers", f"must be an integer in [1, {MAX_WORKERS}], got {workers!r}"
        )
    return workers


@contextmanager
def _client(
    workers: int | None, scheduler: str | None, connect_timeout: float
) -> Iterator[tuple[Any, str | None]]:
    """A connected ``distributed.Client`` and the dashboard address (module docstring)."""
    from distributed import Client

    if scheduler is not None:
        if not _ADDRESS.match(scheduler):
            raise CampaignError("--scheduler", f"must look like tcp://host:port, got {scheduler!r}")
        try:
            client = Client(scheduler, timeout=connect_timeout)
        except (OSError, TimeoutError) as err:
            raise CampaignError(
                "--scheduler", f"cannot reach {scheduler} within {connect_timeout:g} s ({err})"
            ) from err
        try:
            client.wait_for_workers(1, timeout=connect_timeout)
        except (OSError, TimeoutError) as err:
            client.close()
            raise CampaignError(
                "--scheduler", f"no worker joined {scheduler} within {connect_timeout:g} s"
            ) from err
        try:
            yield client, _dashboard(client, local=False)
        finally:
            client.close()
        return
    n = _check_workers(workers)
    cluster = local_cluster(n)
    try:
        client = Client(cluster, timeout=connect_timeout)
        try:
            yield client, _dashboard(client, local=True)
        finally:
            client.close()
    finally:
        cluster.close()


#: Dask settings that keep a cluster's own timers from competing with the runs. Dask's
#: defaults wake every process's event loop every 20 ms (the tick that watches for a
#: blocked loop), sample the system every 0.5 s and each worker's memory every 0.1 s.
#: Each wake-up in a worker needs the GIL, which the run's thread then gives up, and each
#: costs CPU on cores the runs need. Measured with a 1-worker LocalCluster on this
#: project's shared 2-core test machine (CPU seconds of the driver, nanny and worker per
#: wall second): idle 0.046-0.062 with the defaults against 0.010-0.011 with these;
#: beside a default pizza run 0.044-0.053 against 0.018-0.020, i.e. 5-25 % of the run's
#: own CPU time against about 3 % (the more loaded the machine, the longer a run's wall
#: time and the larger the share). Nothing in a campaign needs finer intervals: the tick
#: only feeds the "event loop unresponsive" warning, the system monitor the dashboard's
#: system page, and the memory monitor's 5 s is short against the seconds a run takes to
#: grow its memory. A remote cluster is started with its own settings (module docstring).
QUIET_CLUSTER: dict[str, object] = {
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "5s",
}


def local_cluster(workers: int) -> Any:
    """The campaign's :class:`distributed.LocalCluster` (module docstring), started.

    ``workers`` processes of one thread, everything on 127.0.0.1 (the scheduler's HTTP
    server, the dashboard when ``bokeh`` is installed, on a free port), a scheduler that
    allows no worker death per task (the campaign retries by itself) and queues tasks on
    the scheduler, not on the workers; the workers' profiler off and the timers of
    :data:`QUIET_CLUSTER`.
    """
    import dask
    from distributed import LocalCluster

    # saturation 1: a worker holds only the run it executes, so a worker that dies takes
    # no queued bystander down with it (each would cost a retry)
    # the workers' statistical profiler samples the run's thread every 10 ms, which costs a
    # Python-bound run a few per cent: off (the dashboard's profile page stays empty)
    settings = {
        "distributed.scheduler.allowed-failures": 0,
        "distributed.scheduler.worker-saturation": 1.0,
        "distributed.worker.profile.enabled": False,
        **QUIET_CLUSTER,
    }
    with dask.config.set(settings):
        return LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            scheduler_port=0,
            dashboard_address="127.0.0.1:0",
            silence_logs=logging.ERROR,
        )


def _dashboard(client: Any, local: bool) -> str | None:
    """The dashboard's address; ``None`` when there is none (locally: without ``bokeh``)."""
    if local and importlib.util.find_spec("bokeh") is None:
        return None
    try:
        services = client.scheduler_info().get("services", {})
        return str(client.dashboard_link) if "dashboard" in services else None
    except (AttributeError, KeyError, OSError):
        return None


def run_campaign(
    spec: CampaignSpec,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    progress: Callable[[CampaignProgress], None] | None = None,
    figures: Callable[[Path, Mapping[str, Any]], list[str]] | None = None,
    runner: Runner | None = None,
    connect_timeout: float = CONNECT_TIMEOUT_S,
    flush_interval: float = 2.0,
) -> CampaignResult:
    """Run every missing run of ``spec`` and write the campaign folder ``out``.

    Args:
        spec: the campaign.
        out: the campaign folder (module docstring of :mod:`tosscatch.campaigns.store`).
        workers: processes of the local cluster (default: one per core); not with
            ``scheduler``.
        scheduler: address of an existing Dask scheduler, ``tcp://host:port``.
        resume: continue the unfinished campaign at ``out`` (or extend a finished one).
        progress: called with a :class:`CampaignProgress` after every run.
        figures: writes the figures into the folder it is given, returns their names.
        runner: the scenario function (tests inject failures); default the spec's scenario.
        connect_timeout: seconds to reach ``scheduler``.
        flush_interval: most seconds a finished row waits in memory before it is written.

    Raises:
        CampaignError: invalid ``workers``/``scheduler``, an unreachable or lost scheduler,
            a sampled configuration the scenario rejects, a resume that does not match.
        OutputError: ``out`` cannot be written or holds other files.
    """
    if workers is not None and scheduler is not None:
        raise CampaignError("--workers", "give either --workers or --scheduler, not both")
    if workers is not None:
        _check_workers(workers)
    tasks = run_tasks(spec)  # every sampled configuration checked before anything runs
    folder = CampaignFolder(out, spec, resume=resume)
    recorded = folder.done()
    have = set(recorded.column("index").to_pylist())
    missing = [t for t in tasks if t.index not in have]
    t_start = time.perf_counter()
    ran = retried = 0
    timing: dict[str, Any] = {"workers": 0, "warm_up_s": {}}
    if missing:
        with _client(workers, scheduler, connect_timeout) as (client, dashboard):
            n_workers = len(client.nthreads())
            timing["workers"] = n_workers
            timing["dashboard"] = dashboard
            try:
                timing["warm_up_s"] = client.run(warm_up)
            except Exception as err:
                raise CampaignError(
                    "--scheduler" if scheduler else "--workers",
                    f"the workers cannot run the scenario: {type(err).__name__}: {err}",
                ) from err
            ran, retried = _run(
                client,
                missing,
                spec,
                folder,
                runner,
                progress,
                flush_interval,
                done0=len(have),
                workers=n_workers,
                dashboard=dashboard,
            )
        recorded = folder.done()
    timing["wall_s"] = time.perf_counter() - t_start
    summary = summarise(spec, recorded)
    summary["session"] = {"ran": ran, "resumed_rows": len(have), "retried": retried, **timing}
    path = folder.finish(recorded, summary, figures)
    return CampaignResult(path, recorded, summary, ran, retried, timing)


def _run(
    client: Any,
    tasks: list[RunTask],
    spec: CampaignSpec,
    folder: CampaignFolder,
    runner: Runner | None,
    progress: Callable[[CampaignProgress], None] | None,
    flush_interval: float,
    *,
    done0: int,
    workers: int,
    dashboard: str | None,
) -> tuple[int, int]:
    """Submit ``tasks``, collect rows as they finish, retry runs whose worker died."""
    from distributed import as_completed
    from distributed.client import FutureCancelledError
    from distributed.scheduler import KilledWorker

    def slots() -> int:  # worker threads now (a cluster may grow or shrink)
        return max(1, sum(client.nthreads().values()))

    window, last_window = slots(), time.perf_counter()
    queue = list(reversed(tasks))
    buffer: list[dict[str, Any]] = []
    last_flush = time.perf_counter()
    t0 = time.perf_counter()
    ran = retried = 0
    pending: dict[Any, RunTask] = {}

    def submit(task: RunTask) -> Any:
        key = f"tosscatch-run-{task.index}-attempt-{task.attempt}-{os.getpid()}"
        fut = client.submit(execute, task, runner, key=key, pure=False)
        pending[fut] = task
        return fut

    completed = as_completed([submit(queue.pop()) for _ in range(min(window, len(queue)))])
    if progress is not None:
        progress(CampaignProgress(done0, spec.runs, 0, 0.0, workers, dashboard))
    try:
        for fut in completed:
            task = pending.pop(fut)
            row = None
            if fut.status == "finished":
                row = fut.result()
            else:
                try:
                    err = fut.exception()
                except FutureCancelledError as cancelled:
                    raise CampaignError(
                        "--scheduler", f"lost the cluster ({cancelled}); continue with --resume"
                    ) from cancelled
                if isinstance(err, KilledWorker):
                    if task.attempt <= spec.retries:
                        retried += 1
                        logger.warning("run %d: its worker died; retrying", task.index)
                        completed.add(submit(_next_attempt(task)))
                    else:
                        row = error_row(
                            task,
                            f"KilledWorker: the worker died running it {task.attempt} times "
                            f"(retries = {spec.retries})",
                            task.attempt,
                            None,
                        )
                else:  # raised outside the run itself (e.g. the task could not be unpickled)
                    row = error_row(task, f"{type(err).__name__}: {err}", task.attempt, None)
            fut.release()
            if row is not None:
                buffer.append(row)
                ran += 1
            now = time.perf_counter()
            if now - last_window > 1.0:
                window, last_window = slots(), now
            while queue and len(pending) < window:
                completed.add(submit(queue.pop()))
            if buffer and (now - last_flush >= flush_interval or not pending):
                folder.append(buffer)
                buffer, last_flush = [], now
            if progress is not None and row is not None:
                progress(
                    CampaignProgress(done0 + ran, spec.runs, ran, now - t0, workers, dashboard)
                )
    finally:
        folder.append(buffer)  # whatever finished is kept, on an interrupt too
        for fut in pending:
            fut.cancel()
    return ran, retried


def _next_attempt(task: RunTask) -> RunTask:
    from dataclasses import replace

    return replace(task, attempt=task.attempt + 1)
