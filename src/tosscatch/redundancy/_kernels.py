r"""Compiled RK4 of the joints of S2/S3 along a planned task (numba, ``cache=True``).

The joint half of :func:`~tosscatch.redundancy.resolution.simulate_batch`: 60 RK4 steps of
``qdot = J_W(q) xdot [+ k (I - J_W J) grad w]`` (Schill eqs. (5)-(7)) per parameter set, the
task velocity ``xdot`` of every stage given (the planner, Schill eq. (14), does not depend on
the joints and is integrated by the caller). In NumPy each stage costs tens of microseconds of
call overhead on a few dozen numbers, which is what this kernel removes.

It is a plain loop over the maths of the vectorised NumPy functions
(``AugmentedPlanarArm.jacobian``, ``gradient_projection_rates_fast``,
``range_centring_objective``) with the same roundings: NumPy's small matrix products go to
OpenBLAS, which on the development machine (x86-64, AVX-512) accumulates them with fused
multiply-adds in the order :func:`_dot2`, :func:`_dot3` and ``_joint_rates`` state, and so does
this kernel. ``tests/redundancy/test_redundancy_kernels.py`` integrates with the NumPy
functions and checks this kernel against them to rounding, and bit for bit where NumPy's
products sum in that order. Bit for bit matters: the optimiser differentiates simulations by
finite differences with a step of 1e-6, which turns last-bit differences into another SLSQP
path (a kernel with plain sums moved the optimised ``c`` by up to 6e-7).

Compiled on the first call in a fresh environment (about 1 s of CPU time on the 2-core
development machine) and cached on disk beside this file, so later processes only load it.
``error_model="numpy"``: a singular ``J W^-1 J^T`` gives inf/NaN entries (reported by the
caller as ``finite = False``), not an exception mid-integration.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, cast

import numpy as np
import numpy.typing as npt
from numba import njit, types
from numba.extending import intrinsic

from tosscatch._validate import Array

__all__ = ["integrate_joints"]


@intrinsic
def _fma_intrinsic(typingctx: Any, a: Any, b: Any, c: Any) -> Any:
    """``a * b + c`` rounded once (LLVM's ``fma``), as the BLAS kernels compute it."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        return builder.fma(*args)

    return sig, codegen


_fma = cast("Callable[[float, float, float], float]", _fma_intrinsic)


@njit(cache=True)
def _dot2(a0: float, a1: float, b0: float, b1: float) -> float:
    """A 2-term row-by-column sum of a ``(k, 2) @ (2, m)`` product, ``m >= 2``, as BLAS."""
    return _fma(a1, b1, a0 * b0)


@njit(cache=True)
def _dot3(a0: float, a1: float, a2: float, b0: float, b1: float, b2: float) -> float:
    """A 3-term row-by-column sum of a ``(2, 3) @ (3, 2)`` product, as BLAS."""
    return _fma(a2, b2, _fma(a1, b1, a0 * b0))


@njit(cache=True, error_model="numpy")
def _joint_rates(
    q: Array, xd0: float, xd1: float, par: Array, geo: Array, use_grad: bool, dq: Array
) -> None:
    """``dq/dt`` of Schill eq. (5) (S2) or eq. (7) (S3, ``use_grad``) into ``dq`` (3,).

    ``par = [w11, w22, w33, k]`` of the element, ``geo = [l1, l2, psi, q3_max]``.
    """
    l1, l2, psi, q3_max = geo[0], geo[1], geo[2], geo[3]
    a1 = q[0]
    a12 = a1 + q[1]
    a3 = a12 + psi
    j01 = -l2 * math.sin(a12) - q[2] * math.sin(a3)
    j11 = l2 * math.cos(a12) + q[2] * math.cos(a3)
    j00 = -l1 * math.sin(a1) + j01
    j10 = l1 * math.cos(a1) + j11
    j02, j12 = math.cos(a3), math.sin(a3)
    # W^-1 J^T (3 x 2) and A = J W^-1 J^T (symmetric 2 x 2), Schill eq. (6).
    m00, m10, m20 = j00 / par[0], j01 / par[1], j02 / par[2]
    m01, m11, m21 = j10 / par[0], j11 / par[1], j12 / par[2]
    a = _dot3(j00, j01, j02, m00, m10, m20)
    b = _dot3(j00, j01, j02, m01, m11, m21)
    d = _dot3(j10, j11, j12, m01, m11, m21)
    inv_det = 1.0 / (a * d - b * b)
    i00, i01, i11 = d * inv_det, -b * inv_det, a * inv_det
    # J_W = W^-1 J^T A^-1 (3 x 2).
    w00, w01 = _dot2(m00, m01, i00, i01), _dot2(m00, m01, i01, i11)
    w10, w11 = _dot2(m10, m11, i00, i01), _dot2(m10, m11, i01, i11)
    w20, w21 = _dot2(m20, m21, i00, i01), _dot2(m20, m21, i01, i11)
    # J_W xdot: a (3, 2) @ (2, 1) product sums from the last term (BLAS's gemv order).
    dq[0] = _fma(w00, xd0, w01 * xd1)
    dq[1] = _fma(w10, xd0, w11 * xd1)
    dq[2] = _fma(w20, xd0, w21 * xd1)
    if use_grad:
        # + k (grad - J_W (J grad)) with grad = [0, 0, dw/dq3] (range centring): J grad is
        # J[:, 2] dw/dq3 exactly (the other products are zeros).
        g3 = -(q[2] - 0.5 * q3_max) / q3_max**2
        jg0, jg1 = j02 * g3, j12 * g3
        k = par[3]
        dq[0] = dq[0] + k * (0.0 - _fma(w00, jg0, w01 * jg1))
        dq[1] = dq[1] + k * (0.0 - _fma(w10, jg0, w11 * jg1))
        dq[2] = dq[2] + k * (g3 - _fma(w20, jg0, w21 * jg1))


@njit(cache=True, error_model="numpy")
def integrate_joints(
    q0: Array,
    xdot: Array,
    plan: npt.NDArray[np.int64],
    par: Array,
    geo: Array,
    dt: float,
    use_grad: bool,
) -> tuple[Array, Array]:
    """RK4 of the joints of each batch element along its planned task velocities.

    Args:
        q0: start configurations (B, 3) [rad, rad, m].
        xdot: task velocities (P, n + 1, 4, 2) [m/s] of P planned paths at the four RK4
            stages of each step (the last row: stage 0 at ``t_n`` only).
        plan: index (B,) of each element's planned path in ``xdot``.
        par: per element ``[w11, w22, w33, k]`` (B, 4) [-, -, -, m^2/s].
        geo: ``[l1, l2, psi, q3_max]`` [m, m, rad, m].
        dt: step [s].
        use_grad: S3 (gradient projection) instead of S2.

    Returns:
        ``q`` and ``qdot`` at the samples, each (B, n + 1, 3); ``qdot`` at a sample is the
        first stage of the step that starts there.
    """
    B, n = q0.shape[0], xdot.shape[1] - 1
    q = np.empty((B, n + 1, 3))
    qdot = np.empty((B, n + 1, 3))
    k = np.empty((4, 3))
    y = np.empty(3)
    half = 0.5 * dt
    sixth = dt / 6.0
    for e in range(B):
        x = xdot[plan[e]]
        p = par[e]
        for j in range(3):
            q[e, 0, j] = q0[e, j]
        for i in range(n):
            _joint_rates(q[e, i], x[i, 0, 0], x[i, 0, 1], p, geo, use_grad, k[0])
            for s in range(1, 4):
                h = dt if s == 3 else half
                for j in range(3):
                    y[j] = q[e, i, j] + h * k[s - 1, j]
                _joint_rates(y, x[i, s, 0], x[i, s, 1], p, geo, use_grad, k[s])
            for j in range(3):
                qdot[e, i, j] = k[0, j]
                q[e, i + 1, j] = q[e, i, j] + sixth * (
                    k[0, j] + 2 * k[1, j] + 2 * k[2, j] + k[3, j]
                )
        _joint_rates(q[e, n], x[n, 0, 0], x[n, 0, 1], p, geo, use_grad, k[0])
        for j in range(3):
            qdot[e, n, j] = k[0, j]
    return q, qdot
