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


def test_batched_distribution_equals_the_svd_reference_per_sample() -> None:
    grasp = make_grasp(
        contact_frames_under_disc(RADIUS, THICKNESS, count=4, phase=0.3), grasp_offset(),
        dough_radius=RADIUS,
    )  # fmt: skip
    rng = np.random.default_rng(7)
    W = rng.normal(size=(40, 6))
    W[:, 2] += 5.0  # mostly pushing fingers, a few near zero normal force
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
