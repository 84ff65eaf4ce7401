"""``tosscatch warmup``: compile every numba kernel of a pizza run into numba's cache, once.

A fresh install compiles the kernels on their first call (about 14 s of CPU time on a 2-core
machine, most of a first ``tosscatch pizza``); run once after install, this command compiles
them in ``--workers`` parallel processes instead, so that the first run only loads them.
(Without it, ``tosscatch plan`` and ``tosscatch pizza`` do not wait for the catch planner's
kernels: they run them interpreted while a child process compiles them.)
Prints a line per kernel (compiled, or loaded when already cached), then the time taken and
where the cache lives. Exit codes: 0 every kernel is in the cache; 1 a worker failed (the
kernels it did not compile are compiled by the first run that needs them); 2 bad input;
130/143 interrupted (the workers are stopped; the cache stays usable).
"""

from __future__ import annotations

import argparse
import os

HELP = "compile the numba kernels of a pizza run into numba's cache (once after install)"

MAX_WORKERS = 6  # the kernels form 6 groups, each compiled in one process


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--workers",
        type=int,
        default=None,
        help=f"parallel processes, 1 to {MAX_WORKERS} (default: the CPU count, at most "
        f"{MAX_WORKERS})",
    )


def run(args: argparse.Namespace) -> int:
    from tosscatch._warmup import KernelReport, warm_up
    from tosscatch.errors import InputError

    workers = args.workers if args.workers is not None else (os.cpu_count() or 1)
    if args.workers is not None and not 1 <= args.workers <= MAX_WORKERS:
        raise InputError("--workers", f"must be an integer in [1, {MAX_WORKERS}], got {workers}")
    workers = min(workers, MAX_WORKERS)

    def show(kernel: KernelReport) -> None:
        what = f"compiled ({kernel.compiled} numba functions)" if kernel.compiled else "cached"
        print(f"{kernel.label:<58} {what:<30} {kernel.seconds:6.2f} s", flush=True)

    report = warm_up(workers, progress=show)
    compiled = sum(k.compiled for k in report.kernels)
    print(
        f"warmup: {len(report.kernels)} kernels ({compiled} numba functions compiled) in "
        f"{report.seconds:.1f} s on {report.workers} processes"
    )
    for path in report.cache_paths:
        print(f"cache: {path}")
    for failure in report.failures:
        print(f"warmup: failed: {failure}")
    return 1 if report.failures else 0
