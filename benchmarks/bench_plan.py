"""Catch planning (Satici Sec. V): translation with free t_f, full SE(3) plan, replanning.

The problem is the first plan of the default pizza run (``tosscatch.scenarios.pizza``): the
release state of the dough (thrown up at 3.13 m/s from [0.32, -0.25, 1.64] m, spinning at
49 rad/s) and of the tool (moving up with it), alpha = 0.01, l_h = 0.025 m, the wrist's reach
ball and t_max = 2 s, rounded to four digits.

- ``plan_translation``: :func:`solve_translation` with free t_f, without the reach ball (the
  paper's formulation has none, so both sides solve the same problem and the optimum is
  interior). Baseline: the paper's formulation, ``scipy.optimize.fsolve`` on the 19-unknown
  system (18 coefficients of the per-axis general solution ``{1, t, t^2, t^3, cosh kt, sinh
  kt}`` and t_f; 9 initial conditions, 9 rest-catch end conditions at the moving catch
  point, and the corrected transversality condition ``(alpha p^(5) - beta p''') . g' -
  alpha / 2 |p'''|^2 = 0`` at t_f, see :mod:`tosscatch.planning.catch.translation`). Its
  initial guess: t_f = 1.5 v_z / gamma (the apex time plus half the fall back to the release
  height) and the coefficients of the tool's Taylor polynomial ``p0 + v0 t + a0 t^2 / 2`` (no
  exponentials); from 2 v_z / gamma (the dough back at its release height) fsolve does not
  converge on this problem. ``t_f_difference_s`` is |t_f(ours) - t_f(fsolve)|.
- ``plan_se3``: :func:`plan_catch` (translation with the reach ball, rotation, residual
  verification). Baseline: :func:`solve_rotation_bvp` (``scipy.integrate.solve_bvp``) on the
  same rotational problem (rotation alone). ``replan_median_s``: the warm-started
  :meth:`CatchPlan.replan` 5 ms later from the plan's own state (as the scenario's
  ``replan_from = "plan"`` does, the spin about the tool's z-axis left out), timed in rounds
  alternating with the cold plan's; ``replan_over_cold`` the median of the rounds' ratios
  (issue 18: a warm replan never slower than a cold plan, both at most 0.3 ms).
- ``plan_se3_matched``: the same plan in ``matched`` mode (the palm moving with the dough at
  t_f) and its warm replan 5 ms later from the plan's own state. Baseline: the ``stop`` plan.
- ``plan_first_call``: the first :func:`plan_catch` of a fresh process with an empty numba
  cache (``NUMBA_CACHE_DIR`` a new temporary folder) as ``tosscatch plan`` and ``tosscatch
  pizza`` make it: the planner's kernels run as interpreted twins while a child process
  compiles them (:class:`tosscatch._warmup.BackgroundCompile` with ``interpreted``, its start
  included). ``background_compile_s``: the child's wall time, waited for after the plan.
  Baseline: the first plan of a second fresh process on the cache that child filled (the
  kernels loaded, not compiled). ``compile_first_s``: the first plan with the mode off on
  another empty cache (the one-time compilation of the planner's kernels,
  :mod:`tosscatch.planning.catch._kernels`, in the call); ``t_f_difference_s`` the twins'
  catch time against the compiled one. Import time is excluded from all.
- ``plan_rotation_envelope``: :func:`solve_rotation` on 200 seeded problems drawn across
  its documented envelope (:func:`sample_envelope`): the success rate, the median and 99th
  percentile cost per plan, and how many needed continuation. Baseline: ``solve_bvp`` on the
  first 5 of them (its median time and how many it solved).
- ``ruckig_reference``: Ruckig (optional, ``pip install tosscatch[bench]``) computing one
  fixed-target 3-DoF jerk-limited trajectory from the same tool state to the catch point at
  rest (no free final time, no moving target). Baseline: our ``plan_translation`` time.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import replace
from typing import Any

import numpy as np
import pinocchio as pin

from benchmarks._timing import fresh_process, median_time, paired_median_times
from tosscatch.planning import (
    CatchPlan,
    CatchProblem,
    FlightPrediction,
    ToolState,
    Workspace,
    plan_catch,
)
from tosscatch.planning.catch import (
    RotationProblem,
    sample_envelope,
    solve_rotation,
    solve_rotation_bvp,
    solve_translation,
)

FLIGHT = FlightPrediction(
    p0=[0.3242, -0.2502, 1.6426],
    v0=[0.0209, -0.0193, 3.1336],
    R0=pin.exp3(np.array([0.0201, -0.0300, 0.2760])),
    omega0=[0.7498, -0.4988, 49.1739],
    gravity=9.81,
    inertia_xy=0.0022533,
    inertia_z=0.0045,
)
TOOL = ToolState(
    p=[0.3251, -0.2506, 1.6176],
    v=[0.0278, 0.0021, 3.1334],
    a=[1.4691, 3.7254, 0.1419],
    R=FLIGHT.R0,
    omega=[0.7498, -0.4988, 0.0],
    omega_dot=[0.0954, -0.0003, 0.0],
)
ALPHA = 0.01
L_H = 0.025
PROBLEM = CatchProblem(
    TOOL, FLIGHT, ALPHA, 1.0 - ALPHA, L_H, Workspace([0.0, -0.3, 1.55], 0.558), t_max=2.0
)


def _translation() -> Any:
    consts = FLIGHT.catch_target(L_H)
    return solve_translation(
        ALPHA, 1.0 - ALPHA, TOOL.p, TOOL.v, TOOL.a, consts, PROBLEM.t_min, PROBLEM.t_max, None
    )


def _fsolve_translation() -> tuple[float, bool]:
    """The paper's formulation: fsolve on 18 coefficients + t_f (module docstring)."""
    from scipy.optimize import fsolve

    alpha, beta = ALPHA, 1.0 - ALPHA
    k = math.sqrt(beta / alpha)
    p0, v0, a0 = TOOL.p, TOOL.v, TOOL.a

    def basis(t: float, j: int) -> np.ndarray:
        """j-th derivative of {1, t, t^2, t^3, cosh kt, sinh kt} at t (6,)."""
        poly = [1.0, t, t * t, t**3]
        for _ in range(j):
            poly = [0.0, poly[0], 2.0 * poly[1], 3.0 * poly[2]]
        ch, sh = math.cosh(k * t), math.sinh(k * t)
        b4, b5 = (ch, sh) if j % 2 == 0 else (sh, ch)
        return np.array([*poly, k**j * b4, k**j * b5])

    def equations(x: np.ndarray) -> np.ndarray:
        C = x[:18].reshape(3, 6)  # per axis
        T = x[18]
        g = PROBLEM.catch_point(T)
        dg = PROBLEM.catch_velocity(T)
        B0 = [basis(0.0, j) for j in range(3)]
        BT = [basis(T, j) for j in (0, 1, 2, 3, 5)]
        out = np.empty(19)
        out[0:3] = C @ B0[0] - p0
        out[3:6] = C @ B0[1] - v0
        out[6:9] = C @ B0[2] - a0
        out[9:12] = C @ BT[0] - g
        out[12:15] = C @ BT[1]
        out[15:18] = C @ BT[2]
        d3, d5 = C @ BT[3], C @ BT[4]
        out[18] = (alpha * d5 - beta * d3) @ dg - 0.5 * alpha * (d3 @ d3)
        return out

    T0 = 1.5 * float(FLIGHT.v0[2]) / FLIGHT.gravity
    C0 = np.zeros((3, 6))
    C0[:, 0], C0[:, 1], C0[:, 2] = p0, v0, 0.5 * a0
    x, _, ier, _ = fsolve(equations, np.append(C0.ravel(), T0), full_output=True, xtol=1e-12)
    return float(x[18]), ier == 1 and float(np.max(np.abs(equations(x)))) < 1e-8


