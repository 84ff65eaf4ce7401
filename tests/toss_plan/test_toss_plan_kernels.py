"""The compiled resolved rates and Magnus rotation, and the twist tables, against independent
NumPy / Pinocchio implementations (random poses, Jacobians and profiles; rounding-level
agreement relative to the size of the quantity)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from toss_plan_support import make_problem

from tosscatch.bodies import Dough, DoughState
from tosscatch.lie import adjoint
from tosscatch.planning.toss import TwistProfile, resolve_motion
from tosscatch.planning.toss._kernels import (
    _exp_so3,
    least_singular_sample,
    magnus_rotation,
    rk4_combine,
    rk4_stage,
)
from tosscatch.planning.toss.joint_motion import TwistSamples, dough_wrench
from tosscatch.planning.toss.profile import smooth_step, smooth_steps
from tosscatch.planning.toss.release import BrakeProfile
from tosscatch.scenarios.pizza.absorb_plan import AbsorbProfile, trapezoid_step, trapezoid_steps

RNG = np.random.default_rng(18)


def _rotation(rng: np.random.Generator) -> np.ndarray:
    return np.asarray(pin.exp3(rng.normal(size=3) * 2.0))


def _pose(rng: np.random.Generator) -> np.ndarray:
    g = np.eye(4)
    g[:3, :3], g[:3, 3] = _rotation(rng), rng.normal(size=3) * 0.3
    return g


def _stage(*args):  # type: ignore[no-untyped-def]
    """``(qdot, q_next, ok)`` of :func:`rk4_stage` (its outputs in fresh arrays)."""
    n = args[1].shape[1]
    qdot, q_next = np.full(n, np.nan), np.full(n, np.nan)
    ok = rk4_stage(*args, qdot, q_next)
    return qdot, q_next, ok


@pytest.mark.parametrize("angular_world", [False, True])
@pytest.mark.parametrize("n", [6, 7, 9])
def test_rk4_stage_matches_the_weighted_pseudo_inverse(n: int, angular_world: bool) -> None:
    for _ in range(20):
        T, g_to = _pose(RNG), _pose(RNG)
        J = RNG.normal(size=(6, n))
        W_inv = RNG.uniform(0.5, 30.0, size=n) ** 2
        parts = RNG.normal(size=(5, 6))
        j = int(RNG.integers(5))
        q, c = RNG.normal(size=n), float(RNG.uniform(0.0, 1e-2))
        R_to = np.ascontiguousarray(g_to[:3, :3])
        qdot, q_next, ok = _stage(T, J, R_to, adjoint(g_to), W_inv, parts, j, angular_world, q, c)
        assert ok
        # reference: minimise sum qdot^2 / W_inv subject to J qdot = V_t, by the KKT system
        R = T[:3, :3] @ g_to[:3, :3]
        w = R.T @ parts[j, 3:] if angular_world else parts[j, 3:]
        V_t = adjoint(g_to) @ np.concatenate((R.T @ parts[j, :3], w))
        K = np.block([[np.diag(1.0 / W_inv), J.T], [J, np.zeros((6, 6))]])
        ref = np.linalg.solve(K, np.concatenate((np.zeros(n), V_t)))[:n]
        assert np.abs(qdot - ref).max() <= 1e-9 * (1.0 + np.abs(ref).max())
        np.testing.assert_allclose(q_next, q + c * qdot, atol=1e-15, rtol=0)


@pytest.mark.parametrize("shape", [(200, 6, 7), (37, 6, 6), (40, 6, 5), (3, 6, 9), (1, 6, 7)])
@pytest.mark.parametrize("stride", [1, 16, 500])
def test_least_singular_sample_is_the_least_of_numpys_svd(
    shape: tuple[int, int, int], stride: int
) -> None:
    rng = np.random.default_rng(shape[0] + shape[2] + stride)
    J = rng.normal(size=shape)
    s = np.linspace(0.0, 1.0, shape[0])[:, None, None]
    drift = np.ascontiguousarray(J[0] + 0.3 * s * (J[-1] - J[0]))  # a smooth path, its
    for stack in (J, drift):  # least at an end or in between, every sample near the others
        sigma = np.linalg.svd(stack, compute_uv=False)[:, -1]
        k = least_singular_sample(stack, stride)
        assert sigma[k] == pytest.approx(sigma.min(), rel=1e-12)
    assert least_singular_sample(np.zeros((0, 6, 7)), stride) == -1


def test_rk4_combine_matches_numpy() -> None:
    n, h = 7, 0.37e-3
    q, k = RNG.normal(size=n), RNG.normal(size=(4, n))
    ref = q + (h / 6.0) * (k[0] + 2.0 * k[1] + 2.0 * k[2] + k[3])
    out = q.copy()
    assert rk4_combine(out, h, *k)
    np.testing.assert_allclose(out, ref, atol=1e-15, rtol=0)
    k[2, 3] = np.inf
    assert not rk4_combine(q.copy(), h, *k)


def test_rk4_stage_reports_a_rank_deficient_jacobian() -> None:
    args = (np.eye(4), np.zeros((6, 7)), np.eye(3), np.eye(6), np.ones(7), np.ones((1, 6)), 0)
    assert not _stage(*args, False, np.zeros(7), 0.0)[2]


@pytest.mark.parametrize("scale", [0.0, 1e-9, 1e-5, 9.9e-5, 1e-4, 0.3, 3.0])
def test_rodrigues_matches_pinocchio_at_every_angle(scale: float) -> None:
    for _ in range(10):
        w = RNG.normal(size=3)
        w *= scale / max(np.linalg.norm(w), 1e-300)
        np.testing.assert_allclose(_exp_so3(w), pin.exp3(w), atol=2e-16 * 8, rtol=0)


def _magnus_reference(R: np.ndarray, w_f: np.ndarray, T_s: float, T_l: float, steps: int):
    """The Magnus steps in NumPy with Pinocchio's exponential and the scalar smooth step."""
    g1, g2 = 0.5 - math.sqrt(3.0) / 6.0, 0.5 + math.sqrt(3.0) / 6.0

    def omega(t: float) -> np.ndarray:
        a, s = smooth_step((t - T_s) / T_l)[0], smooth_step(t / T_s)[0]
        return np.array([w_f[0] * a, w_f[1] * a, w_f[2] * s])

    h = T_l / steps
    for k in range(steps):
        w1, w2 = omega(T_s + k * h + g1 * h), omega(T_s + k * h + g2 * h)
        R = R @ pin.exp3(0.5 * h * (w1 + w2) + math.sqrt(3.0) / 12.0 * h * h * np.cross(w1, w2))
    return R


