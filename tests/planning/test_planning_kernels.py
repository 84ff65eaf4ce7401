"""The compiled planner kernels against independent NumPy implementations, to rounding.

The NumPy implementations below are the planner's former vectorised code (the reference of
the compiled loops in :mod:`tosscatch.planning._kernels`): the Taylor recursion as per-order
matrix products over the doubled bilinear table, the adaptive integration, the end map with
the complex step on NumPy arrays, the cost row as an antidiagonal matrix product, ... Random
states, weights and problems; agreement is asserted relative to the size of the quantity.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest
from catch_cases import random_problem
from scipy.linalg.lapack import dgesv

from tosscatch.lie.fast import quat_to_rotation_batch
from tosscatch.planning import RotationProblem, plan_catch
from tosscatch.planning.catch import CatchTarget, plan_residuals
from tosscatch.planning.catch._kernels import checks, rotation, translation
from tosscatch.planning.catch.rotation import shifted_unknowns
from tosscatch.planning.catch.rotation_envelope import sample_envelope
from tosscatch.planning.catch.rotation_shooting import (
    _EPS_LOOSE,
    _LOOSE_FLOOR,
    _STAGNATION,
    _STALL_TOL,
    evaluate,
    newton,
    setup_problem,
    shooting_problem,
)
from tosscatch.planning.catch.rotation_system import (
    _EPS,
    _bilinear_structure,
    recursion_table,
    rotation_rhs,
)
from tosscatch.planning.catch.translation import _axes, _basis, _target

# the three kernel modules as one namespace (each name is defined in exactly one of them)
kern = SimpleNamespace(
    **{name: getattr(m, name) for m in (checks, rotation, translation) for name in m.__all__}
)

E3 = np.array([0.0, 0.0, 1.0])
ORDER = 20
N = 20
KD = 9
J_ROW = 19


# -- NumPy reference: the Taylor recursion of the rotation system ------------------------


def _reference_matrices(alpha: float, beta: float) -> dict:
    """Per-order matrices ``[S_q, L] / (k + 1)`` and gather indices of the doubled table."""
    S, ia, ib = _bilinear_structure(alpha, beta)
    rows = np.argmax(S != 0.0, axis=0)
    linear = ib == N
    quad = ~linear & (rows != J_ROW)
    L = np.zeros((N, N))
    for r in np.flatnonzero(linear):
        L[rows[r], ia[r]] += S[rows[r], r]
    Sq = S[:, quad]
    M = np.hstack([Sq, L])
    M_dual = np.hstack([Sq, Sq, L])
    a, b = ia[quad], ib[quad]
    rq = int(np.count_nonzero(quad))
    first = np.concatenate([a, b])
    second = np.concatenate([b, a])
    offset = 2 * rq
    flat_b = (offset + second[:, None]) * KD + np.arange(KD)[None, :]
    flat_b[rq:, 0] = (offset + N) * KD  # a zero row after the state
    return {
        "M": [M / (k + 1) for k in range(ORDER)],
        "idx": np.concatenate([a, b]),
        "r": rq,
        "M_dual": [M_dual / (k + 1) for k in range(ORDER)],
        "flat_a": (offset + first) * KD,
        "flat_b": flat_b,
    }


def _reference_taylor(rec: dict, X0: np.ndarray) -> np.ndarray:
    """(ORDER + 1, 20, 1) coefficients through X0 (20, 1): Cauchy products as batched matmuls."""
    p, r = ORDER, rec["r"]
    Z = np.zeros((p + 1, r + N, 1))
    C = Z[:, r:]
    GA = np.empty((r, 1, p + 1))
    GB = np.empty((r, p + 1, 1))
    C[0] = X0
    ia, ib = rec["idx"][:r], rec["idx"][r:]
    for k in range(p):
        Zk = Z[k]
        ck = Zk[r:, 0]
        GA[:, 0, k] = ck[ia]
        GB[:, p - k, 0] = ck[ib]
        np.matmul(GA[:, :, : k + 1], GB[:, p - k :], out=Zk[:r].reshape(r, 1, 1))
        np.matmul(rec["M"][k], Zk, out=C[k + 1])
    return C.copy()


def _reference_dual(rec: dict, Y0: np.ndarray) -> np.ndarray:
    """(ORDER + 1, 20, 9) coefficients of the dual state through Y0 (20, 9)."""
    p, r2 = ORDER, 2 * rec["r"]
    Z = np.zeros((p + 1, r2 + N + 1, KD))
    C = Z[:, r2 : r2 + N]
    GA = np.empty((r2, 1, p + 1))
    GB = np.empty((r2, p + 1, KD))
    C[0] = Y0
    for k in range(p):
        Zk = Z[k]
        fk = Zk.reshape(-1)
        GA[:, 0, k] = fk[rec["flat_a"]]
        GB[:, p - k] = fk[rec["flat_b"]]
        np.matmul(GA[:, :, : k + 1], GB[:, p - k :], out=Zk[:r2].reshape(r2, 1, KD))
        np.matmul(rec["M_dual"][k], Zk[: r2 + N], out=C[k + 1])
    return C.copy()


def _reference_step(C: np.ndarray, eps: float, T: float) -> float:
    """Per block (w, a, b, y, m, q and the series of |a|^2 + |b|^2), the last two
    coefficients against the block's reach max(|C_0|, |C_1| T, |C_2| T^2)."""
    p = ORDER
    nominal = C[:, :19, 0]
    series = [np.max(np.abs(nominal[:, lo : lo + 4 if lo == 15 else lo + 3]), axis=1)
              for lo in (0, 3, 6, 9, 12, 15)]  # fmt: skip
    ab = nominal[:, 3:9]
    squares = np.array([np.sum(ab[: k + 1] * ab[k::-1]) for k in range(p + 1)])
    series.append(np.abs(np.concatenate([[0.0], squares / np.arange(1, p + 2)])))  # order k+1
    h = math.inf
    for c in series:  # orders 0..p (blocks) or 0..p + 1 (squares): the last two bound h
        scale = max(c[0], c[1] * T, c[2] * T * T)
        if scale == 0.0:
            continue
        for k in (len(c) - 2, len(c) - 1):
            if c[k] > 0.0:
                h = min(h, (eps / (c[k] / scale)) ** (1.0 / k))
    return h


def _reference_integrate(rec: dict, X0: np.ndarray, T: float, eps: float, max_steps: int = 400):
    taylor = _reference_dual if X0.shape[1] == KD else _reference_taylor
    powers = np.arange(ORDER + 1, dtype=float)
    t, X = 0.0, X0
    ts, hs, Cs = [], [], []
    for _ in range(max_steps):
        C = taylor(rec, X)
        h = min(_reference_step(C, eps, T), T - t)
        if not (0.0 < h < math.inf):
            return None
        ts.append(t)
        hs.append(h)
        Cs.append(C[:, :, 0].copy())
        X = (h**powers @ C.reshape(ORDER + 1, -1)).reshape(X0.shape)
        if not math.isfinite(float(X.sum())):
            return None
        t += h
        if t >= T * (1.0 - 1e-15):
            return np.array(ts), np.array(hs), np.array(Cs), X
    return None


def _reference_end_residual(q0, e1, e2, T, X, w_end=None):
    """F (8, K) of states X (20, K), real or complex, with NumPy arrays (end rate w_end)."""
    w_end = np.zeros(3) if w_end is None else w_end
    q = X[15:19]
    qw, qx, qy, qz = q[0], q[1], q[2], q[3]
    s = qw * qw + qx * qx + qy * qy + qz * qz
    z = np.stack([2 * (qx * qz + qw * qy), 2 * (qy * qz - qw * qx), qw**2 - qx**2 - qy**2 + qz**2])
    z = z / s
    chart = 2.0 / (1.0 + q0 @ z)
    return np.concatenate(
        [
            T * (X[0:3] - w_end[:, None]),
            T * T * X[3:6],
            (chart * (e1 @ z))[None],
            (chart * (e2 @ z))[None],
        ]
    )