def bench_plan_translation() -> dict[str, Any]:
    ours = _translation()
    t_ref, converged = _fsolve_translation()
    consts = FLIGHT.catch_target(L_H)
    ws = (tuple(float(c) for c in PROBLEM.workspace.center), PROBLEM.workspace.radius)

    def with_reach() -> Any:
        return solve_translation(
            ALPHA, 1.0 - ALPHA, TOOL.p, TOOL.v, TOOL.a, consts, PROBLEM.t_min, PROBLEM.t_max, ws
        )

    def warm() -> Any:
        return solve_translation(
            ALPHA, 1.0 - ALPHA, TOOL.p, TOOL.v, TOOL.a, consts, PROBLEM.t_min, PROBLEM.t_max,
            None, warm_t_f=ours.t_f,
        )  # fmt: skip

    return {
        "median_s": median_time(_translation, repeat=7, number=500),
        "baseline": "scipy.optimize.fsolve on the paper's 19-unknown system",
        "baseline_median_s": median_time(_fsolve_translation, repeat=5, number=5),
        "target_s": 6e-6,  # issue 18
        "t_f": ours.t_f,
        "t_f_difference_s": abs(ours.t_f - t_ref),
        "fsolve_converged": converged,
        "evaluations": ours.evaluations,
        "warm_median_s": median_time(warm, repeat=7, number=500),
        "with_reach_ball_median_s": median_time(with_reach, repeat=7, number=500),
    }