def test_magnus_rotation_matches_the_numpy_steps() -> None:
    for _ in range(10):
        R0, w_f = _rotation(RNG), RNG.normal(size=3) * [3.0, 3.0, 40.0]
        T_s, T_l = RNG.uniform(0.05, 2.0), RNG.uniform(0.05, 0.6)
        steps = int(RNG.integers(1, 400))
        ref = _magnus_reference(R0, w_f, T_s, T_l, steps)
        np.testing.assert_allclose(magnus_rotation(R0, w_f, T_s, T_l, steps), ref, atol=1e-13)


def _grid(lo: float, hi: float, *points: float) -> np.ndarray:
    return np.concatenate((np.linspace(lo, hi, 97), points))


def test_vectorised_steps_match_the_scalar_steps() -> None:
    x = _grid(-0.5, 1.5, 0.0, 1.0, 0.1, 0.25, 0.75, 0.9)
    np.testing.assert_array_equal(
        np.stack(smooth_steps(x)), np.array([smooth_step(u) for u in x]).T
    )
    for r in (0.1, 0.25, 0.5):
        ref = np.array([trapezoid_step(float(u), r) for u in x]).T
        np.testing.assert_allclose(np.stack(trapezoid_steps(x, r)), ref, atol=1e-15, rtol=0)


