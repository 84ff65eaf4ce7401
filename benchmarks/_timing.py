"""Timing helpers shared by the benchmarks: medians of repeated wall-clock measurements."""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any


def median_time(fn: Callable[[], Any], repeat: int = 7, number: int = 100) -> float:
    """Median over ``repeat`` rounds of the mean time [s] of ``number`` calls of ``fn``."""
    fn()  # warm caches and lazy imports outside the measurement
    rounds = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        rounds.append((time.perf_counter() - t0) / number)
    return statistics.median(rounds)


def fresh_process(script: str, numba_cache: str, *args: str) -> list[str]:
    """The whitespace-split stdout of ``script`` run with ``args`` by a fresh Python from the
    repository root with ``NUMBA_CACHE_DIR=numba_cache`` (a first call's compilation is then
    measured)."""
    env = dict(os.environ, NUMBA_CACHE_DIR=numba_cache)
    root = Path(__file__).resolve().parent.parent
    out = subprocess.run(
        [sys.executable, "-c", script, *args], cwd=root, env=env, capture_output=True,
        text=True, check=True,
    )  # fmt: skip
    return out.stdout.split()


def paired_median_times(
    fns: Sequence[Callable[[], Any]], repeat: int = 7, number: int = 100
) -> tuple[list[float], float]:
    """Medians [s] of ``fns`` timed in interleaved rounds, and the median over the rounds of
    ``fns[0]``'s time over ``fns[1]``'s.

    On a shared machine the load changes between two benchmarks timed one after the other;
    rounds that alternate (each the mean of ``number`` calls) see about the same load, so
    their ratio is steadier than the ratio of two medians taken minutes apart.
    """
    for fn in fns:
        fn()  # warm caches and lazy imports outside the measurement
    rounds: list[list[float]] = [[] for _ in fns]
    for _ in range(repeat):
        for fn, out in zip(fns, rounds, strict=True):
            t0 = time.perf_counter()
            for _ in range(number):
                fn()
            out.append((time.perf_counter() - t0) / number)
    ratio = statistics.median(a / b for a, b in zip(rounds[0], rounds[1], strict=True))
    return [statistics.median(r) for r in rounds], ratio
