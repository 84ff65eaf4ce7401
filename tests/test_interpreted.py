"""The first plan without waiting for numba: interpreted twins while a child compiles.

Each test runs a fresh process with its own empty numba cache (``NUMBA_CACHE_DIR`` a
temporary folder), counts numba compilations there as ``tests/test_warmup.py`` does (one
``numba:compile`` event per function and signature), and compares with the compiled kernels
of this process. A child that only sleeps stands in for the compiling child where a test
needs every call interpreted (a real child could end first on a fast machine, and the
comparison would then be of the compiled kernels with themselves).
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from test_warmup import COUNT_COMPILATIONS, _processes_using
from tosscatch._warmup import GROUPS, PLANNER_GROUPS, _claim, _lock_path

ROOT = Path(__file__).resolve().parents[1]

#: Count numba's compilations in the fresh process (``compiled``), then the test's own lines.
_PRELUDE = (
    COUNT_COMPILATIONS
    + """
import json, sys, time
sys.path[:0] = ["tests", "."]
from tosscatch import _warmup
from test_interpreted import plans, translation
"""
)

_SLEEPER = """
_warmup._child_argv = lambda groups: [sys.executable, "-c", "import time; time.sleep(600)"]
with _warmup.BackgroundCompile(interpreted=True) as background:
    result = plans()
    still = background.compiling()
print(json.dumps({"result": result, "compiled": compiled, "still": still,
                  "twins": background.interpreted_calls}))
"""

_TRANSLATION = """
def overloads():
    return sum(len(k.dispatcher().signatures) for k in _warmup.GROUPS["translation"])
with _warmup.BackgroundCompile(("translation",), interpreted=True) as background:
    first, during = translation(), list(compiled)
    untouched = overloads() == 0
    while background.compiling():
        time.sleep(0.1)
    second = translation()
    loaded = overloads() > 0
print(json.dumps({"first": first, "second": second, "during": during, "after": compiled,
                  "untouched": untouched, "loaded": loaded,
                  "twins": background.interpreted_calls}))
"""

_FAILED = """
import logging
logging.basicConfig(level=logging.WARNING, stream=sys.stdout, format="log: %(message)s")
_warmup.GROUPS["no_such_group"] = _warmup.GROUPS["translation"]  # the child does not know it
with _warmup.BackgroundCompile(("no_such_group",), interpreted=True) as background:
    while background.compiling():
        time.sleep(0.1)
    result = translation()
print(json.dumps({"result": result, "compiled": compiled}))
"""


def plans() -> dict[str, Any]:
    """Plans of the benchmark's problem (stop, matched, a warm replan 5 ms later) and seeded
    envelope rotations, as JSON data (every float exact)."""
    from dataclasses import replace

    from benchmarks.bench_plan import PROBLEM, _replan_inputs

    from tosscatch.planning import plan_catch
    from tosscatch.planning.catch import sample_envelope, solve_rotation

    out: dict[str, Any] = {}
    for name, problem in (("stop", PROBLEM), ("matched", replace(PROBLEM, mode="matched"))):
        plan = plan_catch(problem)
        out[name] = _plan_data(plan)
        shifted, tool = _replan_inputs(plan, 5e-3)
        out[f"{name}_replan"] = _plan_data(plan.replan(shifted, tool, elapsed=5e-3))
    rng = np.random.default_rng(18)
    for i in range(6):
        sol = solve_rotation(sample_envelope(rng))
        t = np.linspace(0.0, sol.T, 7) if sol.status == "ok" else np.zeros(0)
        out[f"envelope_{i}"] = {
            "status": sol.status, "cost": sol.cost, "unknowns": sol.unknowns.tolist(),
            "iterations": sol.iterations, "states": sol.states(t).tolist(),
        }  # fmt: skip
    return out


def _plan_data(plan: Any) -> dict[str, Any]:
    data: dict[str, Any] = plan.to_dict()
    if plan.ok:
        s = plan.sample_many(np.linspace(0.0, plan.t_f, 9))
        data["samples"] = {
            "p": s.p_world.tolist(), "R": s.R_world_tool.tolist(), "dV": s.dV_body.tolist()
        }  # fmt: skip
    return data


def translation() -> dict[str, Any]:
    """The benchmark's translation with free t_f (the "translation" group's kernels only)."""
    from benchmarks.bench_plan import _translation

    sol = _translation()
    return {
        "status": sol.status, "t_f": sol.t_f, "cost": sol.cost,
        "coefficients": sol.coefficients.tolist(),
    }  # fmt: skip


def _fresh(cache: Path, script: str) -> tuple[dict[str, Any], str]:
    """The last stdout line of ``script`` (after the prelude) as JSON, and all of stdout."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    res = subprocess.run(
        [sys.executable, "-c", _PRELUDE + script], cwd=ROOT, env=env, capture_output=True,
        text=True, timeout=600,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    return json.loads(res.stdout.strip().splitlines()[-1]), res.stdout


def _leaves(x: Any, path: str = "") -> dict[str, Any]:
    """The numbers and strings of nested JSON data by path."""
    if isinstance(x, dict):
        return {k: v for key in x for k, v in _leaves(x[key], f"{path}.{key}").items()}
    if isinstance(x, list):
        return {k: v for i, e in enumerate(x) for k, v in _leaves(e, f"{path}[{i}]").items()}
    return {path: x}


