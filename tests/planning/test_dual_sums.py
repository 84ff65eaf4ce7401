"""The rotation's integration against its former code, kept here as the reference: the same
Taylor coefficients, steps and end states to the last bit.

- the product-rule sums of the dual Taylor recursion as one 8-wide vector
  (:mod:`tosscatch.planning.catch._kernels.dual_sums`) against the scalar loop they replace
  (kept here, compiled into the kernel's own code with its flags), and against their
  plain-Python form to rounding;
- the step control without arrays, the derivative columns' Horner sums from their own order
  and the step records grown on demand (:func:`integrate_rotation`) against the former loop;

The Newton iteration consumes only these (and the unchanged end map), so its iterates are the
former ones too.
"""

from __future__ import annotations

import math
import types

import numpy as np
import numpy.typing as npt
import pytest
from llvmlite import binding  # type: ignore[import-untyped]
from numba import njit

from tosscatch._validate import Array
from tosscatch.planning.catch import sample_envelope
from tosscatch.planning.catch._kernels.dual_sums import dual_sums
from tosscatch.planning.catch._kernels.rotation import (
    _dual_terms,
    integrate_rotation,
    taylor_rotation,
)
from tosscatch.planning.catch.rotation_shooting import initial_guess, setup_problem
from tosscatch.planning.catch.rotation_system import (
    _DUAL_ORDER,
    _EPS,
    _MAX_STEPS,
    _ORDER,
    recursion_table,
)

IntArray = npt.NDArray[np.intp]

#: The vector sums always fuse their multiply-adds (``llvm.fma``); the former scalar loop
#: fuses them only on a host with FMA instructions (``fastmath={"contract"}``), so the two
#: are the same to the last bit there and agree to rounding elsewhere.
bit_for_bit = pytest.mark.skipif(
    "+fma" not in binding.get_host_cpu_features().flatten().split(","),
    reason="the former scalar loop fuses multiply-adds only on a host with FMA",
)
_BLOCKS = (0, 3, 6, 9, 12, 15, 19)


@njit(fastmath={"contract"})
def former_dual_sums(C: Array, k: int, ia: int, ib: int) -> tuple[float, ...]:
    """The former scalar loop of :func:`taylor_rotation` (verbatim), the 8 derivative
    columns unrolled."""
    s0 = 0.0
    # product rule, the 8 derivative columns unrolled (kept in registers)
    s1 = s2 = s3 = s4 = s5 = s6 = s7 = s8 = 0.0
    for i in range(k + 1):
        a = C[i, ia]
        b = C[k - i, ib]
        a0 = a[0]
        b0 = b[0]
        s0 += a0 * b0
        s1 += a0 * b[1] + a[1] * b0
        s2 += a0 * b[2] + a[2] * b0
        s3 += a0 * b[3] + a[3] * b0
        s4 += a0 * b[4] + a[4] * b0
        s5 += a0 * b[5] + a[5] * b0
        s6 += a0 * b[6] + a[6] * b0
        s7 += a0 * b[7] + a[7] * b0
        s8 += a0 * b[8] + a[8] * b0
    return s0, s1, s2, s3, s4, s5, s6, s7, s8


def _with(kernel, **replaced):  # type: ignore[no-untyped-def]
    """The kernel's own code compiled with its flags, some of the functions it calls
    replaced."""
    fn = types.FunctionType(kernel.py_func.__code__, {**kernel.py_func.__globals__, **replaced})
    return njit(**kernel.targetoptions)(fn)


#: the former :func:`taylor_rotation`: the kernel's own code with the scalar loop above in
#: place of the vector sums
former_taylor = _with(taylor_rotation, _dual_terms=_with(_dual_terms, dual_sums=former_dual_sums))


@njit
def former_step_size(C: Array, eps: float, T: float) -> float:
    p = C.shape[0] - 1
    h = math.inf
    for b in range(len(_BLOCKS) + 1):
        ck_pair = np.zeros(2)
        scale = 0.0
        if b < len(_BLOCKS) - 1:
            lo, hi = _BLOCKS[b], _BLOCKS[b + 1]
            Tk = 1.0
            for k in range(3):
                for s in range(lo, hi):
                    scale = max(scale, abs(C[k, s, 0]) * Tk)
                Tk *= T
            for j in range(2):
                for s in range(lo, hi):
                    ck_pair[j] = max(ck_pair[j], abs(C[p - 1 + j, s, 0]))
        elif b == len(_BLOCKS) - 1:  # coefficients k + 1 of |a|^2 + |b|^2 (Cauchy products)
            Tk = T
            for j, k in enumerate((0, 1, p - 1, p)):
                total = 0.0
                for i in range(k + 1):
                    for s in range(3, 9):
                        total += C[i, s, 0] * C[k - i, s, 0]
                total = abs(total) / (k + 1)
                if j < 2:
                    scale = max(scale, total * Tk)
                    Tk *= T
                else:
                    ck_pair[j - 2] = total
        else:
            break
        if scale == 0.0:
            continue
        top = p if b == len(_BLOCKS) - 1 else p - 1  # the squares' pair is of order p, p + 1
        for j in range(2):
            ck = ck_pair[j] / scale
            if ck > 0.0:
                h = min(h, (eps / ck) ** (1.0 / (top + j)))
    return h


