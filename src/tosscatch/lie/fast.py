"""The unchecked Lie/linear-algebra layer for hot loops (no validation; callers own the inputs).

The checked public layer is :mod:`tosscatch.lie.so3` / :mod:`tosscatch.lie.se3`; every hot
loop in the library uses these instead of writing its own copy.

``numpy.linalg`` carries ~20-30 us of dispatch overhead per 3x3 call, more than the algebra;
these closed forms on Python floats are an order of magnitude cheaper.
"""

from __future__ import annotations

import numpy as np

from tosscatch._validate import Array


def hat(w: Array) -> Array:
    """Skew matrix of ``w`` (3,): ``hat(w) @ x == cross(w, x)``."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def cross(a: Array, b: Array) -> Array:
    """``a x b`` for 3-vectors (``np.cross`` costs ~10 us of dispatch)."""
    a0, a1, a2 = float(a[0]), float(a[1]), float(a[2])
    b0, b1, b2 = float(b[0]), float(b[1]), float(b[2])
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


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
