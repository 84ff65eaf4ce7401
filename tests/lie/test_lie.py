"""Lie algebra contracts: independent formulas, group identities, hard angles."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from manifold_support import random_rotation
from tosscatch import lie
from tosscatch.errors import InputError, LieError

RNG_SEED = 20261214


def _random_rotations(rng: np.random.Generator, n: int) -> list[np.ndarray]:
    return [random_rotation(rng) for _ in range(n)]


def _hard_rotation_vectors(rng: np.random.Generator) -> list[np.ndarray]:
    """Near the identity and near pi on purpose, plus generic ones."""
    vecs = []
    for angle in (0.0, 1e-12, 1e-8, 1e-5, 1e-3, 0.5, 2.0, np.pi - 1e-3, np.pi - 1e-6, np.pi):
        axis = rng.normal(size=3)
        vecs.append(angle * axis / np.linalg.norm(axis))
    vecs += [rng.normal(size=3) * rng.uniform(0, 1) for _ in range(50)]
    return vecs


def test_hat_is_cross_product_and_vee_inverts_it() -> None:
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(20):
        w, x = rng.normal(size=3), rng.normal(size=3)
        assert np.allclose(lie.hat(w) @ x, np.cross(w, x), atol=1e-15)
        assert np.array_equal(lie.vee(lie.hat(w)), w)
        xi = rng.normal(size=6)
        assert np.array_equal(lie.vee6(lie.hat6(xi)), xi)


def test_exp_so3_matches_rodrigues_written_independently() -> None:
    rng = np.random.default_rng(RNG_SEED)
    for w in _hard_rotation_vectors(rng):
        theta = np.linalg.norm(w)
        K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
        if theta < 1e-6:
            expected = np.eye(3) + K + K @ K / 2  # Taylor; the error is O(theta^3)
        else:
            expected = (
                np.eye(3) + np.sin(theta) / theta * K + (1 - np.cos(theta)) / theta**2 * K @ K
            )
        assert np.allclose(lie.exp_so3(w), expected, atol=1e-12)


def test_log_so3_inverts_exp_including_near_pi() -> None:
    rng = np.random.default_rng(RNG_SEED)
    for w in _hard_rotation_vectors(rng):
        R = lie.exp_so3(w)
        w_back = lie.log_so3(R)
        assert np.linalg.norm(w_back) <= np.pi + 1e-12
        assert np.allclose(lie.exp_so3(w_back), R, atol=1e-9)
        if np.linalg.norm(w) < np.pi - 1e-3:
            assert np.allclose(w_back, w, atol=1e-9)
    for R in _random_rotations(rng, 100):
        assert np.allclose(lie.exp_so3(lie.log_so3(R)), R, atol=1e-12)


def test_exp_se3_matches_matrix_exponential_and_log_inverts_it() -> None:
    rng = np.random.default_rng(RNG_SEED)
    for w in _hard_rotation_vectors(rng):
        xi = np.concatenate([rng.normal(size=3), w])
        T = lie.exp_se3(xi)
        assert np.allclose(T, scipy.linalg.expm(lie.hat6(xi)), atol=1e-10)
        assert np.allclose(lie.exp_se3(lie.log_se3(T)), T, atol=1e-9)


def test_adjoint_conjugates_twists_and_inverts() -> None:
    rng = np.random.default_rng(RNG_SEED)
    for R in _random_rotations(rng, 30):
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, rng.normal(size=3)
        xi = rng.normal(size=6)
        conj = lie.vee6(T @ lie.hat6(xi) @ np.linalg.inv(T))
        assert np.allclose(lie.adjoint(T) @ xi, conj, atol=1e-12)
        assert np.allclose(lie.adjoint_inv(T) @ lie.adjoint(T), np.eye(6), atol=1e-12)
        assert np.allclose(lie.adjoint_inv(T), lie.adjoint(lie.inverse_se3(T)), atol=1e-12)
        assert np.allclose(lie.inverse_se3(T) @ T, np.eye(4), atol=1e-12)


def test_bracket_identities() -> None:
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(30):
        x, y, z = (rng.normal(size=6) for _ in range(3))
        # the bracket is the matrix commutator
        comm = lie.hat6(x) @ lie.hat6(y) - lie.hat6(y) @ lie.hat6(x)
        assert np.allclose(lie.bracket(x, y), lie.vee6(comm), atol=1e-12)
        assert np.allclose(lie.bracket(x, y), -lie.bracket(y, x), atol=1e-12)
        jacobi = (
            lie.bracket(x, lie.bracket(y, z))
            + lie.bracket(y, lie.bracket(z, x))
            + lie.bracket(z, lie.bracket(x, y))
        )
        assert np.allclose(jacobi, 0.0, atol=1e-12)
        # Ad is a Lie algebra automorphism: Ad_T [x, y] = [Ad_T x, Ad_T y]
        T = lie.exp_se3(rng.normal(size=6))
        A = lie.adjoint(T)
        assert np.allclose(A @ lie.bracket(x, y), lie.bracket(A @ x, A @ y), atol=1e-10)
        # d/ds Ad_{exp(s x)} y at s = 0 is ad_x y
        h = 1e-6
        fd = (lie.adjoint(lie.exp_se3(h * x)) - lie.adjoint(lie.exp_se3(-h * x))) @ y / (2 * h)
        assert np.allclose(fd, lie.ad(x) @ y, atol=1e-8)


def test_so3_jacobians_against_finite_differences() -> None:
    rng = np.random.default_rng(RNG_SEED)
    h = 1e-6
    for w in _hard_rotation_vectors(rng):
        if np.linalg.norm(w) > np.pi - 1e-2:
            continue  # the Jacobians are singular-ish at pi; exercised elsewhere
        R = lie.exp_so3(w)
        Jr = lie.right_jacobian_so3(w)
        Jl = lie.left_jacobian_so3(w)
        for k in range(3):
            e = np.zeros(3)
            e[k] = h
            plus, minus = lie.exp_so3(w + e), lie.exp_so3(w - e)
            fd_r = (lie.log_so3(R.T @ plus) - lie.log_so3(R.T @ minus)) / (2 * h)
            fd_l = (lie.log_so3(plus @ R.T) - lie.log_so3(minus @ R.T)) / (2 * h)
            assert np.allclose(fd_r, Jr[:, k], atol=1e-7)
            assert np.allclose(fd_l, Jl[:, k], atol=1e-7)
        assert np.allclose(lie.right_jacobian_inv_so3(w) @ Jr, np.eye(3), atol=1e-9)
        assert np.allclose(lie.left_jacobian_inv_so3(w) @ Jl, np.eye(3), atol=1e-9)


@pytest.mark.parametrize(
    ("call", "field"),
    [
        (lambda: lie.hat([1.0, 2.0]), "w"),
        (lambda: lie.exp_so3([np.nan, 0.0, 0.0]), "w"),
        (lambda: lie.log_so3(np.diag([1.0, 1.0, 2.0])), "R"),
        (lambda: lie.log_so3(np.diag([1.0, 1.0, -1.0])), "R"),
        (lambda: lie.exp_se3(np.zeros(5)), "xi"),
        (lambda: lie.adjoint(np.ones((4, 4))), "T[:3, :3]"),
        (lambda: lie.vee(np.ones((3, 3))), "W"),
        (lambda: lie.bracket(np.zeros(6), "abc"), "eta"),
    ],
)
def test_bad_input_names_the_field(call, field: str) -> None:
    with pytest.raises(LieError) as info:
        call()
    assert info.value.field == field
    assert isinstance(info.value, InputError)
    assert str(info.value).startswith(f"{field}: ")
