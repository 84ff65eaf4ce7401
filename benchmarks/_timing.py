"""Timing helpers shared by the benchmarks: medians of repeated wall-clock measurements."""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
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
