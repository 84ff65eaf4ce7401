"""The shared dense solvers (tosscatch._gauss) against NumPy: the LU factor/solve pair on
several right sides and ``solve_in_place`` against ``numpy.linalg.solve``, a zero pivot
reported; Cholesky against ``numpy.linalg.cholesky`` and ``solve``, an indefinite matrix
reported."""

from __future__ import annotations

import numpy as np
import pytest

from tosscatch._gauss import (
    cholesky_in_place,
    cholesky_solve_in_place,
    lu_factor_in_place,
    lu_solve_in_place,
    solve_in_place,
)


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


@pytest.mark.parametrize(("seed", "m"), [(0, 1), (1, 7), (2, 30)])
def test_cholesky_solves_as_numpy(seed: int, m: int) -> None:
    rng = np.random.default_rng(seed)
    B = rng.normal(size=(m, m))
    H = B @ B.T + 1e-2 * np.eye(m)
    b = rng.normal(size=m)
    L = H.copy()
    assert cholesky_in_place(L)
    np.testing.assert_allclose(np.tril(L), np.linalg.cholesky(H), rtol=1e-12, atol=1e-12)
    x = b.copy()
    cholesky_solve_in_place(L, x)
    ref = np.linalg.solve(H, b)
    np.testing.assert_allclose(x, ref, rtol=1e-9, atol=1e-11 * np.abs(ref).max())


def test_cholesky_reports_a_matrix_that_is_not_positive_definite() -> None:
    H = np.array([[1.0, 2.0], [2.0, 1.0]])  # eigenvalues 3 and -1
    assert not cholesky_in_place(H.copy())
    L = np.array([[np.nan]])
    assert cholesky_in_place(L) and np.isnan(L[0, 0])  # left to the caller's finiteness check
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.cholesky(H)