def _replan_inputs(plan: CatchPlan, d: float) -> tuple[FlightPrediction, ToolState]:
    """The flight shifted by d and the plan's own tool state at d (z-spin left out)."""
    f = plan.problem.flight
    shifted = FlightPrediction(
        f.p(d), f.v(d), f.R(d), f.omega(d), f.gravity, f.inertia_xy, f.inertia_z
    )
    s = plan.sample(d)
    R = s.T_world_tool[:3, :3]
    v_body, w = s.V_body[:3], s.V_body[3:]
    a_world = R @ (s.dV_body[:3] + np.cross(w, v_body))
    tool = ToolState(
        s.T_world_tool[:3, 3], R @ v_body, a_world, R,
        [w[0], w[1], 0.0], [s.dV_body[3], s.dV_body[4], 0.0],
    )  # fmt: skip
    return shifted, tool


def bench_plan_se3() -> dict[str, Any]:
    plan = plan_catch(PROBLEM)
    if not plan.ok:
        raise RuntimeError(f"the benchmark problem has no verified plan: {plan.status}")
    rot = plan.rotation
    assert rot is not None
    n = FLIGHT.normal(plan.t_f)

    def bvp() -> Any:
        return solve_rotation_bvp(
            RotationProblem(TOOL.R, TOOL.omega, TOOL.omega_dot, n, plan.t_f, ALPHA, 1.0 - ALPHA)
        )

    ok_bvp, result = bvp()
    y_end = result.sol(plan.t_f)
    d = 5e-3
    shifted, tool = _replan_inputs(plan, d)
    again = plan.replan(shifted, tool, elapsed=d)
    if not again.ok:
        raise RuntimeError(f"the warm replan failed: {again.status}")
    (replan, cold), replan_over_cold = paired_median_times(
        (lambda: plan.replan(shifted, tool, elapsed=d), lambda: plan_catch(PROBLEM)),
        repeat=9, number=20,
    )  # fmt: skip
    return {
        "median_s": cold,
        "baseline": "scipy.integrate.solve_bvp on the rotational BVP alone",
        "baseline_median_s": median_time(bvp, repeat=3, number=2),
        "target_s": 3e-4,
        "replan_median_s": replan,
        "replan_over_cold": replan_over_cold,
        "t_f": plan.t_f,
        "newton_iterations": plan.iterations["rotation_newton"],
        "replan_newton_iterations": again.iterations["rotation_newton"],
        "replan_translation_evaluations": again.iterations["translation_evaluations"],
        "solve_bvp_success": ok_bvp,
        "m_end_difference_vs_solve_bvp": float(
            np.linalg.norm(rot.states(plan.t_f)[0, 12:15] - y_end[12:15])
        ),
    }


def bench_plan_se3_matched() -> dict[str, Any]:
    """The same problem as ``plan_se3`` in ``matched`` mode (the palm moving with the dough at
    t_f: velocity, acceleration, spin about the normal); the warm replan 5 ms later keeps the
    tool's own spin (the plan spins the tool up). Baseline: the ``stop`` plan of
    ``plan_se3``."""
    problem = replace(PROBLEM, mode="matched")
    plan = plan_catch(problem)
    if not plan.ok:
        raise RuntimeError(f"the matched benchmark problem has no verified plan: {plan.status}")
    d = 5e-3
    f = plan.problem.flight
    shifted = FlightPrediction(
        f.p(d), f.v(d), f.R(d), f.omega(d), f.gravity, f.inertia_xy, f.inertia_z
    )
    s = plan.sample(d)
    tool = ToolState.from_body_twist(s.T_world_tool, s.V_body, s.dV_body)
    again = plan.replan(shifted, tool, elapsed=d)
    if not again.ok:
        raise RuntimeError(f"the warm matched replan failed: {again.status}")
    return {
        "median_s": median_time(lambda: plan_catch(problem), repeat=5, number=5),
        "baseline": "the stop-mode plan of the same problem (plan_se3)",
        "baseline_median_s": median_time(lambda: plan_catch(PROBLEM), repeat=5, number=20),
        "replan_median_s": median_time(
            lambda: plan.replan(shifted, tool, elapsed=d), repeat=5, number=20
        ),
        "t_f": plan.t_f,
        "newton_iterations": plan.iterations["rotation_newton"],
        "replan_newton_iterations": again.iterations["rotation_newton"],
        "end_relative_speed": float(np.linalg.norm(plan.end_relative_velocity)),
        "end_relative_spin": plan.end_relative_spin,
    }


