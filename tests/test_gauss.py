"""The shared Gaussian elimination (tosscatch._gauss) against ``numpy.linalg.solve``: the
factor/solve pair on several right sides, ``solve_in_place`` on the same operations, a zero
pivot reported."""

from __future__ import annotations

import numpy as np
import pytest

from tosscatch._gauss import lu_factor_in_place, lu_solve_in_place, solve_in_place


@pytest.mark.parametrize(("seed", "m"), [(0, 1), (1, 6), (2, 19), (3, 40)])
def test_the_factors_solve_every_right_side_as_numpy(seed: int, m: int) -> None:
    rng = np.random.default_rng(seed)
    K0 = rng.normal(size=(m, m))
    K0[:, 0] *= 1e-3  # a small first column: the pivoting must swap rows
    B = rng.normal(size=(m, 3))
    ref = np.linalg.solve(K0, B)
    K, piv = K0.copy(), np.empty(m, dtype=np.int64)
    assert lu_factor_in_place(K, piv)
    scale = np.abs(ref).max()
    for j in range(3):  # one right side at a time, from one factorisation
        x = B[:, j : j + 1].copy()
        lu_solve_in_place(K, piv, x)
        np.testing.assert_allclose(x[:, 0], ref[:, j], rtol=1e-10, atol=1e-11 * scale)
    X = B.copy()
    assert solve_in_place(K0.copy(), X)
    np.testing.assert_allclose(X, ref, rtol=1e-10, atol=1e-11 * scale)


def test_a_zero_pivot_is_reported() -> None:
    K = np.array([[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 1.0, 1.0]])  # rank 2
    assert not lu_factor_in_place(K.copy(), np.empty(3, dtype=np.int64))
    X = np.ones((3, 1))
    assert not solve_in_place(K.copy(), X)
    np.testing.assert_array_equal(X, np.ones((3, 1)))  # untouched
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.solve(K, np.ones(3))
