r"""The rotation matrix of a quaternion inside compiled code (numba, ``cache=True``).

One formula shared by the warm start's shift (:mod:`.rotation`) and the residual checks
(:mod:`.checks`): a Lie utility, not part of the solver that the checks verify. Quaternions
are ``(w, x, y, z)`` (scalar first), as in the planner's rotational state.

Compilation and caching: see :mod:`tosscatch.planning.catch._kernels`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from tosscatch._validate import Array

__all__ = ["frame_times_quaternion"]


@njit(cache=True)
def frame_times_quaternion(R0: Array, X: Array) -> Array:
    """``R0 Q(q)`` (3, 3) with R0 (9,) row-major and q = X[15:19] of any norm > 0 (the unit
    quaternion's formula scaled by ``1 / |q|^2``, as ``lie.fast.quat_to_rotation``)."""
    w, x, y, z = X[15], X[16], X[17], X[18]
    s = 1.0 / (w * w + x * x + y * y + z * z)
    Q = np.empty((3, 3))
    Q[0, 0] = 1.0 - 2.0 * s * (y * y + z * z)
    Q[0, 1] = 2.0 * s * (x * y - w * z)
    Q[0, 2] = 2.0 * s * (x * z + w * y)
    Q[1, 0] = 2.0 * s * (x * y + w * z)
    Q[1, 1] = 1.0 - 2.0 * s * (x * x + z * z)
    Q[1, 2] = 2.0 * s * (y * z - w * x)
    Q[2, 0] = 2.0 * s * (x * z - w * y)
    Q[2, 1] = 2.0 * s * (y * z + w * x)
    Q[2, 2] = 1.0 - 2.0 * s * (x * x + y * y)
    R = np.zeros((3, 3))
    for i in range(3):
        for j in range(3):
            for m in range(3):
                R[i, j] += R0[3 * i + m] * Q[m, j]
    return R