def _largest_relative_difference(a: Any, b: Any) -> float:
    """The largest norm-wise relative difference ``max |x - y| / max |y|`` over the numeric
    quantities of two results (a quantity: its leaves with any index, e.g. every entry of a
    plan's sampled positions); a status, a shape or a key that differs fails. Two kinds of
    numbers are rounding noise around zero and are compared otherwise: a plan's recomputed
    ``residuals`` (each under the planner's tolerance, as both statuses say) are skipped, and
    a matched catch's ``end_relative_*`` twist (zero by the end conditions) is compared
    absolutely, in its unit [m/s, rad/s]."""
    la, lb = _leaves(a), _leaves(b)
    assert la.keys() == lb.keys()
    quantities: dict[str, list[tuple[float, float]]] = {}
    for key, x in la.items():
        y = lb[key]
        if isinstance(x, bool) or not isinstance(x, (int, float)):
            assert x == y, key
        elif ".residuals." not in key:
            quantities.setdefault(re.sub(r"\[\d+\]", "[*]", key), []).append((x, y))
    worst = 0.0
    for name, pairs in quantities.items():
        scale = 1.0 if ".end_relative" in name else max(abs(y) for _, y in pairs)
        worst = max(worst, max(abs(x - y) for x, y in pairs) / max(scale, 1e-300))
    return worst


def _identical_share(a: Any, b: Any) -> float:
    """The share of the numeric leaves that are bit-identical."""
    la, lb = _leaves(a), _leaves(b)
    numbers = [k for k, x in la.items() if isinstance(x, float)]
    return sum(la[k] == lb[k] for k in numbers) / max(len(numbers), 1)


def test_the_twins_plan_what_the_compiled_kernels_plan(tmp_path: Path) -> None:
    interpreted, _ = _fresh(tmp_path, _SLEEPER)
    assert interpreted["compiled"] == []  # every planner kernel ran as its twin
    assert interpreted["still"] and interpreted["twins"] > 0
    compiled = json.loads(json.dumps(plans()))
    assert interpreted["result"]["stop"]["status"] == "ok"
    assert interpreted["result"]["matched"]["status"] == "ok"
    difference = _largest_relative_difference(interpreted["result"], compiled)
    same = _identical_share(interpreted["result"], compiled)
    print(f"twins vs compiled: largest relative difference {difference:.3g}, {same:.0%} equal")
    assert difference <= 1e-12


def test_a_first_call_runs_interpreted_and_a_later_one_compiled(tmp_path: Path) -> None:
    out, _ = _fresh(tmp_path, _TRANSLATION)
    assert out["during"] == [] and out["untouched"] and out["twins"] > 0
    assert out["after"] == [], "the child's kernels were compiled here, not loaded"
    assert out["loaded"]  # the later call ran the compiled kernel, loaded from the cache
    assert out["first"]["status"] == "ok"
    assert _largest_relative_difference(out["first"], out["second"]) <= 1e-12
    assert _largest_relative_difference(out["second"], translation()) == 0.0


def test_a_failed_child_leaves_this_process_to_compile(tmp_path: Path) -> None:
    out, stdout = _fresh(tmp_path, _FAILED)
    assert "log: background compile failed (no_such_group: exit 1 KeyError" in stdout
    group = {f"{k.module}.{k.name}" for k in GROUPS["translation"]}
    assert group & set(out["compiled"])  # compiled here, as without the mode
    assert _largest_relative_difference(out["result"], translation()) == 0.0


def test_one_child_at_a_time_holds_a_cache_s_lock() -> None:
    path = _lock_path(PLANNER_GROUPS)
    start, fd = _claim(path)
    assert start and fd is not None
    child = subprocess.Popen(
        [sys.executable, "-c", "import sys; sys.stdin.read()"], stdin=subprocess.PIPE,
        pass_fds=(fd,),
    )  # fmt: skip
    os.close(fd)  # the child alone holds the lock now
    try:
        assert _claim(path) == (False, None)
    finally:
        assert child.stdin is not None
        child.stdin.close()
        child.wait()
    again, fd = _claim(path)
    assert again and fd is not None
    os.close(fd)


def test_a_cold_plan_command_leaves_its_child_to_fill_the_cache(tmp_path: Path) -> None:
    def plan() -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [sys.executable, "-m", "tosscatch.cli", "plan", str(ROOT / "examples" /
             "catch_problem.json")], cwd=ROOT, env=dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path)),
            capture_output=True, text=True, timeout=600,
        )  # fmt: skip

    cold = plan()
    assert cold.returncode == 0, cold.stderr[-2000:]
    assert len(_processes_using(tmp_path)) == 1  # the child outlives the command
    deadline = time.monotonic() + 600.0
    while _processes_using(tmp_path) and time.monotonic() < deadline:
        time.sleep(0.5)
    assert _processes_using(tmp_path) == []
    check, _ = _fresh(tmp_path, _IS_CACHED)
    assert check["compiled"] == [] and all(check["cached"])  # the child filled the cache
    warm = plan()
    assert warm.returncode == 0
    assert _largest_relative_difference(json.loads(cold.stdout), json.loads(warm.stdout)) <= 1e-12


_IS_CACHED = """
cached = [_warmup.is_cached(k) for g in _warmup.PLANNER_GROUPS for k in _warmup.GROUPS[g]]
print(json.dumps({"cached": cached, "compiled": compiled}))
"""
