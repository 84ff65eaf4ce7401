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
real-time factor and the number of numba compilations it made (0 with the cache warm).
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
import time
from numba.core import event
compiled = [0]  # numba compilations (one per kernel and signature, nested ones included)
class Count(event.Listener):
    def on_start(self, e):
        pass
    def on_end(self, e):
        compiled[0] += 1
event.register("numba:compile", Count())
from tosscatch.scenarios.pizza import run_pizza
t0 = time.perf_counter()
result = run_pizza(None)
print(time.perf_counter() - t0, result.timing.simulated_s, compiled[0])
"""


def _first_run(cache: str) -> tuple[float, float, int]:
    """(wall [s], simulated [s], numba compilations) of the first run of a fresh process
    using numba cache ``cache``."""
    wall, simulated, compiled = fresh_process(_FIRST_RUN, cache)[-3:]
    return float(wall), float(simulated), int(compiled)


def bench_pizza_first_run() -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as cache:
        cold, simulated, compiled = _first_run(cache)
        warm, _, loaded = _first_run(cache)
    return {
        "median_s": cold,
        "baseline": "the first run of a fresh process with the kernels cached",
        "baseline_median_s": warm,
        "compile_s": cold - warm,
        "compilations_empty_cache": compiled,
        "compilations_cached": loaded,
        "real_time_factor_empty_cache": simulated / cold,
        "real_time_factor_cached": simulated / warm,
    }


BENCHMARKS = {"pizza_scenario": bench_pizza_scenario, "pizza_first_run": bench_pizza_first_run}