def _check_table(table: TwistSamples, V: np.ndarray, Vd: np.ndarray, R: np.ndarray) -> None:
    V_t, Vd_t = table.body(R)
    np.testing.assert_allclose(V_t, V, atol=1e-12 * (1 + np.abs(V).max()), rtol=0)
    np.testing.assert_allclose(Vd_t, Vd, atol=1e-12 * (1 + np.abs(Vd).max()), rtol=0)


def _rates_match_differences(table_at, t: np.ndarray, h: float = 1e-6) -> None:  # type: ignore[no-untyped-def]
    """The table's ``a_world`` and ``w_dot`` against central differences of ``v_world``, ``w``."""
    mid, plus, minus = table_at(t), table_at(t + h), table_at(t - h)
    for rate, value in (("a_world", "v_world"), ("w_dot", "w")):
        fd = (getattr(plus, value) - getattr(minus, value)) / (2.0 * h)
        scale = 1.0 + np.abs(fd).max()
        np.testing.assert_allclose(getattr(mid, rate), fd, atol=1e-5 * scale, rtol=0, err_msg=rate)


@pytest.mark.parametrize("angular_world", [False, True])
def test_table_body_rate_is_the_derivative_along_the_dough_rotation(angular_world: bool) -> None:
    """``Vdot_so`` of :meth:`TwistSamples.body` against central differences of ``V_so``
    along a rotation whose body angular velocity is the table's (constant in the body, or
    constant in the world)."""
    R0, u = _rotation(RNG), RNG.normal(size=3)
    c = RNG.normal(size=(3, 3))  # v_world(t) = c0 + c1 t + c2 t^2

    def at(t: np.ndarray) -> tuple[TwistSamples, np.ndarray]:
        R = np.array([pin.exp3(u * x) @ R0 if angular_world else R0 @ pin.exp3(u * x) for x in t])
        ones = np.ones((len(t), 1))
        v = c[0] + t[:, None] * c[1] + (t**2)[:, None] * c[2]
        table = TwistSamples(v, c[1] + 2.0 * t[:, None] * c[2], u * ones, 0.0 * ones * u,
                             angular_world)  # fmt: skip
        return table, R

    t, h = np.linspace(-1.0, 1.0, 11), 1e-6
    (tab, R), (tab_p, R_p), (tab_m, R_m) = at(t), at(t + h), at(t - h)
    V, Vd = tab.body(R)
    fd = (tab_p.body(R_p)[0] - tab_m.body(R_m)[0]) / (2.0 * h)
    np.testing.assert_allclose(Vd, fd, atol=1e-6 * (1.0 + np.abs(fd).max()), rtol=0)
    w_b = np.array([Ri.T @ u for Ri in R]) if angular_world else u * np.ones((len(t), 1))
    np.testing.assert_allclose(V[:, 3:], w_b, atol=1e-14)


def test_toss_profile_table_matches_its_scalar_parts() -> None:
    V = np.array([0.1, -0.1, 0.8, 0.75, -0.5, 50.0])
    p = TwistProfile.build(V, _rotation(RNG), 0.7, 0.2)
    t = _grid(-0.1, 1.0, 0.7, 0.9)
    R = np.array([_rotation(RNG) for _ in t])
    ref = []
    for time, Ri in zip(t, R, strict=True):
        w, w_dot = p.angular(float(time))
        v, a, _ = p.linear_world(float(time))
        v_b = Ri.T @ v
        ref.append((np.concatenate((v_b, w)), np.concatenate((Ri.T @ a - np.cross(w, v_b), w_dot))))
    _check_table(p.samples(t), np.array([r[0] for r in ref]), np.array([r[1] for r in ref]), R)