@njit
def former_integrate(
    X0: Array,
    T: float,
    eps: float,
    order: int,
    max_steps: int,
    quad: IntArray,
    quad_coef: Array,
    lin: IntArray,
    lin_coef: Array,
    dual_order: int = -1,
) -> tuple[int, Array, Array, Array, Array]:
    n, K = X0.shape
    ts = np.empty(max_steps)
    hs = np.empty(max_steps)
    Cs = np.empty((max_steps, order + 1, n))
    X = X0.copy()
    t = 0.0
    for step in range(max_steps):
        C = former_taylor(X, order, quad, quad_coef, lin, lin_coef, dual_order)
        h = min(former_step_size(C, eps, T), T - t)
        if not (0.0 < h < math.inf):
            break
        ts[step] = t
        hs[step] = h
        for k in range(order + 1):
            for s in range(n):
                Cs[step, k, s] = C[k, s, 0]
        # X(t + h) = sum_k h^k C_k (Horner)
        total = 0.0
        for s in range(n):
            for j in range(K):
                v = C[order, s, j]
                for k in range(order - 1, -1, -1):
                    v = v * h + C[k, s, j]
                X[s, j] = v
                total += v
        if not math.isfinite(total):  # inf or nan when any entry is (or overflows)
            break
        t += h
        if t >= T * (1.0 - 1e-15):
            m = step + 1
            return m, ts[:m].copy(), hs[:m].copy(), Cs[:m].copy(), X
    return 0, ts[:0].copy(), hs[:0].copy(), Cs[:0].copy(), X


def _table(alpha: float = 0.01) -> tuple:
    rec = recursion_table(alpha, 1.0 - alpha)
    return rec.quad, rec.quad_coef, rec.lin, rec.lin_coef


@bit_for_bit
@pytest.mark.parametrize("K", [1, 9])
def test_taylor_coefficients_are_the_former_scalar_loops_bit_for_bit(K: int) -> None:
    rng = np.random.default_rng(18)
    for alpha in (0.01, 0.3):
        tab = _table(alpha)
        for _ in range(20):
            X = rng.standard_normal((20, K)) * rng.uniform(0.1, 50.0)
            for dual in (-1, 12):
                ours = taylor_rotation(X, _ORDER, *tab, dual)
                ref = former_taylor(X, _ORDER, *tab, dual)
                np.testing.assert_array_equal(ours, ref)


def test_the_vector_sums_agree_with_their_plain_python_form() -> None:
    """The interpreted twins' arithmetic (no fused multiply-adds): equal to rounding."""
    rng = np.random.default_rng(7)
    C = rng.standard_normal((_ORDER + 1, 20, 9))
    compiled = njit(lambda C, k, a, b: dual_sums(C, k, a, b))
    for k in (0, 1, 5, 11):
        for ia, ib in ((0, 3), (6, 9), (16, 0), (19, 19)):
            ours = np.array(compiled(C, k, ia, ib))
            ref = np.array(dual_sums(C, k, ia, ib))
            scale = sum(
                np.abs(C[i, ia]) * abs(C[k - i, ib, 0]) + abs(C[i, ia, 0]) * np.abs(C[k - i, ib])
                for i in range(k + 1)
            )
            assert np.all(np.abs(ours - ref) <= 1e-14 * scale)


def _initial_state(rng: np.random.Generator, K: int) -> tuple:
    """A seeded envelope problem's shooting problem and the initial state (20, K) of its
    linearised guess (random derivative columns for K = 9)."""
    P = setup_problem(sample_envelope(rng))
    u = initial_guess(P)
    X0 = np.zeros((20, K))
    X0[0:3, 0], X0[3:6, 0], X0[6:9, 0], X0[9:12, 0] = P.w0, P.dw0, u[:3], u[3:6]
    X0[12:15, 0] = u[6] * P.e1 + u[7] * P.e2
    X0[15, 0] = 1.0
    X0[6:15, 1:] = rng.standard_normal((9, K - 1))
    return P, X0


@bit_for_bit
def test_integration_is_the_former_loop_bit_for_bit() -> None:
    rng = np.random.default_rng(3)
    for _ in range(12):
        P, X0 = _initial_state(rng, 9)
        rec = P.rec
        for K, eps in ((9, 1e-8), (9, _EPS), (1, _EPS)):
            args = (X0[:, :K].copy(), float(P.T), eps, _ORDER, _MAX_STEPS, rec.quad,
                    rec.quad_coef, rec.lin, rec.lin_coef, _DUAL_ORDER)  # fmt: skip
            ours, ref = integrate_rotation(*args), former_integrate(*args)
            assert ours[0] == ref[0] > 0
            for a, b in zip(ours[1:], ref[1:], strict=True):
                np.testing.assert_array_equal(a, b)


@bit_for_bit
def test_a_long_integration_grows_its_step_records() -> None:
    """More steps than the first allocation (16) hold (a seeded envelope problem from its
    linearised guess: 69 steps, three growths): the records are kept across the growth."""
    P, X0 = _initial_state(np.random.default_rng(11), 1)
    rec = P.rec
    args = (X0, float(P.T), _EPS, _ORDER, _MAX_STEPS, rec.quad, rec.quad_coef, rec.lin,
            rec.lin_coef, -1)  # fmt: skip
    ours, ref = integrate_rotation(*args), former_integrate(*args)
    assert ours[0] == ref[0] > 64
    for a, b in zip(ours[1:], ref[1:], strict=True):
        np.testing.assert_array_equal(a, b)