def _reference_cost_row(C: np.ndarray, h: np.ndarray, alpha: float, beta: float) -> float:
    """Fill C[:, :, 19] (antidiagonal matrix product over all steps and orders); J(T)."""
    p = ORDER
    H = np.zeros((p, p, p))
    for i in range(p):
        for j in range(p - i):
            H[i, j, i + j] = 1.0
    A, B = C[:, :p, 3:6], C[:, :p, 6:9]
    Q = alpha * np.einsum("sic,sjc->sij", B, B) + beta * np.einsum("sic,sjc->sij", A, A)
    conv = Q.reshape(len(C), -1) @ H.reshape(p * p, p)
    C[:, 1:, J_ROW] = conv / np.arange(1, p + 1)
    increments = (h[:, None] ** np.arange(p + 1)[None, :] * C[:, :, J_ROW]).sum(axis=1)
    starts = np.concatenate([[0.0], np.cumsum(increments)[:-1]])
    C[:, 0, J_ROW] = starts
    return float(starts[-1] + increments[-1])


# -- random inputs -----------------------------------------------------------------------


def _random_state(rng: np.random.Generator, K: int) -> np.ndarray:
    X = rng.normal(size=(N, K)) * rng.uniform(0.1, 3.0, size=(N, 1))
    X[J_ROW] = 0.0  # the cost row is not part of the recursion
    return X


def _table(alpha: float):
    rec = recursion_table(alpha, 1.0 - alpha)
    return rec.quad, rec.quad_coef, rec.lin, rec.lin_coef


def _relerr(a: np.ndarray, b: np.ndarray) -> float:
    """max |a - b| per Taylor order relative to the largest |b| of that order."""
    scale = np.maximum(np.max(np.abs(b), axis=tuple(range(1, b.ndim)), keepdims=True), 1e-300)
    return float(np.max(np.abs(a - b) / scale))


@pytest.mark.parametrize("K", [1, KD])
def test_taylor_recursion_matches_the_matrix_form(K):
    rng = np.random.default_rng(100 + K)
    for _ in range(25):
        alpha = float(rng.uniform(0.005, 1.0))
        X0 = _random_state(rng, K)
        ours = kern.taylor_rotation(X0, ORDER, *_table(alpha))
        ref = _reference_matrices(alpha, 1.0 - alpha)
        theirs = _reference_taylor(ref, X0) if K == 1 else _reference_dual(ref, X0)
        assert ours.shape == (ORDER + 1, N, K)
        assert _relerr(ours, theirs) <= 1e-13


@pytest.mark.parametrize("dual_order", [0, 7, 12])
def test_truncated_dual_columns_are_the_reference_up_to_their_order(dual_order):
    # the Jacobian's columns of a lower Taylor order: the reference's coefficients up to that
    # order, zero above it; the nominal column keeps the full order
    rng = np.random.default_rng(300 + dual_order)
    alpha = float(rng.uniform(0.01, 1.0))
    X0 = _random_state(rng, KD)
    ours = kern.taylor_rotation(X0, ORDER, *_table(alpha), dual_order)
    ref = _reference_dual(_reference_matrices(alpha, 1.0 - alpha), X0)
    assert _relerr(ours[:, :, :1], ref[:, :, :1]) <= 1e-13
    d = dual_order + 1
    assert _relerr(ours[:d, :, 1:], ref[:d, :, 1:]) <= 1e-13
    assert not np.any(ours[d:, :, 1:])


def test_dual_columns_are_the_derivatives_of_the_nominal_recursion():
    # column j of the dual recursion is the directional derivative of the plain recursion
    # along column j of the initial state (complex step on the reference, exact to rounding)
    rng = np.random.default_rng(7)
    alpha = 0.3
    Y0 = _random_state(rng, KD)
    dual = kern.taylor_rotation(Y0, ORDER, *_table(alpha))
    ref = _reference_matrices(alpha, 1.0 - alpha)
    h = 1e-30
    for j in range(1, KD):
        Xc = Y0[:, :1] + 1j * h * Y0[:, j : j + 1]
        p, r = ORDER, ref["r"]
        # the plain reference recursion in complex arithmetic
        C = np.zeros((p + 1, N, 1), dtype=complex)
        C[0] = Xc
        ia, ib = ref["idx"][:r], ref["idx"][r:]
        for k in range(p):
            pairs = zip(ia, ib, strict=True)
            conv = np.array([np.sum(C[: k + 1, a, 0] * C[k::-1, b, 0]) for a, b in pairs])
            C[k + 1, :, 0] = ref["M"][k] @ np.concatenate([conv, C[k, :, 0]])
        assert _relerr(dual[:, :, j], C[:, :, 0].imag / h) <= 1e-12


