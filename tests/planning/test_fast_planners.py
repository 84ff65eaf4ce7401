"""The planners' compiled fast paths against the implementations they replace, kept here as the
reference: the same plans to the last bit where code only moved into one compiled call.

- the catch target of a flight (:meth:`FlightPrediction.catch_target`, now one compiled call)
  against its former plain-float arithmetic;
- the free final time (:func:`solve_translation`: the window, the catch target's axes, the
  warm start, the scan and the solution in one compiled call) against the former composition
  of the admissible window, :func:`target_axes`, :func:`warm_translation` and
  :func:`free_translation`;
- the plan's records (built without their dataclass ``__init__``) against their fields, and
  the plan against its parts solved one by one through the public entry points.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from catch_cases import random_problem

from tosscatch.lie.fast import quat_to_rotation
from tosscatch.planning import CatchPlan, CatchProblem, FlightPrediction, plan_catch
from tosscatch.planning.catch import (
    CatchTarget,
    RotationProblem,
    plan_residuals,
    solve_rotation,
    solve_translation,
)
from tosscatch.planning.catch._kernels.translation import (
    free_translation,
    target_axes,
    translation_solution,
    warm_translation,
)
from tosscatch.planning.catch.plan import _rotation_problem
from tosscatch.planning.catch.problem import FailedCheck
from tosscatch.planning.catch.residuals import (
    BC_TOL,
    ODE_TOL,
    STATIONARITY_TOL,
    end_target,
    first_failure,
    scales,
)
from tosscatch.planning.catch.rotation import RotationSolution, _aligned
from tosscatch.planning.catch.translation import (
    X_SWITCH,
    TranslationSolution,
    admissible_window,
)

_BOUNDS = ("", "lower", "upper")


def reference_catch_target(flight: FlightPrediction, l_h: float) -> CatchTarget:
    """The former :meth:`FlightPrediction.catch_target`: plain floats, operation for operation."""
    R = flight.R0.tolist()
    n0 = (R[0][2], R[1][2], R[2][2])
    a, c = flight.inertia_xy, flight.inertia_z
    w0, w1, w2 = flight.omega0.tolist()
    L = (a * w0, a * w1, c * w2)  # body momentum
    w = [(R[i][0] * L[0] + R[i][1] * L[1] + R[i][2] * L[2]) / a for i in range(3)]
    rate = math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    if rate > 0.0:
        u = (w[0] / rate, w[1] / rate, w[2] / rate)
        un = u[0] * n0[0] + u[1] * n0[1] + u[2] * n0[2]
        n_par = (u[0] * un, u[1] * un, u[2] * un)
        n_perp = (n0[0] - n_par[0], n0[1] - n_par[1], n0[2] - n_par[2])
        n_cross = (
            u[1] * n0[2] - u[2] * n0[1],
            u[2] * n0[0] - u[0] * n0[2],
            u[0] * n0[1] - u[1] * n0[0],
        )
    else:
        n_par, n_perp, n_cross = n0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    p0, v0 = flight.p0.tolist(), flight.v0.tolist()
    return CatchTarget(
        (p0[0], p0[1], p0[2]),
        (v0[0], v0[1], v0[2]),
        float(flight.gravity),
        (l_h * n_par[0], l_h * n_par[1], l_h * n_par[2]),
        (l_h * n_perp[0], l_h * n_perp[1], l_h * n_perp[2]),
        (l_h * n_cross[0], l_h * n_cross[1], l_h * n_cross[2]),
        rate,
    )


def reference_free_translation(
    alpha: float, p0, v0, a0, consts: CatchTarget, t_min: float, t_max: float,
    workspace, matched: bool,
) -> TranslationSolution:  # fmt: skip
    """The former free-time :func:`solve_translation`: the window in Python, the axes from the
    flat target, the compiled scan, the dataclass built field by field."""
    beta = 1.0 - alpha
    k = math.sqrt(beta / alpha)
    status, window = admissible_window(consts, t_min, t_max, workspace)
    if status != "ok":
        nan = math.nan
        return TranslationSolution(
            status, nan, k, alpha, beta, np.full((3, 6), nan), 0, nan, nan, tuple(window), "", 0
        )
    flat = np.array(
        consts.p0 + consts.v0 + (consts.gravity,) + consts.n_par + consts.n_perp
        + consts.n_cross + (consts.rate,)
    )  # fmt: skip
    axes = target_axes(*(np.asarray(x, dtype=float) for x in (p0, v0, a0)), flat)
    coeffs, T, cost, slope, regime, finite, code, n = free_translation(
        axes, np.array(window, dtype=float), 16, k, alpha, beta, consts.rate, X_SWITCH, matched
    )
    return TranslationSolution(
        "ok" if finite else "solver_failed", T, k, alpha, beta, coeffs, regime, cost, slope,
        tuple(window), _BOUNDS[code], n,
    )  # fmt: skip


def _assert_same_solution(ours: TranslationSolution, ref: TranslationSolution) -> None:
    for name in TranslationSolution.__dataclass_fields__:
        a, b = getattr(ours, name), getattr(ref, name)
        if isinstance(b, np.ndarray):
            np.testing.assert_array_equal(a, b)
        elif isinstance(b, float) and math.isnan(b):
            assert math.isnan(a), name
        else:
            assert a == b, name


def test_catch_target_is_the_former_plain_float_arithmetic_bit_for_bit() -> None:
    rng = np.random.default_rng(180)
    flights = [random_problem(rng).flight for _ in range(60)]
    still = flights[0]
    # no spin: the precession rate is zero (the branch without an axis)
    flights.append(FlightPrediction(still.p0, still.v0, still.R0, [0.0, 0.0, 0.0], 9.81))
    for flight in flights:
        l_h = float(rng.uniform(0.0, 0.1))
        ours = flight.catch_target(l_h)
        assert isinstance(ours, CatchTarget)
        assert ours == reference_catch_target(flight, l_h)
    assert flights[-1].catch_target(0.02).rate == 0.0


def _translation_args(problem: CatchProblem, t_max: float) -> tuple[float, tuple]:
    """alpha and the arguments of :func:`solve_translation` after the weights (t_min 1 ms)."""
    tool = problem.tool
    ws = None
    if problem.workspace is not None:
        ws = (tuple(float(x) for x in problem.workspace.center), problem.workspace.radius)
    consts = problem.flight.catch_target(problem.l_h)
    return problem.alpha, (tool.p, tool.v, tool.a, consts, 1e-3, t_max, ws)


@pytest.mark.parametrize("matched", [False, True])
@pytest.mark.parametrize("workspace", [False, True])
def test_free_translation_is_the_former_composition_bit_for_bit(
    matched: bool, workspace: bool
) -> None:
    rng = np.random.default_rng(181 + 2 * matched + workspace)
    statuses = set()
    for _ in range(80):
        t_max = float(rng.choice([0.05, 3.0]))  # a short t_max: no admissible time at times
        alpha, args = _translation_args(random_problem(rng, workspace=workspace), t_max)
        ours = solve_translation(alpha, 1.0 - alpha, *args, matched=matched)
        ref = reference_free_translation(alpha, *args, matched)
        _assert_same_solution(ours, ref)
        statuses.add(ours.status)
    assert "ok" in statuses and len(statuses) >= 2  # both kinds of outcome were compared


def reference_warm_translation(
    alpha: float, p0, v0, a0, consts: CatchTarget, t_min: float, t_max: float,
    workspace, t_guess: float,
) -> TranslationSolution:  # fmt: skip
    """The former warm-started :func:`solve_translation`: the window in Python, the axes from
    the flat target, the compiled warm start and, where it declines, the compiled scan."""
    beta = 1.0 - alpha
    k = math.sqrt(beta / alpha)
    _, window = admissible_window(consts, t_min, t_max, workspace)
    flat = np.array(
        consts.p0 + consts.v0 + (consts.gravity,) + consts.n_par + consts.n_perp
        + consts.n_cross + (consts.rate,)
    )  # fmt: skip
    axes = target_axes(*(np.asarray(x, dtype=float) for x in (p0, v0, a0)), flat)
    args = (k, alpha, beta, axes, consts.rate, X_SWITCH, False)
    code, T, n = -1, math.nan, 0
    if len(window) == 1:
        code, T, n = warm_translation(*window[0], t_guess, *args)
    if code < 0:
        coeffs, T, cost, slope, regime, finite, code, m = free_translation(
            axes, np.array(window, dtype=float), 16, *args[:3], consts.rate, X_SWITCH, False
        )
        n += m
    else:
        coeffs, cost, slope, regime, finite = translation_solution(T, *args)
    return TranslationSolution(
        "ok" if finite else "solver_failed", T, k, alpha, beta, coeffs, regime, cost, slope,
        tuple(window), _BOUNDS[code], n,
    )  # fmt: skip


@pytest.mark.parametrize("workspace", [False, True])
def test_warm_translation_is_the_former_composition_bit_for_bit(workspace: bool) -> None:
    rng = np.random.default_rng(185 + workspace)
    bounds = set()
    for _ in range(80):
        alpha, args = _translation_args(random_problem(rng, workspace=workspace), 3.0)
        cold = solve_translation(alpha, 1.0 - alpha, *args)
        if cold.status != "ok":
            continue
        # guesses near the optimum, at an end and far off (the scan decides)
        guess = cold.t_f * float(rng.choice([1.0, 1.01, 0.7, 1.6]))
        ours = solve_translation(alpha, 1.0 - alpha, *args, warm_t_f=guess)
        _assert_same_solution(ours, reference_warm_translation(alpha, *args, guess))
        bounds.add(ours.active_bound)
    assert len(bounds) >= 2  # interior and end solutions were both compared


def test_the_plan_records_built_without_init_have_exactly_their_fields() -> None:
    rng = np.random.default_rng(187)
    plans = [plan_catch(random_problem(rng, workspace=True)) for _ in range(6)]
    plan = plans[0]
    records = [(p, CatchPlan) for p in plans] + [
        (p.translation, TranslationSolution) for p in plans
    ]
    records += [(p.rotation, RotationSolution) for p in plans if p.rotation is not None]
    for record, cls in records:
        assert type(record) is cls
        assert set(vars(record)) - {"t_f_bound"} == set(cls.__dataclass_fields__)
    again = plan.replan(plan.problem.flight, plan.problem.tool, 0.0)
    assert set(vars(again.problem)) == set(CatchProblem.__dataclass_fields__)


def test_the_plan_is_its_parts_solved_one_by_one() -> None:
    # the plan's rotation is solve_rotation's on the RotationProblem built from the plan's
    # catch time, and its residuals are those recomputed from the finished plan
    rng = np.random.default_rng(188)
    checked = 0
    for _ in range(12):
        problem = random_problem(rng, workspace=True)
        plan = plan_catch(problem)
        if plan.rotation is None:
            continue
        tool = problem.tool
        rp = RotationProblem(
            tool.R, tool.omega, tool.omega_dot, problem.flight.normal(plan.t_f), plan.t_f,
            problem.alpha, 1.0 - problem.alpha,
        )  # fmt: skip
        rot = solve_rotation(rp, tol=1e-10)
        assert rot.status == plan.rotation.status
        np.testing.assert_array_equal(rot.unknowns, plan.rotation.unknowns)
        np.testing.assert_array_equal(rot.coefficients, plan.rotation.coefficients)
        assert rot.cost == plan.rotation.cost
        assert plan_residuals(plan) == dict(plan.residuals)
        checked += 1
    assert checked >= 6


def test_the_alignment_test_is_the_rotation_matrix_column() -> None:
    rng = np.random.default_rng(189)
    for _ in range(200):
        q = rng.normal(size=4) * float(rng.uniform(0.1, 3.0))
        q0 = rng.normal(size=3)
        q0 /= np.linalg.norm(q0)
        ref = float(q0 @ quat_to_rotation(q)[:, 2])
        assert _aligned(q0, q) == pytest.approx(ref, rel=1e-14, abs=1e-15)


def reference_first_failure(res, problem, trans, e) -> FailedCheck | None:
    """The former :func:`first_failure` (its tolerances built as dictionaries)."""
    scale_p, scale_v, scale_w = scales(problem, trans.t_f, e)  # (unchanged)
    limits = {
        "bc0_p": scale_p, "bcf_p": scale_p, "bc0_v": scale_v, "bcf_v": scale_v,
        "bc0_a": scale_v / trans.t_f, "bcf_a": scale_v / trans.t_f,
        "bc0_R": 1.0, "bcf_normal": 1.0, "bc0_omega": scale_w, "bcf_omega": scale_w,
        "bc0_omega_dot": scale_w / trans.t_f, "bcf_omega_dot": scale_w / trans.t_f,
    }  # fmt: skip
    tolerances = {key: BC_TOL * s for key, s in limits.items()}
    for key in ("ode_translation", "ode_rotation", "quaternion_norm", "natural_yaw"):
        tolerances[key] = ODE_TOL
    tolerances["stationarity"] = STATIONARITY_TOL
    for key, tol in tolerances.items():
        value = res.get(key, math.nan)
        if not value <= tol:
            return FailedCheck(
                key, value, tol, f"residual {key} = {value:.3g} above its tolerance {tol:.3g}"
            )
    return None


@pytest.mark.parametrize("mode", ["stop", "matched"])
def test_first_failure_is_the_former_test(mode: str) -> None:
    # each residual in turn raised to just above, and to just below, its former tolerance
    rng = np.random.default_rng(190)
    for _ in range(4):
        plan = plan_catch(replace(random_problem(rng, workspace=True), mode=mode))
        if plan.rotation is None:
            continue
        e = end_target(plan.problem, plan.t_f)
        args = (plan.problem, plan.translation, e)
        base = dict(plan.residuals)
        assert first_failure(base, *args) == reference_first_failure(base, *args)
        for key in base:
            reference = reference_first_failure({**base, key: math.inf}, *args)
            assert reference is not None
            for factor in (1.0 + 1e-12, 1.0 - 1e-12):
                res = {**base, key: reference.tolerance * factor}
                assert first_failure(res, *args) == reference_first_failure(res, *args)
        del base["natural_yaw"]  # a missing residual fails
        assert first_failure(base, *args) == reference_first_failure(base, *args)


@pytest.mark.parametrize("mode", ["stop", "matched"])
def test_the_plans_rotation_problem_is_the_checked_one(mode: str) -> None:
    rng = np.random.default_rng(191)
    for _ in range(5):
        problem = replace(random_problem(rng), mode=mode)
        T = float(rng.uniform(0.1, 1.0))
        n = problem.flight.normal(T)
        ours = _rotation_problem(problem, T, n)
        tool, spin = problem.tool, problem.end_spin(T) if mode == "matched" else 0.0
        ref = RotationProblem(
            tool.R, tool.omega, tool.omega_dot, n, T, problem.alpha, 1.0 - problem.alpha, spin
        )  # fmt: skip
        assert type(ours) is RotationProblem and vars(ours).keys() == vars(ref).keys()
        for key, value in vars(ref).items():
            np.testing.assert_array_equal(getattr(ours, key), value)
            assert type(getattr(ours, key)) is type(value)
