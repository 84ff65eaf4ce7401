"""The unchecked Lie/linear-algebra layer for hot loops (no validation; callers own the inputs).

The checked public layer is :mod:`tosscatch.lie.so3` / :mod:`tosscatch.lie.se3`; every hot
loop in the library uses these instead of writing its own copy.

``numpy.linalg`` carries ~20-30 us of dispatch overhead per 3x3 call, more than the algebra;
these closed forms on Python floats are an order of magnitude cheaper. Functions marked
*compiled* are numba functions (``cache=True``) that compiled kernels call; from Python they
work as well (at a dispatch cost of about a microsecond).

Quaternions are ``(w, x, y, z)`` (scalar first), as in the planner's rotational state.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from tosscatch._validate import Array


def hat(w: Array) -> Array:
    """Skew matrix of ``w`` (3,): ``hat(w) @ x == cross(w, x)``."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def cross(a: Array, b: Array) -> Array:
    """``a x b`` for 3-vectors (``np.cross`` costs ~10 us of dispatch)."""
    a0, a1, a2 = float(a[0]), float(a[1]), float(a[2])
    b0, b1, b2 = float(b[0]), float(b[1]), float(b[2])
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


@njit(cache=True)
def cross_xyz(
    u0: float, u1: float, u2: float, v0: float, v1: float, v2: float
) -> tuple[float, float, float]:  # fmt: skip
    """``u x v`` on six scalars, as a tuple (compiled; array expressions cost compilation
    time inside kernels)."""
    return u1 * v2 - u2 * v1, u2 * v0 - u0 * v2, u0 * v1 - u1 * v0


def quat_to_rotation(q: Array) -> Array:
    """Rotation matrix (3, 3) of the quaternion ``q = (w, x, y, z)`` of any norm > 0.

    ``1 - 2 s (y^2 + z^2), ...`` with ``s = 1 / |q|^2``: the unit quaternion's formula without
    normalising first (one division instead of a square root and four products).
    """
    w, x, y, z = (float(c) for c in q[:4])
    s = 1.0 / (w * w + x * x + y * y + z * z)
    return np.array(
        [
            [1.0 - 2.0 * s * (y * y + z * z), 2.0 * s * (x * y - w * z), 2.0 * s * (x * z + w * y)],
            [2.0 * s * (x * y + w * z), 1.0 - 2.0 * s * (x * x + z * z), 2.0 * s * (y * z - w * x)],
            [2.0 * s * (x * z - w * y), 2.0 * s * (y * z + w * x), 1.0 - 2.0 * s * (x * x + y * y)],
        ]
    )