_FIRST_CALL = """
import contextlib, sys, time
from benchmarks.bench_plan import PROBLEM
from tosscatch._warmup import BackgroundCompile
from tosscatch.planning import plan_catch
t0 = time.perf_counter()
on = sys.argv[1] == "interpreted"
with BackgroundCompile(interpreted=True) if on else contextlib.nullcontext() as background:
    plan = plan_catch(PROBLEM)
    t1 = time.perf_counter()
    if on:
        background.wait()  # the child fills the cache
print(t1 - t0, plan.status, repr(plan.t_f), time.perf_counter() - t0)
"""


def _first_call(cache: str, mode: str) -> tuple[float, float, float]:
    """The first plan's time [s], its t_f [s] and the time until the child ended [s]."""
    seconds, status, t_f, total = fresh_process(_FIRST_CALL, cache, mode)
    if status != "ok":
        raise RuntimeError(f"the first plan of a fresh process failed: {status}")
    return float(seconds), float(t_f), float(total)


def bench_plan_first_call() -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as off:
        first, t_f, child = _first_call(cache, "interpreted")
        warm, t_f_warm, _ = _first_call(cache, "off")
        compile_first, _, _ = _first_call(off, "off")
    return {
        "median_s": first,
        "baseline": "the first plan of a fresh process with the kernels cached",
        "baseline_median_s": warm,
        "target_s": 1.5,  # issue 18
        "background_compile_s": child,
        "compile_first_s": compile_first,
        "t_f_difference_s": abs(t_f - t_f_warm),
    }


def bench_ruckig_reference() -> dict[str, Any]:
    try:
        import ruckig
    except ImportError as err:
        raise ImportError(
            "ruckig_reference needs the optional package ruckig: pip install 'tosscatch[bench]'"
        ) from err
    ours = _translation()
    target = PROBLEM.catch_point(ours.t_f)
    otg = ruckig.Ruckig(3)
    inp = ruckig.InputParameter(3)
    inp.current_position = list(TOOL.p)
    inp.current_velocity = list(TOOL.v)
    inp.current_acceleration = list(TOOL.a)
    inp.target_position = list(target)
    inp.target_velocity = [0.0, 0.0, 0.0]
    inp.target_acceleration = [0.0, 0.0, 0.0]
    inp.max_velocity = [4.0, 4.0, 4.0]  # [m/s] above the tool's 3.13 m/s
    inp.max_acceleration = [40.0, 40.0, 40.0]  # [m/s^2]
    inp.max_jerk = [1000.0, 1000.0, 1000.0]  # [m/s^3]
    trajectory = ruckig.Trajectory(3)

    def calculate() -> Any:
        return otg.calculate(inp, trajectory)

    outcome = calculate()
    if outcome not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise RuntimeError(f"ruckig failed on the reference problem: {outcome}")
    return {
        "median_s": median_time(calculate, repeat=7, number=2000),
        "baseline": "our plan_translation (free t_f, moving target)",
        "baseline_median_s": median_time(_translation, repeat=7, number=500),
        "ruckig_duration_s": float(trajectory.duration),
        "our_t_f": ours.t_f,
    }


def bench_plan_rotation_envelope() -> dict[str, Any]:
    import time

    rng = np.random.default_rng(2026)
    problems = [sample_envelope(rng) for _ in range(200)]
    times, ok, continued = [], 0, 0
    for args in problems:
        t0 = time.perf_counter()
        sol = solve_rotation(args)
        times.append(time.perf_counter() - t0)
        ok += sol.status == "ok"
        continued += sol.stage != "newton"
    bvp_times, bvp_ok = [], 0
    for args in problems[:5]:
        t0 = time.perf_counter()
        success, _ = solve_rotation_bvp(args)
        bvp_times.append(time.perf_counter() - t0)
        bvp_ok += success
    return {
        "median_s": float(np.median(times)),
        "baseline": "scipy.integrate.solve_bvp on the first 5 problems",
        "baseline_median_s": float(np.median(bvp_times)),
        "p99_s": float(np.percentile(times, 99)),
        "success_rate": ok / len(problems),
        "needed_continuation_of_200": continued,
        "solve_bvp_successes_of_5": bvp_ok,
    }


BENCHMARKS = {
    "plan_translation": bench_plan_translation,
    "plan_se3": bench_plan_se3,
    "plan_se3_matched": bench_plan_se3_matched,
    "plan_rotation_envelope": bench_plan_rotation_envelope,
    "plan_first_call": bench_plan_first_call,
    "ruckig_reference": bench_ruckig_reference,
}