def test_absorb_profile_table_rates_are_its_derivatives() -> None:
    p = AbsorbProfile(v_c_world=np.array([0.2, -0.1, -1.1]), w_c_body=np.array([1.0, -0.6, 45.0]),
                      t_contact=0.3, close_time=0.01, translation_time=0.08, spin_time=0.5,
                      tilt_share=0.3, tilt_turn=0.2, tilt_ramp=0.1)  # fmt: skip
    _rates_match_differences(p.samples, np.linspace(0.25, 1.0, 151))
    tab = p.samples(np.array([0.3, 0.3 + p.rest_time + 0.1]))
    np.testing.assert_allclose(tab.v_world[0], p.v_c_world)  # handed over at contact
    np.testing.assert_allclose(tab.w[0], p.w_c_body)
    assert not np.any(tab.v_world[1]) and not np.any(tab.w[1])  # at rest after rest_time


def test_brake_profile_table_rates_are_its_derivatives() -> None:
    dough = Dough(mass=0.4, radius=0.15, thickness=0.01)
    R_r = np.asarray(pin.exp3(np.array([0.1, -0.2, 0.3])))  # tilted, v . n > 0
    release = DoughState(p=np.zeros(3), v=np.array([0.1, 0.2, 0.9]), R=R_r,
                         omega=np.array([0.8, -0.5, 50.0]), t=1.6)  # fmt: skip
    brake = BrakeProfile.build(release, dough, 9.81, 0.5, 0.02)
    T_b = brake.duration
    assert T_b > 0.02  # set by the margin, not by the fingers' opening
    _rates_match_differences(brake.samples, 1.6 + np.linspace(0.01, 0.99, 97) * T_b)
    tab = brake.samples(np.array([1.6, 1.6 + T_b, 1.6 + 2.0 * T_b]))
    np.testing.assert_allclose(tab.v_world[0], release.v)  # the dough's twist at the release
    np.testing.assert_allclose(tab.w[0], release.R @ release.omega)
    assert not np.any(tab.v_world[1:]) and not np.any(tab.w[1:])  # at rest from T_b
    # along the dough's normal the hand accelerates at -(1 + margin) g (module docstring)
    assert float(release.R[:, 2] @ tab.a_world[0]) == pytest.approx(-1.5 * 9.81, rel=1e-12)


def test_the_table_and_the_call_resolve_the_same_motion() -> None:
    """Two implementations of the rates: the compiled kernel on the profile's table, and
    NumPy on the profile's scalar twist function."""
    problem = make_problem(0.02, 0.5)
    R0 = problem.robot.fk(problem.q0)[:3, :3] @ problem.grasp.g_to[:3, :3]
    p = TwistProfile.build(problem.V_release, R0, 0.6, 0.2)

    def call(time: float, R_so: np.ndarray):  # type: ignore[no-untyped-def]
        w, w_dot = p.angular(time)
        v, a, _ = p.linear_world(time)
        v_b = R_so.T @ v
        return np.concatenate((v_b, w)), np.concatenate((R_so.T @ a - np.cross(w, v_b), w_dot))

    t = np.linspace(0.0, 0.8, 81)
    args = (problem.robot, problem.q0, problem.grasp.g_to)
    kw = {"dough": problem.dough, "gravity": problem.gravity}
    a, b = resolve_motion(*args, p, t, **kw), resolve_motion(*args, call, t, **kw)
    for name in ("q", "qdot", "qddot", "tau", "V_so", "Vdot_so", "F_o", "sigma_min"):
        x, y = getattr(a, name), getattr(b, name)
        np.testing.assert_allclose(x, y, atol=1e-10 * (1 + np.abs(y).max()), rtol=0, err_msg=name)
    # the batched load against the dough's own wrench, sample by sample
    F = [dough_wrench(problem.dough, g[:3, :3], V, Vd, problem.gravity)
         for g, V, Vd in zip(a.g_so, a.V_so, a.Vdot_so, strict=True)]  # fmt: skip
    np.testing.assert_allclose(a.F_o, F, atol=1e-12 * (1 + np.abs(F).max()), rtol=0)