def quat_to_rotation_batch(q: Array) -> Array:
    """Rotation matrices (N, 3, 3) of quaternions ``q`` (4, N) (normalised first)."""
    q = q / np.sqrt(np.sum(q * q, axis=0))
    w, x, y, z = q[0], q[1], q[2], q[3]
    R = np.empty((q.shape[1], 3, 3))
    R[:, 0, 0] = 1 - 2 * (y * y + z * z)
    R[:, 0, 1] = 2 * (x * y - w * z)
    R[:, 0, 2] = 2 * (x * z + w * y)
    R[:, 1, 0] = 2 * (x * y + w * z)
    R[:, 1, 1] = 1 - 2 * (x * x + z * z)
    R[:, 1, 2] = 2 * (y * z - w * x)
    R[:, 2, 0] = 2 * (x * z - w * y)
    R[:, 2, 1] = 2 * (y * z + w * x)
    R[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return R


def quat_z_axis(q: Array) -> Array:
    """Third column (3, ...) of the rotation of quaternions ``q`` (4, ...) (any norm > 0)."""
    qw, qx, qy, qz = q[0], q[1], q[2], q[3]
    s = qw * qw + qx * qx + qy * qy + qz * qz
    return (
        np.stack(
            [
                2.0 * (qx * qz + qw * qy),
                2.0 * (qy * qz - qw * qx),
                qw * qw - qx * qx - qy * qy + qz * qz,
            ]
        )
        / s
    )


def inv3(M: Array) -> Array:
    """Inverse of a 3x3 matrix by the adjugate (caller guarantees it is well conditioned)."""
    (a, b, c), (d, e, f), (g, h, i) = M.tolist()
    A = e * i - f * h
    B = f * g - d * i
    C = d * h - e * g
    det = a * A + b * B + c * C
    s = 1.0 / det
    return np.array(
        [
            [A * s, (c * h - b * i) * s, (b * f - c * e) * s],
            [B * s, (a * i - c * g) * s, (c * d - a * f) * s],
            [C * s, (b * g - a * h) * s, (a * e - b * d) * s],
        ]
    )


def exp_so3_batch(w: Array) -> Array:
    """Rodrigues' formula for rotation vectors ``w`` (N, 3) -> (N, 3, 3).

    Small angles use the Taylor series of ``sin(x)/x`` and ``(1 - cos x)/x^2`` to stay
    accurate to machine precision below ``|w| = 1e-4``.
    """
    theta2 = np.einsum("ni,ni->n", w, w)
    theta = np.sqrt(theta2)
    small = theta < 1e-4
    safe = np.where(small, 1.0, theta)
    a = np.where(small, 1.0 - theta2 / 6.0, np.sin(safe) / safe)
    b = np.where(small, 0.5 - theta2 / 24.0, (1.0 - np.cos(safe)) / (safe * safe))
    n = w.shape[0]
    W = np.zeros((n, 3, 3))
    W[:, 0, 1] = -w[:, 2]
    W[:, 0, 2] = w[:, 1]
    W[:, 1, 0] = w[:, 2]
    W[:, 1, 2] = -w[:, 0]
    W[:, 2, 0] = -w[:, 1]
    W[:, 2, 1] = w[:, 0]
    WW = W @ W
    out = a[:, None, None] * W + b[:, None, None] * WW
    out[:, 0, 0] += 1.0
    out[:, 1, 1] += 1.0
    out[:, 2, 2] += 1.0
    return out


Vec3 = tuple[float, float, float]


def cross3(a: Vec3, b: Vec3) -> Vec3:
    """``a x b`` on plain float triples (the 1 kHz control field works on tuples)."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def matvec3(R: list[list[float]], x: Vec3) -> Vec3:
    """``R @ x`` for a 3x3 matrix given as row lists and a float triple."""
    r0, r1, r2 = R
    return (
        r0[0] * x[0] + r0[1] * x[1] + r0[2] * x[2],
        r1[0] * x[0] + r1[1] * x[1] + r1[2] * x[2],
        r2[0] * x[0] + r2[1] * x[1] + r2[2] * x[2],
    )


def adjoint(R: Array, p: Array) -> Array:
    """6x6 ``Ad_T = [[R, hat(p) R], [0, R]]`` of ``T = (R, p)``, twists ``[v; w]``."""
    A = np.zeros((6, 6))
    A[:3, :3] = R
    A[3:, 3:] = R
    A[:3, 3:] = hat(p) @ R
    return A


def adjoint_transform(T: Array) -> Array:
    """:func:`adjoint` of a 4x4 homogeneous transform."""
    return adjoint(T[:3, :3], T[:3, 3])


def inverse_se3(T: Array) -> Array:
    """Inverse transform ``[[R^T, -R^T p], [0, 1]]`` of a 4x4 ``T``."""
    R, p = T[:3, :3], T[:3, 3]
    Ti = np.eye(4)
    Ti[:3, :3] = R.T
    Ti[:3, 3] = -R.T @ p
    return Ti


def bracket(x: Array, y: Array) -> Array:
    """``[x, y] = ad(x) y = [w x u + v x z; w x z]`` for twists ``x = [v; w]``, ``y = [u; z]``."""
    v0, v1, v2, w0, w1, w2 = x.tolist()
    u0, u1, u2, z0, z1, z2 = y.tolist()
    return np.array(
        [
            w1 * u2 - w2 * u1 + v1 * z2 - v2 * z1,
            w2 * u0 - w0 * u2 + v2 * z0 - v0 * z2,
            w0 * u1 - w1 * u0 + v0 * z1 - v1 * z0,
            w1 * z2 - w2 * z1,
            w2 * z0 - w0 * z2,
            w0 * z1 - w1 * z0,
        ]
    )
