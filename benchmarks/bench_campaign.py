"""Benchmark ``campaign_throughput``: runs per second of a campaign of the default pizza run.

Ours: ``run_campaign`` of default pizza runs (each its own seed from the campaign's
``SeedSequence``) on the campaign's local Dask cluster of 1 and of 2 worker processes,
timed from the first task submitted to the last row recorded (the cluster's start is
reported apart, ``startup_*_s``; the workers' warm-up is outside both). Baseline:
the same runs' scenario called in a loop in this process (``run_pizza`` on each run's
configuration), after one warm run, with no cluster alive. The three are measured in
interleaved rounds and the medians kept, so that a change of the machine's load hits all
three alike.

``median_s`` is ours per run on 1 worker, ``baseline_median_s`` the loop's per run: their
ratio is 1 + the engine's per-run overhead (DESIGN.md target: within 10 %, ratio <= 1.1).
``scaling_efficiency = rate_2 / (2 rate_1)`` (target >= 0.8 on 2 cores).
``dispatch_overhead`` splits the engine's own share off: per run on 1 worker against the
median time a run spent inside its task on the worker (scheduling, transfer, the row).

Those are wall-clock ratios: on a shared machine they also measure the load. The CPU
accounting beside them does not: ``engine_overhead_cpu`` is the CPU time of every process
of the campaign (this driver with the scheduler, the nannies, the workers) per run on 1
worker against the loop's CPU time per run, i.e. the CPU the engine adds to a run;
``cpu_per_run_2_vs_1`` the same per-run CPU on 2 workers against 1 (1: no extra cost per
run on more workers). ``cores_obtained_*`` is that CPU time over the wall time: how many
cores the machine gave the campaign. With Linux's autogroup scheduling
(``sched_autogroup``, reported) every process of a session shares one session's CPU
share, so on a loaded machine two workers get far less than two cores and the wall-clock
scaling efficiency measures the other sessions' load, not the engine.
``busy_fraction_2_workers`` is the time runs spent in their tasks over twice the 2-worker
campaign's wall time (below 1: a worker waited, e.g. for the last run of the other).
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

import psutil

from tosscatch.campaigns import CampaignProgress, parse_spec, run_campaign, run_tasks
from tosscatch.campaigns.engine import local_cluster
from tosscatch.campaigns.spec import scenario_config
from tosscatch.scenarios.pizza import run_pizza

#: Runs per worker and round: a default run takes about 5 s of CPU on the project's
#: 2-core machine, so 4 runs keep a measurement about 20 s of CPU, well above the
#: engine's per-task costs (milliseconds).
RUNS_PER_WORKER = 4
ROUNDS = 3


def _tree_cpu_s(procs: list[psutil.Process]) -> float:
    """CPU time [s] (user + system) of ``procs``; a process that ended adds nothing."""
    total = 0.0
    for p in procs:
        try:
            t = p.cpu_times()
        except psutil.NoSuchProcess:
            continue
        total += t.user + t.system
    return total


def _campaign(runs: int, seed: int, scheduler: str, out: Path) -> dict[str, float]:
    """A campaign on the cluster at ``scheduler``: wall and CPU time per run, the median
    time a run spent inside its task (the table's ``wall_s``) and the sum of those."""
    spec = parse_spec({"scenario": "pizza", "runs": runs, "seed": seed})
    last: list[CampaignProgress] = []
    me = psutil.Process()
    procs = [me, *me.children(recursive=True)]
    cpu0 = _tree_cpu_s(procs)
    result = run_campaign(spec, out, scheduler=scheduler, progress=last.append)
    cpu = _tree_cpu_s(procs) - cpu0
    if last[-1].ran != runs or result.errors:
        raise RuntimeError(f"the campaign did not finish cleanly: {result.summary['counts']}")
    in_task = result.table.column("wall_s").to_pylist()
    wall = last[-1].elapsed_s
    return {
        "per_run_s": wall / runs,
        "cpu_per_run_s": cpu / runs,
        "cores": cpu / wall,
        "in_task_s": statistics.median(in_task),
        "busy": sum(in_task) / wall,
    }


def _loop(runs: int, seed: int) -> tuple[float, float]:
    """Wall and CPU time per run of the runs called in a loop in this process [s]."""
    spec = parse_spec({"scenario": "pizza", "runs": runs, "seed": seed})
    configs = [scenario_config(task) for task in run_tasks(spec)]
    t0, c0 = time.perf_counter(), time.process_time()
    for config in configs:
        run_pizza(config)
    return (time.perf_counter() - t0) / runs, (time.process_time() - c0) / runs


def _autogroup() -> str:
    try:
        return (
            "on"
            if Path("/proc/sys/kernel/sched_autogroup_enabled").read_text()[0] == "1"
            else "off"
        )
    except OSError:
        return "unknown"


def _rounds(
    n: int,
) -> tuple[list[tuple[float, float]], dict[int, list[dict[str, float]]], dict[int, list[float]]]:
    loop: list[tuple[float, float]] = []
    runs: dict[int, list[dict[str, float]]] = {1: [], 2: []}
    startup: dict[int, list[float]] = {1: [], 2: []}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(ROUNDS):
            loop.append(_loop(n, seed=r))
            for workers in (1, 2):
                # one cluster at a time: idle workers of another cluster cost nothing, but
                # two clusters in one driver measured half the 2-worker rate
                t0 = time.perf_counter()
                cluster = local_cluster(workers)
                startup[workers].append(time.perf_counter() - t0)
                try:
                    out = Path(tmp) / f"{workers}-{r}"
                    runs[workers].append(_campaign(workers * n, r, cluster.scheduler_address, out))
                finally:
                    cluster.close()
    return loop, runs, startup


def bench_campaign_throughput() -> dict[str, Any]:
    run_pizza(
        scenario_config(run_tasks(parse_spec({"scenario": "pizza", "runs": 1, "seed": 0}))[0])
    )
    load_before = os.getloadavg()[0]
    loop, runs, startup = _rounds(RUNS_PER_WORKER)

    def med(workers: int, key: str) -> float:
        return statistics.median(m[key] for m in runs[workers])

    per_loop = statistics.median(w for w, _ in loop)
    cpu_loop = statistics.median(c for _, c in loop)
    per_one, per_two = med(1, "per_run_s"), med(2, "per_run_s")
    return {
        "median_s": per_one,
        "baseline": "the scenario called in a loop in one process (per run)",
        "baseline_median_s": per_loop,
        "runs_per_s_loop": 1.0 / per_loop,
        "runs_per_s_1_worker": 1.0 / per_one,
        "runs_per_s_2_workers": 1.0 / per_two,
        "scaling_efficiency": per_one / (2.0 * per_two),
        "target_scaling_efficiency": 0.8,
        "engine_overhead": per_one / per_loop - 1.0,
        "engine_overhead_spread": [
            min(m["per_run_s"] for m in runs[1]) / max(w for w, _ in loop) - 1.0,
            max(m["per_run_s"] for m in runs[1]) / min(w for w, _ in loop) - 1.0,
        ],
        "target_engine_overhead": 0.1,
        "run_in_task_1_worker_s": med(1, "in_task_s"),
        "dispatch_overhead": per_one / med(1, "in_task_s") - 1.0,
        "loop_cpu_per_run_s": cpu_loop,
        "engine_overhead_cpu": med(1, "cpu_per_run_s") / cpu_loop - 1.0,
        "cpu_per_run_2_vs_1": med(2, "cpu_per_run_s") / med(1, "cpu_per_run_s"),
        "cores_obtained_loop": cpu_loop / per_loop,
        "cores_obtained_1_worker": med(1, "cores"),
        "cores_obtained_2_workers": med(2, "cores"),
        "busy_fraction_2_workers": med(2, "busy") / 2.0,
        "sched_autogroup": _autogroup(),
        "load_1min_before_after": [load_before, os.getloadavg()[0]],
        "startup_1_worker_s": statistics.median(startup[1]),
        "startup_2_workers_s": statistics.median(startup[2]),
        "runs_per_worker": RUNS_PER_WORKER,
        "rounds": ROUNDS,
    }


BENCHMARKS = {"campaign_throughput": bench_campaign_throughput}