@pytest.mark.parametrize("K", [1, KD])
def test_integration_matches_the_numpy_loop(K):
    rng = np.random.default_rng(200 + K)
    for _ in range(8):
        alpha = float(rng.uniform(0.01, 1.0))
        X0 = _random_state(rng, K) * 0.5
        X0[15:19, 0] = (1.0, 0.0, 0.0, 0.0)
        T = float(rng.uniform(0.2, 0.9))
        eps = float(rng.choice([1e-12, 1e-9]))
        steps, ts, hs, Cs, X = kern.integrate_rotation(X0, T, eps, ORDER, 400, *_table(alpha))
        ref = _reference_integrate(_reference_matrices(alpha, 1.0 - alpha), X0, T, eps)
        assert ref is not None and steps == len(ref[0]) > 0
        np.testing.assert_allclose(ts, ref[0], rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(hs, ref[1], rtol=1e-12)
        assert _relerr(Cs.transpose(1, 0, 2), ref[2].transpose(1, 0, 2)) <= 1e-11
        assert np.max(np.abs(X - ref[3])) <= 1e-11 * max(1.0, np.max(np.abs(ref[3])))


def test_integration_reports_a_blow_up():
    # k T ~ 45: the exp(k t) modes overflow or exhaust the step budget in both implementations
    rng = np.random.default_rng(3)
    alpha = 3e-4
    X0 = _random_state(rng, 1)
    X0[15:19, 0] = (1.0, 0.0, 0.0, 0.0)
    X0[6:12, 0] *= 1e3
    steps, ts, hs, Cs, _ = kern.integrate_rotation(X0, 0.8, 1e-12, ORDER, 40, *_table(alpha))
    assert steps == 0 and ts.size == hs.size == Cs.shape[0] == 0
    assert _reference_integrate(_reference_matrices(alpha, 1 - alpha), X0, 0.8, 1e-12, 40) is None


def test_end_map_and_its_complex_step_derivative():
    rng = np.random.default_rng(11)
    for _ in range(50):
        R0 = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        R0 *= np.sign(np.linalg.det(R0))
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        P = setup_problem(
            RotationProblem(R0, rng.normal(size=3), rng.normal(size=3), n, 0.6, 0.4, 0.6)
        )
        X = _random_state(rng, KD)
        X[15:19, 0] = rng.normal(size=4)
        T = float(rng.uniform(0.1, 2.0))
        w_end = np.array([0.0, 0.0, rng.uniform(-50.0, 50.0)])  # a matched catch's end spin
        F, J = kern.end_residual(X, T, P.q0, P.e1, P.e2, w_end)
        Xc = X[:, :1] + 1j * 1e-30 * X[:, 1:]
        Fc = _reference_end_residual(P.q0, P.e1, P.e2, T, Xc, w_end)
        scale = max(1.0, float(np.max(np.abs(Fc.real))))
        assert np.max(np.abs(F - Fc[:, 0].real)) <= 1e-13 * scale
        np.testing.assert_allclose(J, Fc.imag / 1e-30, rtol=1e-12, atol=1e-12 * scale)


def test_shooting_state_and_map_match_their_parts():
    # shoot_rotation = initial state (b0, y0, m0 in the plane normal to q0) + integration +
    # end map; its Jacobian against central differences of the NumPy reference
    rng = np.random.default_rng(13)
    R0 = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    R0 *= np.sign(np.linalg.det(R0))
    n = R0 @ (E3 + 0.3 * rng.normal(size=3))
    n /= np.linalg.norm(n)
    alpha = 0.2
    P = setup_problem(
        RotationProblem(R0, rng.normal(size=3), rng.normal(size=3), n, 0.7, alpha, 1 - alpha)
    )
    u = rng.normal(size=8)
    ref = _reference_matrices(alpha, 1 - alpha)

    def reference_F(v: np.ndarray) -> np.ndarray:
        X0 = np.zeros((N, 1))
        X0[0:3, 0], X0[3:6, 0], X0[6:9, 0], X0[9:12, 0] = P.w0, P.dw0, v[0:3], v[3:6]
        X0[12:15, 0] = v[6] * P.e1 + v[7] * P.e2
        X0[15, 0] = 1.0
        out = _reference_integrate(ref, X0, P.T, 1e-13)
        assert out is not None
        return _reference_end_residual(P.q0, P.e1, P.e2, P.T, out[3])[:, 0]

    args = (ORDER, 400, *_table(alpha))
    w = P.w_end
    steps, *_, F, J = kern.shoot_rotation(
        u, P.w0, P.dw0, P.q0, P.e1, P.e2, w, P.T, 1e-13, True, *args
    )
    steps1, *_, F1, J1 = kern.shoot_rotation(
        u, P.w0, P.dw0, P.q0, P.e1, P.e2, w, P.T, 1e-13, False, *args
    )
    assert steps > 0 and steps1 > 0 and J1.shape == (8, 0)
    F_ref = reference_F(u)
    scale = max(1.0, float(np.max(np.abs(F_ref))))
    assert np.max(np.abs(F - F_ref)) <= 1e-10 * scale
    assert np.max(np.abs(F1 - F_ref)) <= 1e-10 * scale
    h = 1e-6
    fd = np.stack([(reference_F(u + h * e) - reference_F(u - h * e)) / (2 * h) for e in np.eye(8)])
    assert np.max(np.abs(J - fd.T)) <= 1e-6 * np.max(np.abs(fd))


def test_cost_row_matches_the_antidiagonal_product():
    rng = np.random.default_rng(17)
    for _ in range(10):
        S = int(rng.integers(1, 8))
        C = rng.normal(size=(S, ORDER + 1, N)) / np.arange(1, ORDER + 2)[None, :, None] ** 2
        h = rng.uniform(0.01, 0.3, size=S)
        alpha = float(rng.uniform(0.01, 1.0))
        C1, C2 = C.copy(), C.copy()
        C1[:, :, J_ROW] = C2[:, :, J_ROW] = 0.0
        J1 = kern.fill_cost_row(C1, h, alpha, 1.0 - alpha, 3, 6, J_ROW)
        J2 = _reference_cost_row(C2, h, alpha, 1.0 - alpha)
        assert pytest.approx(J2, rel=1e-13) == J1
        assert _relerr(C1[:, :, J_ROW].T, C2[:, :, J_ROW].T) <= 1e-13
        assert np.array_equal(np.delete(C1, J_ROW, axis=2), np.delete(C2, J_ROW, axis=2))


# -- NumPy/plain-float reference of the translation kernels ----------------------------

F = [1.0 / math.factorial(n) for n in range(24)]  # 1/n!
_X_SWITCH = 1.5
_Eval = tuple[float, float, float]  # (T, J(T), dJ/dT)


def ref_g_functions(x: float) -> tuple[float, float, float, float, float]:
    """(G1, ..., G5)(x) for 0 <= x <= 1.5: series for G4 and G5 (Horner in x^2, truncation
    < 1e-17 relative for x^2 <= 2.25), then the stable recursion G_j = 1/j! + x^2 G_(j+2)."""
    y = x * x
    g4 = F[4] + y * (
        F[6]
        + y
        * (
            F[8]
            + y
            * (
                F[10]
                + y * (F[12] + y * (F[14] + y * (F[16] + y * (F[18] + y * (F[20] + y * F[22])))))
            )
        )
    )
    g5 = F[5] + y * (
        F[7]
        + y
        * (
            F[9]
            + y
            * (
                F[11]
                + y * (F[13] + y * (F[15] + y * (F[17] + y * (F[19] + y * (F[21] + y * F[23])))))
            )
        )
    )
    g3 = F[3] + y * g5
    g2 = F[2] + y * g4
    return 1.0 + y * g3, g2, g3, g4, g5


def ref_matrix(x: float) -> tuple[float, ...]:
    """Inverse of the 3x3 end-condition matrix (row-major) and (G1, G2, q) for x = k T.

    Rows are (value, T velocity, T^2 acceleration) at T of the basis functions 3..5 in the
    scaled unknowns ``u3 = c3 T^3`` and ``u4 = c4 T^4, u5 = c5 T^5`` (G basis) or
    ``u4 = c4, u5 = c5`` (exponential basis).
    """
    if x <= _X_SWITCH:
        g1, g2, g3, g4, g5 = ref_g_functions(x)
        q = -1.0  # marks the G basis
        m12, m13, m22, m23, m32, m33 = g4, g5, g3, g4, g2, g3
    else:
        g1 = g2 = 0.0
        q = math.exp(-x)
        x2 = x * x
        m12, m13 = q - 1.0 + x - 0.5 * x2, 1.0 - q * (1.0 + x + 0.5 * x2)
        m22, m23 = x * (1.0 - q - x), x * (1.0 - q * (1.0 + x))
        m32, m33 = x2 * (q - 1.0), x2 * (1.0 - q)
    # first column is (1, 3, 6); explicit inverse by cofactors
    c11 = m22 * m33 - m23 * m32
    c12 = m23 * 6.0 - 3.0 * m33
    c13 = 3.0 * m32 - m22 * 6.0
    inv = 1.0 / (c11 + m12 * c12 + m13 * c13)
    return (
        c11 * inv,
        (m13 * m32 - m12 * m33) * inv,
        (m12 * m23 - m13 * m22) * inv,
        c12 * inv,
        (m33 - m13 * 6.0) * inv,
        (m13 * 3.0 - m23) * inv,
        c13 * inv,
        (m12 * 6.0 - m32) * inv,
        (m22 - m12 * 3.0) * inv,
        g1,
        g2,
        q,
    )


def ref_axis(
    T: float,
    k: float,
    alpha: float,
    beta: float,
    mi: tuple[float, ...],
    p0: float,
    v0: float,
    a0: float,
    g: float,
    dg: float,
) -> tuple[float, float, float, float, float]:
    """One axis at fixed T: (cost, slope, u3, u4, u5)."""
    i11, i12, i13, i21, i22, i23, i31, i32, i33, g1, g2, q = mi
    T2 = T * T
    T3 = T2 * T
    d = g - p0
    r0 = d - v0 * T - 0.5 * a0 * T2
    r1 = -T * (v0 + a0 * T)
    r2 = -T2 * a0
    u3 = i11 * r0 + i12 * r1 + i13 * r2
    u4 = i21 * r0 + i22 * r1 + i23 * r2
    u5 = i31 * r0 + i32 * r1 + i33 * r2
    if q < 0.0:
        p3_0 = 6.0 * u3 / T3
        p4_0 = u4 / (T3 * T)
        p5_0 = u5 / (T3 * T2)
        p3_T = (6.0 * u3 + u4 * g1 + u5 * g2) / T3
    else:
        k3 = k * k * k
        p3_0 = 6.0 * u3 / T3 - k3 * (u4 - q * u5)
        p4_0 = k3 * k * (u4 + q * u5)
        p5_0 = k3 * k * k * (q * u5 - u4)
        p3_T = 6.0 * u3 / T3 + k3 * (u5 - q * u4)
    c = beta * p3_0 - alpha * p5_0  # conserved along the extremal: beta p''' - alpha p^(5)
    cost = -c * d - alpha * p3_0 * a0 - (beta * a0 - alpha * p4_0) * v0
    slope = -2.0 * c * dg - alpha * p3_T * p3_T
    return cost, slope, u3, u4, u5


def ref_cost_slope_fn(
    k: float,
    alpha: float,
    beta: float,
    p0: tuple[float, ...],
    v0: tuple[float, ...],
    a0: tuple[float, ...],
    consts: CatchTarget,
) -> Callable[[float], tuple[float, float]]:
    """T -> (J(T), dJ/dT) for the catch point of ``consts``.

    The same algebra as :func:`ref_matrix` and :func:`ref_axis`, inlined on plain floats.
    """
    pp, vv, gam, npar, nperp, ncross, rate = consts
    axes = tuple(
        (pp[i] - npar[i] - p0[i], vv[i], nperp[i], ncross[i], v0[i], a0[i], gam if i == 2 else 0.0)
        for i in range(3)
    )
    k3 = k * k * k
    k4 = k3 * k
    k5 = k4 * k

    def f(T: float) -> tuple[float, float]:
        ct = math.cos(rate * T)
        st = math.sin(rate * T)
        i11, i12, i13, i21, i22, i23, i31, i32, i33, g1, g2, q = ref_matrix(k * T)
        T2 = T * T
        T3 = T2 * T
        poly = q < 0.0
        cost = 0.0
        slope = 0.0
        for c0, vi, nperp_i, ncross_i, v0i, a0i, gi in axes:
            d = c0 + vi * T - nperp_i * ct - ncross_i * st - 0.5 * gi * T2  # g(T) - p0
            dg = vi - rate * (ncross_i * ct - nperp_i * st) - gi * T
            r0 = d - v0i * T - 0.5 * a0i * T2
            r1 = -T * (v0i + a0i * T)
            r2 = -T2 * a0i
            u3 = i11 * r0 + i12 * r1 + i13 * r2
            u4 = i21 * r0 + i22 * r1 + i23 * r2
            u5 = i31 * r0 + i32 * r1 + i33 * r2
            if poly:
                p3_0 = 6.0 * u3 / T3
                p4_0 = u4 / (T3 * T)
                p5_0 = u5 / (T3 * T2)
                p3_T = (6.0 * u3 + u4 * g1 + u5 * g2) / T3
            else:
                p3_0 = 6.0 * u3 / T3 - k3 * (u4 - q * u5)
                p4_0 = k4 * (u4 + q * u5)
                p5_0 = k5 * (q * u5 - u4)
                p3_T = 6.0 * u3 / T3 + k3 * (u5 - q * u4)
            c = beta * p3_0 - alpha * p5_0
            cost += -c * d - alpha * p3_0 * a0i - (beta * a0i - alpha * p4_0) * v0i
            slope += -2.0 * c * dg - alpha * p3_T * p3_T
        return cost, slope

    return f


def ref_reach_intervals(
    consts: CatchTarget,
    lo: float,
    hi: float,
    center: tuple[float, ...],
    r2: float,
    n: int = 48,
) -> list[tuple[float, float]]:
    """Sub-intervals of [lo, hi] where |g(t) - center|^2 <= r2.

    The sign of ``r2 - |g - center|^2`` on a grid of n + 1 points (one vectorised evaluation),
    then each sign change refined by the Illinois method (bracketed, superlinear) to a
    bracket of 1e-13 relative.
    """
    pp, vv, gam, npar, nperp, ncross, rate = consts

    def inside(t: float) -> float:
        gg, _ = _target(consts, t)
        d0, d1, d2 = gg[0] - center[0], gg[1] - center[1], gg[2] - center[2]
        return r2 - (d0 * d0 + d1 * d1 + d2 * d2)

    def edge(a: float, b: float, fa: float, fb: float) -> float:
        """The sign change of inside() in [a, b] (fa, fb of opposite signs): the end of the
        final bracket on the inside (inside() >= 0)."""
        side = 0
        for _ in range(100):
            if b - a <= 1e-13 * max(1.0, abs(b)):
                break
            m = (a * fb - b * fa) / (fb - fa)
            if not a < m < b:
                m = 0.5 * (a + b)
            fm = inside(m)
            if fm == 0.0:
                return m
            if (fm >= 0.0) == (fa >= 0.0):
                a, fa = m, fm
                if side == -1:
                    fb *= 0.5
                side = -1
            else:
                b, fb = m, fm
                if side == 1:
                    fa *= 0.5
                side = 1
        return a if fa >= 0.0 else b

    ts = np.linspace(lo, hi, n + 1)
    c, s_ = np.cos(rate * ts), np.sin(rate * ts)
    dist2 = np.zeros(n + 1)
    for i in range(3):
        gi = pp[i] + vv[i] * ts - npar[i] - nperp[i] * c - ncross[i] * s_
        if i == 2:
            gi -= 0.5 * gam * ts * ts
        dist2 += (gi - center[i]) ** 2
    fs = (r2 - dist2).tolist()
    tl = ts.tolist()
    out: list[tuple[float, float]] = []
    start = lo if fs[0] >= 0.0 else None
    for i in range(n):
        f0, f1 = fs[i], fs[i + 1]
        if f0 < 0.0 <= f1:
            start = edge(tl[i], tl[i + 1], f0, f1)
        elif f0 >= 0.0 > f1 and start is not None:
            end = edge(tl[i], tl[i + 1], f0, f1)
            if end > start:
                out.append((start, end))
            start = None
    if start is not None:
        out.append((start, hi))
    return out


def ref_refine_root(f: Callable[[float], _Eval], a: _Eval, b: _Eval, lo: float, hi: float) -> _Eval:
    """Stationary point of J between a and b with slope(a) < 0 <= slope(b).

    Illinois-modified regula falsi (superlinear, always bracketed) on dJ/dT.
    """
    ta, fa = a[0], a[2]
    tb, fb = b[0], b[2]
    side = 0
    best = b
    t_prev = math.inf
    for _ in range(80):
        t = (ta * fb - tb * fa) / (fb - fa)
        if not ta < t < tb:
            t = 0.5 * (ta + tb)
        e = f(t)
        best = e
        fe = e[2]
        if fe < 0.0:
            ta, fa = t, fe
            if side == -1:
                fb *= 0.5
            side = -1
        elif fe > 0.0:
            tb, fb = t, fe
            if side == 1:
                fa *= 0.5
            side = 1
        else:
            break
        if tb - ta <= 1e-13 * tb or abs(t - t_prev) <= 1e-14 * t:
            break
        t_prev = t
    return best


def ref_scan_interval(
    f: Callable[[float], _Eval], lo: float, hi: float, n_scan: int
) -> tuple[_Eval, str]:
    """Global minimiser of J on [lo, hi]: scan dJ/dT, refine each - to + sign change, and
    compare with the interval ends."""
    if hi - lo <= 1e-12 * max(1.0, hi):
        return f(lo), "lower"
    # denser near lo, where J varies fastest (J ~ T^-5 for small T)
    evals = [f(lo + (hi - lo) * (i / n_scan) ** 2) for i in range(n_scan)] + [f(hi)]
    best, bound = evals[0], "lower"
    if evals[-1][1] < best[1]:
        best, bound = evals[-1], "upper"
    for e0, e1 in itertools.pairwise(evals):
        if e0[2] < 0.0 <= e1[2]:
            cand = ref_refine_root(f, e0, e1, lo, hi)
            if cand[1] < best[1]:
                best, bound = cand, ""
    return best, bound


def test_g_functions_and_end_matrix_match_the_plain_float_code():
    rng = np.random.default_rng(21)
    for x in np.concatenate([[0.0, 1.5], rng.uniform(0.0, 1.5, 200)]):
        assert np.allclose(kern.g_functions(x), ref_g_functions(x), rtol=1e-15, atol=0)
    for x in np.concatenate([[0.0, 1.5, 1.5 + 1e-12], rng.uniform(0.0, 60.0, 300)]):
        ours = np.array(kern.end_matrix(x, _X_SWITCH))
        theirs = np.array(ref_matrix(x))
        assert np.max(np.abs(ours - theirs)) <= 1e-14 * np.max(np.abs(theirs))


def test_axis_solution_matches_the_plain_float_code():
    rng = np.random.default_rng(22)
    for _ in range(300):
        alpha = float(rng.choice([1.0, rng.uniform(1e-3, 1.0)]))
        beta = 1.0 - alpha
        k = math.sqrt(beta / alpha)
        T = float(rng.uniform(0.02, 3.0))
        mi = ref_matrix(k * T)
        args = (T, k, alpha, beta, mi, *rng.normal(size=5))
        ours = np.array(kern.axis_solution(*args)[:5])
        theirs = np.array(ref_axis(*args))
        assert np.max(np.abs(ours - theirs)) <= 1e-13 * np.max(np.abs(theirs))


def _translation_inputs(rng: np.random.Generator):
    problem = random_problem(rng)
    alpha = float(rng.choice([1.0, 0.5, 0.1, 0.02, 2e-3]))
    tool = problem.tool
    consts = problem.flight.catch_target(problem.l_h)
    pp, vv, aa = (tuple(float(x) for x in v) for v in (tool.p, tool.v, tool.a))
    k = math.sqrt((1.0 - alpha) / alpha)
    args = (k, alpha, 1.0 - alpha, _axes(pp, vv, aa, consts), consts.rate, _X_SWITCH, False)
    ref = ref_cost_slope_fn(k, alpha, 1.0 - alpha, pp, vv, aa, consts)
    return consts, args, ref


def test_cost_slope_matches_the_plain_float_code():
    rng = np.random.default_rng(23)
    for _ in range(100):
        _, args, ref = _translation_inputs(rng)
        for T in rng.uniform(0.01, 3.0, 5):
            ours = np.array(kern.cost_slope(T, *args))
            theirs = np.array(ref(T))
            assert np.max(np.abs(ours - theirs)) <= 1e-12 * np.max(np.abs(theirs))


def test_scan_and_refinement_match_the_plain_float_code():
    # the same catch time and bound (the number of evaluations may differ: near the root the
    # sign of dJ/dT is decided by rounding, and the two codes round differently)
    rng = np.random.default_rng(24)
    bounds = ("", "lower", "upper")
    for _ in range(200):
        _, args, ref = _translation_inputs(rng)
        count = [0]

        def f(T: float, ref=ref, count=count) -> _Eval:
            count[0] += 1
            return (T, *ref(T))

        lo = float(rng.uniform(0.01, 0.4))
        hi = lo + float(rng.choice([1e-13, rng.uniform(0.05, 2.5)]))
        t, c, sl, bound, n = kern.scan_interval(lo, hi, 16, *args)
        (t_ref, c_ref, s_ref), bound_ref = ref_scan_interval(f, lo, hi, 16)
        assert bounds[bound] == bound_ref
        assert n == 1 if hi - lo < 1e-12 else n >= 17
        assert t == pytest.approx(t_ref, rel=1e-12)
        assert c == pytest.approx(c_ref, rel=1e-11)
        assert sl == pytest.approx(s_ref, rel=1e-9, abs=1e-9 * abs(c_ref) / t_ref)


def test_reach_intervals_match_the_plain_float_code():
    rng = np.random.default_rng(25)
    found = 0
    for _ in range(200):
        problem = random_problem(rng)
        consts = problem.flight.catch_target(problem.l_h)
        pp, vv, gam, npar, nperp, ncross, rate = consts
        lo, hi = 0.01, float(rng.uniform(0.3, 1.5))
        g, _ = _target(consts, float(rng.uniform(lo, hi)))
        center = np.asarray(g) + rng.normal(size=3) * 0.3
        r2 = float(rng.uniform(0.05, 0.6)) ** 2
        tgt = np.array([pp, vv, npar, nperp, ncross])
        ours = kern.reach_intervals(tgt, gam, rate, lo, hi, center, r2, 48)
        theirs = ref_reach_intervals(consts, lo, hi, tuple(center), r2)
        assert ours.shape == (len(theirs), 2)
        if theirs:
            np.testing.assert_allclose(ours, np.array(theirs), rtol=1e-12, atol=1e-14)
            found += 1
    assert found >= 50  # the cases do exercise the refinement


# -- NumPy reference of the verification kernels: the former vectorised plan_residuals -----

_BLOCKS = np.array([0, 3, 6, 9, 12, 15, 19])  # w, a, b, y, m, q, J
_DENSE = np.linspace(0.0, 1.0, 8)


def _norm(x: np.ndarray) -> float:
    return math.sqrt(float(x @ x))


def reference_plan_residuals(plan) -> dict[str, float]:
    """plan_residuals with NumPy: the basis by TranslationSolution.derivatives, the dense output
    by RotationSolution.states_and_rates, the right-hand side by rotation_rhs."""
    problem, trans, rot = plan.problem, plan.translation, plan.rotation
    tool = problem.tool
    alpha, beta, T = problem.alpha, problem.beta, plan.t_f
    out: dict[str, float] = {}
    D = trans.derivatives(np.concatenate([[0.0, T], np.linspace(0.0, T, 33)]), order=6)
    g = problem.catch_point(T)
    out["bc0_p"] = _norm(D[0, 0] - tool.p)
    out["bc0_v"] = _norm(D[1, 0] - tool.v)
    out["bc0_a"] = _norm(D[2, 0] - tool.a)
    out["bcf_p"] = _norm(D[0, 1] - g)
    if problem.mode == "matched":
        out["bcf_v"] = _norm(D[1, 1] - problem.catch_velocity(T))
        out["bcf_a"] = _norm(D[2, 1] - problem.catch_acceleration(T))
    else:
        out["bcf_v"] = _norm(D[1, 1])
        out["bcf_a"] = _norm(D[2, 1])
    D4, D6 = beta * D[4, 2:], alpha * D[6, 2:]
    scale = max(float(np.max(np.abs(D4))), float(np.max(np.abs(D6))), 1e-300)
    out["ode_translation"] = float(np.max(np.abs(D4 - D6))) / scale
    tt = (rot.t_steps[:, None] + rot.h_steps[:, None] * _DENSE[None, :]).ravel()
    Xa, dXa = rot.states_and_rates(np.concatenate([[0.0, T], tt]))
    X, dX = Xa[:2], dXa[1]
    R = rot.R0[None] @ quat_to_rotation_batch(Xa[:2, 15:19].T)
    out["bc0_R"] = _norm((R[0] - tool.R).ravel())
    out["bc0_omega"] = _norm(X[0, 0:3] - tool.omega)
    out["bc0_omega_dot"] = _norm(X[0, 3:6] - tool.omega_dot)
    n = problem.flight.normal(T)
    z_tool = R[1][:, 2]
    out["bcf_normal"] = math.atan2(_norm(np.cross(z_tool, n)), float(z_tool @ n))
    if problem.mode == "matched":
        f = problem.flight
        out["bcf_omega"] = _norm(R[1] @ X[1, 0:3] - f.R(T) @ f.omega(T))
    else:
        out["bcf_omega"] = _norm(X[1, 0:3])
    out["bcf_omega_dot"] = _norm(X[1, 3:6])
    a, b = X[1, 3:6], X[1, 6:9]
    z = -dX[9:12] + 0.5 * alpha * np.cross(a, b)
    zs = max(_norm(z), _norm(rot.mu), _norm(dX[9:12]))
    out["natural_yaw"] = abs(float(z[2])) / max(zs, 1e-300) if zs > 0.0 else 0.0
    Xg, dXg = Xa[2:], dXa[2:]
    f = rotation_rhs(Xg.T, alpha, beta).T
    block = np.maximum(
        np.maximum.reduceat(np.max(np.abs(dXg), axis=0), _BLOCKS),
        np.maximum.reduceat(np.max(np.abs(Xg), axis=0), _BLOCKS) / T,
    )
    err = np.maximum.reduceat(np.max(np.abs(dXg - f), axis=0), _BLOCKS)
    out["ode_rotation"] = float(
        np.max(np.where(block > 0.0, err / np.where(block > 0.0, block, 1.0), err))
    )
    q = Xg[:, 15:19]
    out["quaternion_norm"] = float(np.max(np.abs(np.sum(q * q, axis=1) - 1.0)))
    return out


def test_rotation_rhs_point_matches_the_vectorised_rhs():
    rng = np.random.default_rng(31)
    X = rng.normal(size=(N, 50))
    for alpha in (0.01, 0.4, 1.0):
        ref = rotation_rhs(X, alpha, 1.0 - alpha)
        for j in range(X.shape[1]):
            ours = kern.rotation_rhs_point(np.ascontiguousarray(X[:, j]), alpha, 1.0 - alpha)
            assert np.max(np.abs(ours - ref[:, j])) <= 1e-14 * np.max(np.abs(ref[:, j]))


@pytest.mark.parametrize("regime", [0, 1])
def test_translation_basis_matches_the_vectorised_basis(regime):
    rng = np.random.default_rng(32 + regime)
    for _ in range(30):
        T = float(rng.uniform(0.05, 2.0))
        k = float(rng.uniform(0.0, 1.5 / T) if regime == 0 else rng.uniform(1.5 / T, 40.0 / T))
        ts = rng.uniform(0.0, T, 5)
        ref = _basis(ts, T, k, regime, 6)
        for i, t in enumerate(ts):
            ours = kern.translation_basis(t, T, k, regime, 6)
            scale = np.maximum(np.max(np.abs(ref[:, i]), axis=1, keepdims=True), 1e-300)
            assert np.max(np.abs(ours - ref[:, i]) / scale) <= 1e-12


@pytest.mark.parametrize("mode", ["stop", "matched"])
def test_plan_residuals_match_the_numpy_residuals(mode):
    # the compiled verification and the vectorised one agree on random plans: each residual
    # to rounding of the quantity it is relative to
    rng = np.random.default_rng(33)
    checked = 0
    for _ in range(40):
        plan = plan_catch(replace(random_problem(rng), mode=mode))
        if plan.rotation is None or not plan.rotation.has_trajectory:
            continue
        ours = plan_residuals(plan)
        ref = reference_plan_residuals(plan)
        assert ours.keys() == ref.keys() | {"stationarity"}  # (not a kernel)
        for key, value in ref.items():
            # the residuals of a good plan are rounding-level numbers themselves, which two
            # codes round differently: agreement to 1e-12 (the problems are of size ~1)
            assert abs(ours[key] - value) <= 1e-12 + 1e-6 * abs(value), key
        checked += 1
    assert checked >= 30


def reference_free_axis(T: float, k: float, w0: float, w1: float) -> np.ndarray:
    """The jet (w'', w''', w'''') at 0 of one free-end axis by a 4x4 solve in the raw basis
    {1, t, cosh kt, sinh kt} (conditions w(0), w'(0), w(T) = w'(T) = 0; the natural condition
    holds in that basis by construction). Usable for k T >= 0.3."""
    kT = k * T
    A = np.array(
        [
            [1.0, 0.0, 1.0, 0.0],
            [0.0, 1.0, 0.0, k],
            [1.0, T, math.cosh(kT), math.sinh(kT)],
            [0.0, 1.0, k * math.sinh(kT), k * math.cosh(kT)],
        ]
    )
    _, _, a, b = np.linalg.solve(A, [w0, w1, 0.0, 0.0])
    return np.array([k**2 * a, k**3 * b, k**4 * a])


def reference_free_axis_cubic(T: float, w0: float, w1: float) -> np.ndarray:
    """The k = 0 limit: the cubic with w(0) = w0, w'(0) = w1, w(T) = w'(T) = 0."""
    c2, c3 = np.linalg.solve(np.array([[T**2 / 2, T**3 / 6], [T, T**2 / 2]]), [-w0 - w1 * T, -w1])
    return np.array([c2, c3, 0.0])


def test_free_axis_jet_matches_the_raw_basis():
    # the kernel's well-conditioned form (series below k T = 1) against the raw basis; small
    # k T against the cubic limit, to first order in (k T)^2
    rng = np.random.default_rng(40)
    for _ in range(300):
        T = float(rng.uniform(0.05, 1.5))
        k = float(rng.uniform(0.3, 12.0)) / T
        w0, w1 = rng.normal(size=2) * [30.0, 50.0]
        ours = np.array(kern.free_axis_jet(T, k, w0, w1))
        ref = reference_free_axis(T, k, w0, w1)
        assert np.max(np.abs(ours - ref)) <= 1e-9 * np.max(np.abs(ref)), (T, k)
    for kT in (0.0, 1e-4, 1e-2, 0.1):
        T, w0, w1 = 0.6, 40.0, -20.0
        ours = np.array(kern.free_axis_jet(T, kT / T, w0, w1))
        ref = reference_free_axis_cubic(T, w0, w1)
        assert np.max(np.abs(ours[:2] - ref[:2])) <= (kT**2 + 1e-14) * np.max(np.abs(ref))
    # continuity across the series switch at k T = 1
    below = np.array(kern.free_axis_jet(1.0, 1.0 - 1e-12, 5.0, 7.0))
    above = np.array(kern.free_axis_jet(1.0, 1.0, 5.0, 7.0))
    assert np.max(np.abs(below - above)) <= 1e-11 * np.max(np.abs(above))


def reference_linear_guess(P) -> np.ndarray:
    """The linearised guess with NumPy and the plain-float translation algebra."""
    c = float(np.clip(P.q0[2], -1.0, 1.0))
    axis = np.cross(E3, P.q0)
    s = float(np.linalg.norm(axis))
    angle = math.atan2(s, c)
    axis = axis / s if s > 1e-12 else np.array([1.0, 0.0, 0.0])
    theta_f = angle * axis
    w, w1 = P.w0, P.dw0
    al, be = P.alpha, P.beta
    k = math.sqrt(be / al)
    mi = ref_matrix(k * P.T)
    q = mi[-1]
    jet = np.empty((3, 3))
    T, T3 = P.T, P.T**3
    for i in range(2):  # x, y: fixed end angles; z, the yaw, free (reference_free_axis)
        *_, u3, u4, u5 = ref_axis(T, k, al, be, mi, 0.0, w[i], w1[i], theta_f[i], 0.0)
        if q < 0.0:
            jet[:, i] = (6.0 * u3 / T3, u4 / (T3 * T), u5 / (T3 * T * T))
        else:
            jet[:, i] = (
                6.0 * u3 / T3 - k**3 * (u4 - q * u5),
                k**4 * (u4 + q * u5),
                k**5 * (q * u5 - u4),
            )
    if k * T >= 0.3:
        jet[:, 2] = reference_free_axis(T, k, w[2], w1[2])
    else:
        jet[:, 2] = kern.free_axis_jet(T, k, w[2], w1[2])  # (checked on its own above)
    w2, w3, w4 = jet
    x = np.cross
    b0 = w2 + 0.5 * x(w, w1)
    Db = w3 + x(w, w2) + 0.25 * x(w, x(w, w1))
    y0 = be * w1 - al * Db
    m0 = -be * w2 + al * (
        w4 + x(w, w3) + 1.5 * x(w1, w2) + 0.5 * x(w1, x(w, w1)) + 0.25 * x(w, x(w, w2))
    )
    return np.concatenate([b0, y0, [P.e1 @ m0, P.e2 @ m0]])


def test_linear_guess_matches_the_numpy_code():
    rng = np.random.default_rng(41)
    for _ in range(100):
        R0 = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        R0 *= np.sign(np.linalg.det(R0))
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        alpha = float(rng.choice([1.0, rng.uniform(1e-3, 1.0)]))
        T = float(rng.uniform(0.05, 2.0))
        P = setup_problem(
            RotationProblem(R0, rng.normal(size=3), rng.normal(size=3) * 3, n, T, alpha, 1 - alpha)
        )
        ours = kern.linear_guess(P.q0, P.w0, P.dw0, P.e1, P.e2, T, alpha, 1 - alpha, _X_SWITCH)
        theirs = reference_linear_guess(P)
        assert np.max(np.abs(ours - theirs)) <= 1e-12 * np.max(np.abs(theirs))


def test_translation_solution_matches_the_plain_float_assembly():
    # coefficients, cost and slope at T against the former assembly (catch point by _target)
    rng = np.random.default_rng(42)
    for _ in range(200):
        consts, args, _ = _translation_inputs(rng)
        k, alpha, beta, axes = args[:4]
        p0, v0, a0 = axes[:, 7], axes[:, 4], axes[:, 5]
        T = float(rng.uniform(0.02, 2.5))
        coeffs, cost, slope, regime, finite = kern.translation_solution(T, *args)
        g, dg = _target(consts, T)
        mi = ref_matrix(k * T)
        assert finite and regime == (0 if mi[-1] < 0.0 else 1)
        ref = np.empty((3, 6))
        ref_cost = ref_slope = 0.0
        for i in range(3):
            c, s, u3, u4, u5 = ref_axis(T, k, alpha, beta, mi, p0[i], v0[i], a0[i], g[i], dg[i])
            ref_cost += c
            ref_slope += s
            if regime == 0:
                ref[i] = (p0[i], v0[i], 0.5 * a0[i], u3 / T**3, u4 / T**4, u5 / T**5)
            else:
                ref[i] = (p0[i], v0[i], 0.5 * a0[i], u3 / T**3, u4, u5)
        assert np.max(np.abs(coeffs - ref)) <= 1e-13 * np.max(np.abs(ref))
        assert cost == pytest.approx(ref_cost, rel=1e-13)
        assert slope == pytest.approx(ref_slope, rel=1e-11, abs=1e-12 * abs(ref_cost) / T)


def test_end_matrix_inverts_the_basis_at_the_end_time():
    """Independent of the cofactor code: invert the end conditions built from ``_basis``.

    Rows are value, T x velocity and T^2 x acceleration at T of basis functions 3..5, in the
    scaled unknowns (c3 T^3, c4 T^4, c5 T^5 in the G basis; c3 T^3, c4, c5 in the exponential).
    """
    rng = np.random.default_rng(23)
    for x in np.concatenate([[1e-9, 1.5, 1.5 + 1e-9, 60.0], rng.uniform(0.0, 60.0, 200)]):
        T = float(rng.uniform(0.05, 2.0))
        regime = 0 if x <= _X_SWITCH else 1
        B = _basis(np.array([T]), T, x / T, regime, 2)[:, 0, 3:]  # (derivative, function)
        powers = (3, 4, 5) if regime == 0 else (3, 0, 0)
        M = np.array([[T**r * B[r, j] / T ** powers[j] for j in range(3)] for r in range(3)])
        inverse = np.array(kern.end_matrix(float(x), _X_SWITCH)[:9]).reshape(3, 3)
        assert np.max(np.abs(inverse @ M - np.eye(3))) <= 1e-10


def test_co_rotating_tilt_jet_is_the_turned_tilt_rate():
    # the jet of w_xy(t) = Rz(-psi(t)) nu(t) at 0, against a polynomial fit of that product
    # evaluated with cos and sin on [-h, h] (psi' = w_z, nu the per-axis tilt solution)
    rng = np.random.default_rng(31)
    for _ in range(20):
        T, alpha = float(rng.uniform(0.2, 1.0)), float(rng.uniform(0.01, 0.9))
        k = math.sqrt((1 - alpha) / alpha)
        mi = kern.end_matrix(k * T, _X_SWITCH)
        w0, dw0 = rng.normal(size=3), rng.normal(size=3) * 3
        tilt = (float(rng.normal()) * 0.3, float(rng.normal()) * 0.3)
        wz = tuple(float(x) for x in rng.normal(size=5) * [20, 50, 100, 300, 1000])
        ours = kern.co_rotating_tilt_jet(T, k, alpha, 1 - alpha, mi, w0, dw0, tilt, wz)
        nu1 = np.array([dw0[0] - wz[0] * w0[1], dw0[1] + wz[0] * w0[0]])
        nu_coef = np.zeros((5, 2))
        for i in range(2):
            out = kern.axis_solution(T, k, alpha, 1 - alpha, mi, 0.0, w0[i], nu1[i], tilt[i], 0.0)
            nu_coef[:, i] = [w0[i], nu1[i], out[5] / 2, out[6] / 6, out[7] / 24]
        psi_coef = [0.0] + [wz[j - 1] / math.factorial(j) for j in range(1, 5)]
        h = 0.01
        t = np.linspace(-h, h, 41)
        nu = np.stack([np.polyval(nu_coef[::-1, i], t) for i in range(2)], axis=1)
        psi = np.polyval(psi_coef[::-1], t)
        wx = np.cos(psi) * nu[:, 0] + np.sin(psi) * nu[:, 1]
        wy = -np.sin(psi) * nu[:, 0] + np.cos(psi) * nu[:, 1]
        for i, w in enumerate((wx, wy)):
            fit = np.polynomial.Polynomial.fit(t, w, 10, domain=[-h, h]).convert().coef
            for n in (2, 3, 4):
                ref = fit[n] * math.factorial(n)
                assert ours[n - 2, i] == pytest.approx(ref, rel=1e-4, abs=1e-6 * (1 + abs(ref)))


def reference_shift(prev, elapsed: float, problem: RotationProblem) -> np.ndarray:
    """The warm start's shift with NumPy: the previous plan's state at ``elapsed`` by its dense
    output, the remainder's and the new problem's linearised guesses by
    :func:`reference_linear_guess`, ``u = u_prev(elapsed) + lin(new) - lin(remainder)``."""
    X = prev.states(elapsed)[0]
    R_el = prev.rotation(elapsed)[0]
    w_end = np.array([*prev.omega_end_xy, prev.omega_end_z])
    old = shooting_problem(
        R_el, X[0:3], X[3:6], prev.n, prev.T - elapsed, prev.alpha, prev.beta, w_end
    )
    new = setup_problem(problem)
    lin_old, lin_new = reference_linear_guess(old), reference_linear_guess(new)
    R_rel = problem.R0.T @ R_el
    b = R_rel @ (X[6:9] - lin_old[0:3]) + lin_new[0:3]
    y = R_rel @ (X[9:12] - lin_old[3:6]) + lin_new[3:6]
    m = R_rel @ (X[12:15] - lin_old[6] * old.e1 - lin_old[7] * old.e2)
    m = m + lin_new[6] * new.e1 + lin_new[7] * new.e2
    return np.concatenate([b, y, [new.e1 @ m, new.e2 @ m]])


def test_shift_unknowns_matches_the_numpy_shift():
    # the compiled shift against the NumPy one on random plans, shifted by random times to
    # new problems with other normals, catch times and tool rates
    rng = np.random.default_rng(44)
    checked = 0
    for _ in range(40):
        plan = plan_catch(random_problem(rng))
        rot = plan.rotation
        if not plan.ok or rot is None:
            continue
        elapsed = float(rng.uniform(0.0, 0.6 * rot.T))
        R = rot.rotation(elapsed)[0] @ np.asarray(pin.exp3(rng.normal(size=3) * 0.05))
        n = np.asarray(pin.exp3(rng.normal(size=3) * 0.05)) @ rot.n
        X = rot.states(elapsed)[0]
        w0 = X[0:3] + rng.normal(size=3) * 0.1
        T = (rot.T - elapsed) * float(rng.uniform(0.95, 1.05))
        problem = RotationProblem(R, w0, X[3:6], n, T, rot.alpha, rot.beta)
        ours = shifted_unknowns(rot, elapsed, problem)
        theirs = reference_shift(rot, elapsed, problem)
        assert ours is not None
        assert np.max(np.abs(ours - theirs)) <= 1e-10 * np.max(np.abs(theirs))
        checked += 1
    assert checked >= 30


def test_target_axes_are_the_plain_float_constants():
    rng = np.random.default_rng(45)
    for _ in range(50):
        problem = random_problem(rng)
        tool = problem.tool
        consts = problem.flight.catch_target(problem.l_h)
        pp, vv, aa = (tuple(float(x) for x in v) for v in (tool.p, tool.v, tool.a))
        flat = np.array([*consts.p0, *consts.v0, consts.gravity, *consts.n_par,
                         *consts.n_perp, *consts.n_cross, consts.rate])  # fmt: skip
        ours = kern.target_axes(np.array(pp), np.array(vv), np.array(aa), flat)
        np.testing.assert_array_equal(ours, _axes(pp, vv, aa, consts))


def test_free_translation_is_the_best_scan_of_its_intervals():
    # the lowest J over the intervals by the plain-float scan, and the solution there
    rng = np.random.default_rng(46)
    bounds = ("", "lower", "upper")
    for _ in range(100):
        _, args, ref = _translation_inputs(rng)
        k, alpha, beta, axes, rate, x_switch, matched = args
        edges = np.sort(rng.uniform(0.01, 2.5, 2 * int(rng.integers(1, 4))))
        window = edges.reshape(-1, 2)

        def f(T: float, ref=ref) -> _Eval:
            return (T, *ref(T))

        best = min(
            (ref_scan_interval(f, float(lo), float(hi), 16) for lo, hi in window),
            key=lambda e: e[0][1],
        )
        coeffs, T, cost, _, _, finite, code, n = kern.free_translation(
            axes, window, 16, k, alpha, beta, rate, x_switch, matched
        )
        assert finite and bounds[code] == best[1]
        assert n >= 17 * len(window)
        assert abs(T - best[0][0]) <= 1e-12 * T
        assert abs(cost - best[0][1]) <= 1e-11 * abs(cost)
        ref_coeffs, *_ = kern.translation_solution(T, *args)  # (checked above on its own)
        np.testing.assert_array_equal(coeffs, ref_coeffs)


def reference_newton(P, u, tol, max_iter, cold, chord_first):
    """The damped inexact Newton iteration of ``rotation_shooting.newton`` in Python, on the
    Python evaluation of the shooting map (``rotation_shooting.evaluate``) and LAPACK's dgesv
    through SciPy: (u, status, iterations, residual)."""
    rate = 0.0 if chord_first else None
    jac, chord, history = None, False, []
    res, status, it = math.inf, "solver_failed", 0
    E = evaluate(P, u, _EPS_LOOSE if cold else _EPS, True)
    for it in range(1, max_iter + 1):  # noqa: B007 (iterations are reported)
        if E is None:
            break
        res = E.residual
        history.append(res)
        if len(history) > _STAGNATION and res > 0.5 * history[-1 - _STAGNATION]:
            break
        if E.eps != _EPS and res <= _LOOSE_FLOOR:
            E = evaluate(P, u, _EPS, True)
            continue
        if res <= tol:
            status = "ok"
            break
        newton = E.jacobian is not None
        if newton:
            jac = E.jacobian
        elif not chord or jac is None:
            E = evaluate(P, u, _EPS, True)
            continue
        _, _, du, info = dgesv(jac, -E.F)
        assert info == 0
        predicted = (1.0 if rate is None else rate) * res * res
        eps = _EPS if predicted < 1e-3 or not newton else _EPS_LOOSE
        with_jacobian = newton and predicted > 1e-6
        lam = 1.0
        for _ in range(10):
            trial = evaluate(P, u + lam * du, eps, with_jacobian)
            if trial is not None and trial.residual < (1.0 - 1e-4 * lam) * res:
                if lam == 1.0 and newton and res > 0.0:
                    rate = trial.residual / (res * res)
                chord = lam == 1.0 and trial.residual <= 1e-2 * res
                u = u + lam * du
                E = trial
                break
            lam *= 0.5
            eps, with_jacobian = _EPS, False
        else:
            if E.eps == _EPS and res <= _STALL_TOL * min(1.0, P.T):
                status = "ok"
            break
    return u, status, it, res


@pytest.mark.parametrize("warm", [False, True])
def test_compiled_newton_matches_the_python_iteration(warm):
    # the same iterates to rounding (the step's elimination is not LAPACK's blocked one), so
    # the same statuses, iteration counts and solutions; warm: from a perturbed solution
    rng = np.random.default_rng(47 + warm)
    checked = 0
    for _ in range(30):
        p = sample_envelope(rng)  # rates scaled down: Newton alone converges on most
        problem = replace(p, omega0=0.2 * p.omega0, omega_dot0=0.2 * p.omega_dot0)
        P = setup_problem(problem)
        u0 = kern.linear_guess(
            P.q0, P.w0, P.dw0, P.e1, P.e2, P.T, P.alpha, P.beta, _X_SWITCH, float(P.w_end[2])
        )
        if warm:
            u_sol, status, *_ = newton(P, u0, 1e-10, 30)
            if status != "ok":
                continue
            u0 = u_sol * (1.0 + 1e-3 * rng.normal(size=8))
        ours = newton(P, u0, 1e-10, 30, cold=not warm, chord_first=warm)
        ref = reference_newton(P, u0, 1e-10, 30, not warm, warm)
        if ref[1] != "ok":  # (a diverging iteration amplifies the two codes' rounding)
            assert ours[1] != "ok" or ours[3] <= 1e-10
            continue
        assert ours[1] == "ok" and ours[2] == ref[2] and ours[4] is not None
        assert np.max(np.abs(ours[0] - ref[0])) <= 1e-9 * np.max(np.abs(ref[0]))
        checked += 1
    assert checked >= 8


def reference_warm(f, refine, lo: float, hi: float, t_guess: float):
    """The warm start of the free final time in Python (the former ``_warm``) on the
    evaluations ``f(T) -> (T, J, dJ/dT)`` and the root refinement ``refine(a, b)``:
    ((T, J, dJ/dT), bound) or None for the global scan."""

    def end():
        e_lo, e_hi = f(lo), f(hi)
        if e_lo[2] >= 0.0 and e_lo[1] <= e_hi[1]:
            return e_lo, "lower"
        if e_hi[2] <= 0.0 and e_hi[1] <= e_lo[1]:
            return e_hi, "upper"
        return None

    if not lo < t_guess < hi:
        return end()
    if min(t_guess - lo, hi - t_guess) <= 0.02 * t_guess:
        at_end = end()
        if at_end is not None:
            return at_end
    h = 1e-3 * t_guess
    e0, e1 = f(max(t_guess - h, lo)), f(min(t_guess + h, hi))
    for _ in range(12):
        if e0[2] < 0.0 <= e1[2]:
            break
        if e1[2] == e0[2]:
            return None
        t2 = e1[0] - e1[2] * (e1[0] - e0[0]) / (e1[2] - e0[2])
        if not lo < t2 < hi:
            return None
        e2 = f(t2)
        if e2[2] < 0.0 <= max(e0[2], e1[2]):
            e0, e1 = e2, (e0 if e0[2] >= 0.0 else e1)
        elif e2[2] >= 0.0 > min(e0[2], e1[2]):
            e0, e1 = (e0 if e0[2] < 0.0 else e1), e2
        else:
            e0, e1 = (e1, e2) if e1[0] < e2[0] else (e2, e1)
    else:
        return None
    best = refine(e0, e1)
    if best[1] <= f(lo)[1] and best[1] <= f(hi)[1]:
        return best, ""
    return None


def test_warm_translation_matches_the_plain_float_warm_start():
    # the same decisions (an end, an interior minimiser or the scan), catch times and numbers
    # of evaluations from random guesses (inside, near an end, outside the interval): the
    # control flow in Python on the compiled cost and refinement (checked above on their own)
    rng = np.random.default_rng(48)
    bounds = ("", "lower", "upper")
    decided = 0
    for _ in range(200):
        _, args, _ = _translation_inputs(rng)
        lo = float(rng.uniform(0.01, 0.4))
        hi = lo + float(rng.uniform(0.05, 2.0))
        guess = float(rng.choice([rng.uniform(lo, hi), lo * 1.01, hi * 0.99, hi + 0.1]))
        count = [0]

        def f(T: float, args=args, count=count) -> _Eval:
            count[0] += 1
            return (T, *kern.cost_slope(T, *args))

        def refine(a: _Eval, b: _Eval, args=args, count=count) -> _Eval:
            t, c, sl, n = kern.refine_root(*a, *b, *args)
            count[0] += n
            return t, c, sl

        code, T, n = kern.warm_translation(lo, hi, guess, *args)
        theirs = reference_warm(f, refine, lo, hi, guess)
        assert n == count[0]
        if theirs is None:
            assert code == -1
            continue
        (t_ref, *_), bound = theirs
        assert bounds[code] == bound and t_ref == T
        decided += 1
    assert decided >= 40
