"""Weighted pseudo-inverse (Schill eqs. (5)-(6)) and gradient projection (eq. (7))."""

from __future__ import annotations

import numpy as np
import pytest

from tosscatch.errors import RedundancyError
from tosscatch.redundancy.pseudo_inverse import (
    gradient_projection_rates,
    null_space_projector,
    weighted_pseudo_inverse,
)

RNG = np.random.default_rng(11)


def _random_problem(n: int = 2, m: int = 3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    J = RNG.normal(size=(n, m))
    w = np.exp(RNG.uniform(-3, 3, size=m))
    xdot = RNG.normal(size=n)
    return J, w, xdot


@pytest.mark.parametrize("shape", [(2, 3), (3, 5)])
def test_tracks_the_task(shape: tuple[int, int]) -> None:
    for _ in range(50):
        J, w, xdot = _random_problem(*shape)
        qdot = gradient_projection_rates(J, w, xdot)
        assert np.max(np.abs(J @ qdot - xdot)) < 1e-9 * max(1.0, np.abs(xdot).max())


def test_minimises_the_weighted_norm_among_all_solutions() -> None:
    for _ in range(20):
        J, w, xdot = _random_problem()
        qdot = gradient_projection_rates(J, w, xdot)
        null = np.linalg.svd(J)[2][-1]  # basis of the 1-D null space
        # Brute force over the solution line J qdot' = xdot: qdot' = qdot + s * null.
        s = np.linspace(-10, 10, 20001)[:, None]
        costs = np.sum(w * (qdot + s * null) ** 2, axis=1)
        assert float(np.sum(w * qdot**2)) <= costs.min() + 1e-12


def test_invariant_to_weight_scale() -> None:
    J, w, _ = _random_problem()
    assert np.allclose(weighted_pseudo_inverse(J, w), weighted_pseudo_inverse(J, 37.0 * w))


def test_projection_term_lies_in_the_null_space() -> None:
    for _ in range(50):
        J, w, xdot = _random_problem()
        grad = RNG.normal(size=3)
        k = RNG.uniform(-5, 5)
        P = null_space_projector(J, w)
        assert np.max(np.abs(J @ P @ grad)) < 1e-12 * max(1.0, np.abs(grad).max())
        assert np.allclose(P @ P, P, atol=1e-10)  # a projector
        qdot = gradient_projection_rates(J, w, xdot, grad, k)
        assert np.max(np.abs(J @ qdot - xdot)) < 1e-9
        assert np.allclose(qdot - gradient_projection_rates(J, w, xdot), k * P @ grad)


def test_batched_equals_single() -> None:
    Js = RNG.normal(size=(6, 2, 3))
    ws = np.exp(RNG.normal(size=(6, 3)))
    JW = weighted_pseudo_inverse(Js, ws)
    for J, w, out in zip(Js, ws, JW, strict=True):
        assert np.allclose(out, weighted_pseudo_inverse(J, w))


def test_bad_input() -> None:
    J = np.array([[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]])  # rank 1
    with pytest.raises(RedundancyError, match="full row rank"):
        weighted_pseudo_inverse(J, np.ones(3))
    with pytest.raises(RedundancyError) as info:
        weighted_pseudo_inverse(np.eye(2, 3), [1.0, -1.0, 1.0])
    assert info.value.field == "w"
    with pytest.raises(RedundancyError):
        weighted_pseudo_inverse(np.eye(2, 3), [1.0, 1.0])
