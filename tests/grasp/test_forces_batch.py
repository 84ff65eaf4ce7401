"""The batched finger-force distribution against an independent SVD formulation.

Each IRLS round of :mod:`tosscatch.grasp.forces` is the weighted least-norm solution of
``D^T Lambda = F_o``; here it is recomputed one sample at a time as the minimum-norm
solution of the scaled system ``(D^T W^-1/2) mu = F_o``, ``Lambda = W^-1/2 mu``
(``numpy.linalg.lstsq``, an SVD), with the same weights.
"""

from __future__ import annotations

import numpy as np
from grasp_support import RADIUS, THICKNESS, grasp_offset

from tosscatch.grasp import (
    contact_frames_under_disc,
    distribute_wrench,
    distribute_wrench_along,
    distribute_wrenches,
    make_grasp,
)
from tosscatch.grasp.forces import finger_forces_along

MU, GAMMA = 0.8, 0.005


def _reference(Dt: np.ndarray, F: np.ndarray, k: int) -> np.ndarray:
    mean = max(abs(F[2]) / k, 1e-9)
    normals = np.full(k, mean)
    lam = np.zeros(4 * k)
    for _ in range(3):  # the module's rounds, from the uniform guess
        s = np.maximum(np.abs(normals), 1e-3 * mean)
        root = np.repeat(s, 4) * np.tile([MU, MU, 1.0, GAMMA], k)  # W^-1/2
        mu_vec = np.linalg.lstsq(Dt * root, F, rcond=None)[0]
        lam = root * mu_vec
        normals = lam[2::4]
    return lam.reshape(k, 4)


def _case(count: int, phase: float, seed: int, samples: int, push: float) -> tuple:
    """A grasp of ``count`` fingers and random wrenches pushing by ``push`` [N] on average."""
    grasp = make_grasp(
        contact_frames_under_disc(RADIUS, THICKNESS, count=count, phase=phase), grasp_offset(),
        dough_radius=RADIUS,
    )  # fmt: skip
    W = np.random.default_rng(seed).normal(size=(samples, 6))
    W[:, 2] += push
    return grasp, W


def test_batched_distribution_equals_the_svd_reference_per_sample() -> None:
    grasp, W = _case(4, 0.3, 7, 40, 5.0)  # mostly pushing fingers, a few near zero normal force
    lam, residual = distribute_wrenches(grasp, W, MU, GAMMA)
    along = distribute_wrench_along(grasp, W, MU, GAMMA)
    for i, F in enumerate(W):
        ref = _reference(grasp.D.T, F, grasp.k)
        np.testing.assert_allclose(lam[i], ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())
        np.testing.assert_allclose(grasp.D.T @ lam[i].ravel(), F, atol=1e-10)
        assert residual[i] < 1e-10
        single = distribute_wrench(grasp, F, MU, GAMMA)
        np.testing.assert_allclose(along[i].lam, single.lam, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(along[i].tangential_ratio, single.tangential_ratio, rtol=1e-12)
    assert distribute_wrench_along(grasp, np.zeros((0, 6)), MU, GAMMA) == []


def test_forces_along_as_arrays_equal_the_list_of_samples() -> None:
    grasp, W = _case(3, 0.1, 11, 60, 2.0)  # some pulling fingers: infinite ratios there
    arrays = finger_forces_along(grasp, W, MU, GAMMA)
    listed = distribute_wrench_along(grasp, W, MU, GAMMA)
    assert len(arrays) == len(listed) == len(W)
    assert np.any(arrays.normal <= 0.0) and np.any(np.isinf(arrays.tangential_ratio))
    for i, ref in enumerate(listed):
        got = arrays.at(i)
        for name in ("lam", "normal", "tangential_ratio", "torsion_ratio"):
            np.testing.assert_array_equal(getattr(got, name), getattr(ref, name))
        assert got.wrench_residual == ref.wrench_residual
        assert got.friction_ok(MU, GAMMA) == ref.friction_ok(MU, GAMMA)
    empty = finger_forces_along(grasp, np.zeros((0, 6)), MU, GAMMA)
    assert len(empty) == 0 and empty.normal.shape == (0, grasp.k)
