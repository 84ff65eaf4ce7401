"""Compiling ahead (``tosscatch warmup``, the pizza run's background compile).

Every test uses its own empty numba cache (``NUMBA_CACHE_DIR`` a temporary folder) and fresh
processes, and counts numba compilations as ``benchmarks/bench_pizza.py`` does: one
``numba:compile`` event per function and signature, nested ones included. A kernel loaded from
the cache makes none.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tosscatch._warmup import GROUPS, PLANNER_GROUPS, share_out

ROOT = Path(__file__).resolve().parents[1]

#: The start of a script for a fresh process: ``compiled`` collects the module and name of
#: every function numba compiles from then on.
COUNT_COMPILATIONS = """
from numba.core import event
compiled = []
class Count(event.Listener):
    def on_start(self, e):
        pass
    def on_end(self, e):
        f = e.data["dispatcher"].py_func
        compiled.append(f"{f.__module__}.{f.__qualname__}")
event.register("numba:compile", Count())
"""

#: A default pizza run in a fresh process: its summary, then every compiled function's
#: module and name (one JSON document on the last line).
_RUN = (
    COUNT_COMPILATIONS
    + """
import contextlib, json, sys
from tosscatch._warmup import BackgroundCompile
from tosscatch.scenarios.pizza import run_pizza
with BackgroundCompile() if sys.argv[1] == "background" else contextlib.nullcontext():
    result = run_pizza(None)
print(json.dumps({"summary": result.summary(), "compiled": compiled}, default=str))
"""
)

_COMPILE_ALL = """
import json
from tosscatch._warmup import GROUPS, compile_group, is_cached
cached = [k.label for g in GROUPS.values() for k in g if is_cached(k)]
compiled = {r.label: r.compiled for g in GROUPS for r in compile_group(g)}
print(json.dumps({"cached": cached, "compiled": compiled}))
"""


def _env(cache: Path) -> dict[str, str]:
    return dict(os.environ, NUMBA_CACHE_DIR=str(cache))


def _python(cache: Path, *args: str, timeout: float = 600) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, *args], cwd=ROOT, env=_env(cache), capture_output=True, text=True,
        timeout=timeout,
    )  # fmt: skip


def _pizza(cache: Path, mode: str) -> dict:
    res = _python(cache, "-c", _RUN, mode)
    assert res.returncode == 0, res.stderr[-2000:]
    return json.loads(res.stdout.strip().splitlines()[-1])


def _without_clock(summary: dict) -> dict:
    """The summary without what depends on the wall clock (timing, creation time)."""
    return {k: v for k, v in summary.items() if k not in ("timing", "created_utc")}


def _processes_using(cache: Path) -> list[int]:
    """Pids of the processes whose environment names ``cache`` as numba's cache."""
    needle = f"NUMBA_CACHE_DIR={cache}\0".encode()
    pids = []
    for entry in Path("/proc").iterdir():
        try:
            if entry.name.isdigit() and needle in (entry / "environ").read_bytes():
                pids.append(int(entry.name))
        except OSError:  # gone, or another user's
            continue
    return pids


def test_the_groups_are_shared_out_whole_and_once() -> None:
    for workers in (1, 2, 3, 6, 9):
        shares = share_out(list(GROUPS), workers)
        assert sorted(g for share in shares for g in share) == sorted(GROUPS)
        assert len(shares) == min(workers, len(GROUPS))
    assert set(PLANNER_GROUPS) <= set(GROUPS)


def test_warmup_fills_a_fresh_cache_so_that_a_run_compiles_nothing(tmp_path: Path) -> None:
    res = _python(tmp_path, "-m", "tosscatch.cli", "warmup", "--workers", "2")
    assert res.returncode == 0, res.stderr[-2000:]
    kernels = sum(len(g) for g in GROUPS.values())
    assert res.stdout.count(" compiled (") == kernels, res.stdout
    assert f"cache: {tmp_path}" in res.stdout
    run = _pizza(tmp_path, "alone")
    assert run["compiled"] == [], "the warm-up missed these signatures"
    assert run["summary"]["status"] == "caught"


def test_background_compile_leaves_the_run_unchanged(tmp_path: Path) -> None:
    first = _pizza(tmp_path / "cache", "background")
    planner = tuple(k.module for g in PLANNER_GROUPS for k in GROUPS[g])
    own = [name for name in first["compiled"] if name.startswith(planner)]
    assert own == [], "the planner's kernels were compiled here, not in the child"
    assert any(name.startswith("tosscatch.grasp") for name in first["compiled"])  # cache empty
    warm = _pizza(tmp_path / "cache", "alone")
    assert warm["compiled"] == []  # the child's and this process's kernels were all cached
    assert _without_clock(first["summary"]) == _without_clock(warm["summary"])


def test_an_interrupted_warmup_leaves_a_usable_cache(tmp_path: Path) -> None:
    warmup = subprocess.Popen(
        [sys.executable, "-m", "tosscatch.cli", "warmup", "--workers", "2"], cwd=ROOT,
        env=_env(tmp_path), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    assert warmup.stdout is not None
    first = warmup.stdout.readline()  # one kernel is in the cache, the others under way
    assert " compiled (" in first, first
    warmup.send_signal(signal.SIGINT)
    _, err = warmup.communicate(timeout=60)
    assert warmup.returncode == 130, err
    assert err.strip().splitlines()[-1] == "interrupted"
    deadline = time.monotonic() + 10.0
    while _processes_using(tmp_path) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert _processes_using(tmp_path) == [], "a worker outlived the interrupted warm-up"
    again = _python(tmp_path, "-m", "tosscatch.cli", "warmup")
    assert again.returncode == 0, again.stderr[-2000:]
    label = first.split()[0]
    assert f"{label} " in again.stdout and "cached" in again.stdout.split(label)[1].split("\n")[0]
    after = _python(tmp_path, "-c", _COMPILE_ALL)
    assert after.returncode == 0, after.stderr[-2000:]
    report = json.loads(after.stdout)
    assert set(report["compiled"]) == set(report["cached"])
    assert set(report["compiled"].values()) == {0}


@pytest.mark.parametrize("workers", ["0", "7", "-1"])
def test_warmup_refuses_a_bad_worker_count(tmp_path: Path, workers: str) -> None:
    res = _python(tmp_path, "-m", "tosscatch.cli", "warmup", "--workers", workers, timeout=60)
    assert res.returncode == 2
    assert res.stderr.strip() == f"error: --workers: must be an integer in [1, 6], got {workers}"
    assert not any(tmp_path.iterdir())  # nothing compiled


def test_an_interrupted_pizza_run_stops_its_background_compile(tmp_path: Path) -> None:
    cache, out = tmp_path / "cache", tmp_path / "run"
    pizza = subprocess.Popen(
        [sys.executable, "-m", "tosscatch.cli", "pizza", "--out", str(out)], cwd=ROOT,
        env=_env(cache), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    deadline = time.monotonic() + 120.0
    while len(_processes_using(cache)) < 2 and time.monotonic() < deadline:
        time.sleep(0.1)  # until the background child runs
    assert len(_processes_using(cache)) == 2, "no background compile started"
    pizza.send_signal(signal.SIGINT)
    _, err = pizza.communicate(timeout=60)
    assert pizza.returncode == 130, err
    assert _processes_using(cache) == []
    assert not out.exists()
