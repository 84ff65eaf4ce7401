"""A friction scan resumed from a prefix's result is the scan from the start, solve for solve."""

from __future__ import annotations

import numpy as np
import pytest
from grasp_support import RADIUS, THICKNESS, grasp_offset

from tosscatch.errors import GraspError
from tosscatch.grasp import contact_frames_under_disc, make_grasp, min_friction_along

GAMMA = 0.005  # [m]


def _wrenches(count: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    W = rng.normal(size=(count, 6)) * [1.0, 1.0, 0.0, 0.05, 0.05, 0.0]
    W[:, 2] = rng.uniform(2.0, 40.0, count)
    W[:, 5] = rng.uniform(-1.0, 1.0, count) * 0.3 * W[:, 2] * RADIUS
    return W


@pytest.mark.parametrize(("prefix", "seed"), [(1, 0), (3, 1), (6, 2)])
def test_resumed_scan_equals_the_scan_from_the_start(prefix: int, seed: int) -> None:
    grasp = make_grasp(contact_frames_under_disc(RADIUS, THICKNESS), grasp_offset())
    W = _wrenches(8, seed)
    full = min_friction_along(grasp, W, GAMMA, 0.1)
    head = min_friction_along(grasp, W[:prefix], GAMMA, 0.1)
    assert head.samples == prefix
    resumed = min_friction_along(grasp, W, GAMMA, 0.1, resume=head)
    assert (resumed.mu, resumed.index, resumed.solves, resumed.samples) == (
        full.mu, full.index, full.solves, len(W)
    )  # fmt: skip
    np.testing.assert_array_equal(resumed.lam, full.lam)


def test_resume_must_be_an_ok_scan_of_a_prefix() -> None:
    grasp = make_grasp(contact_frames_under_disc(RADIUS, THICKNESS), grasp_offset())
    W = _wrenches(3, 4)
    longer = min_friction_along(grasp, _wrenches(5, 4), GAMMA)
    with pytest.raises(GraspError, match="resume"):
        min_friction_along(grasp, W, GAMMA, resume=longer)
    pulling = W.copy()
    pulling[0, 2] = -5.0  # a finger would have to pull: infeasible
    bad = min_friction_along(grasp, pulling[:1], GAMMA)
    assert bad.status == "infeasible"
    with pytest.raises(GraspError, match="resume"):
        min_friction_along(grasp, pulling, GAMMA, resume=bad)
