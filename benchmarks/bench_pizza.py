"""Benchmark ``pizza_scenario``: the full default pizza run (toss, flight, replanning, catch).

Baseline: real time, i.e. the simulated duration of the run (toss start to the catch). So
``ratio = wall time / simulated time = 1 / real_time_factor``; the DESIGN.md target is a
real-time factor of at least 20 (ratio <= 0.05). The entry also reports how the wall time
splits into planning (catch planning and plan sampling), control (catch controller and the
manipulability gradient), dynamics (``dynamics_terms`` and the arm integration), the toss
phase (its own controller and DAE), the true flight and sensing (camera and estimator).

``pizza_first_run``: the first :func:`run_pizza` of a fresh process with an empty numba cache
(``NUMBA_CACHE_DIR`` a new temporary folder: every kernel the run uses is compiled, what a
newcomer's first ``tosscatch pizza`` pays), against the first run of a second fresh process
that loads the kernels from that cache. Imports are excluded from both; each reports its
real-time factor and the number of numba compilations it made (0 with the cache warm). Two
more first runs, each with a new empty cache: with the catch planner's kernels compiled by a
child process during the toss (``background_*``, what ``tosscatch pizza`` does; the
compilations counted are this process's), and after ``tosscatch warmup`` filled the cache
(``warmup_s`` its wall time on 2 processes, ``after_warmup_*`` the run).
"""

from __future__ import annotations

import statistics
import tempfile
import time
from typing import Any

from benchmarks._timing import fresh_process
from tosscatch.scenarios.pizza import PizzaConfig, PizzaResult, run_pizza


def bench_pizza_scenario(repeat: int = 3) -> dict[str, Any]:
    config = PizzaConfig()
    run_pizza(config)  # warm: imports, caches
    walls: list[float] = []
    last: PizzaResult | None = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        last = run_pizza(config)
        walls.append(time.perf_counter() - t0)
    assert last is not None
    median = statistics.median(walls)
    simulated = float(last.timing.simulated_s)
    shares = last.timing.shares
    return {
        "median_s": median,
        "baseline": "real time (simulated duration of the run)",
        "baseline_median_s": simulated,
        "real_time_factor": simulated / median,
        "target_real_time_factor": 20.0,
        "status": last.status,
        "share_planning": shares.get("planning", 0.0),
        "share_control": shares.get("control", 0.0),
        "share_dynamics": shares.get("dynamics", 0.0),
        "share_toss": shares.get("toss", 0.0),
        "share_flight": shares.get("flight", 0.0),
        "share_sensing": shares.get("sensing", 0.0),
        "share_other": shares.get("other", 0.0),
        "control_steps": round(
            (simulated - (last.catch.t_release if last.catch else 0.0)) * 1000.0
        ),
    }


_FIRST_RUN = """
import contextlib, sys, time
from numba.core import event
compiled = [0]  # numba compilations (one per kernel and signature, nested ones included)
class Count(event.Listener):
    def on_start(self, e):
        pass
    def on_end(self, e):
        compiled[0] += 1
event.register("numba:compile", Count())
from tosscatch._warmup import BackgroundCompile
from tosscatch.scenarios.pizza import run_pizza
t0 = time.perf_counter()
with BackgroundCompile() if sys.argv[1] == "background" else contextlib.nullcontext():
    result = run_pizza(None)
print(time.perf_counter() - t0, result.timing.simulated_s, compiled[0])
"""

_WARMUP = """
import time
from tosscatch._warmup import warm_up
t0 = time.perf_counter()
report = warm_up(2)
print(time.perf_counter() - t0, len(report.failures))
"""


def _first_run(cache: str, mode: str = "alone") -> tuple[float, float, int]:
    """(wall [s], simulated [s], numba compilations of this process) of the first run of a
    fresh process using numba cache ``cache``; ``mode`` ``background``: with the planner's
    kernels compiled by a child process during the toss (as ``tosscatch pizza`` does)."""
    wall, simulated, compiled = fresh_process(_FIRST_RUN, cache, mode)[-3:]
    return float(wall), float(simulated), int(compiled)


def bench_pizza_first_run() -> dict[str, Any]:
    """Four fresh processes: an empty cache, alone and with the background compile; a cache
    filled by ``tosscatch warmup``; the cache warm (the baseline)."""
    with tempfile.TemporaryDirectory() as cache:
        cold, simulated, compiled = _first_run(cache)
        warm, _, loaded = _first_run(cache)
    with tempfile.TemporaryDirectory() as cache:
        background, _, compiled_bg = _first_run(cache, "background")
    with tempfile.TemporaryDirectory() as cache:
        warmup_s, failures = (float(x) for x in fresh_process(_WARMUP, cache)[-2:])
        after, _, compiled_after = _first_run(cache)
    return {
        "median_s": cold,
        "baseline": "the first run of a fresh process with the kernels cached",
        "baseline_median_s": warm,
        "compile_s": cold - warm,
        "compilations_empty_cache": compiled,
        "compilations_cached": loaded,
        "real_time_factor_empty_cache": simulated / cold,
        "real_time_factor_cached": simulated / warm,
        "background_s": background,
        "background_ratio": background / warm,
        "background_compile_s": background - warm,
        "compilations_background": compiled_bg,
        "warmup_s": warmup_s,
        "warmup_failures": int(failures),
        "after_warmup_s": after,
        "after_warmup_ratio": after / warm,
        "compilations_after_warmup": compiled_after,
    }


BENCHMARKS = {"pizza_scenario": bench_pizza_scenario, "pizza_first_run": bench_pizza_first_run}
