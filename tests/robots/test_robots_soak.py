"""Long randomised runs of the kinematics and dynamics contracts (``pytest -m soak``).

Run with ``.venv/bin/python -m pytest tests/robots -m soak -q``: 200 random serial arms (3 to
8 joints, revolute and prismatic) against the independent PoE references.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from robots_support import log_se3, poe_fk, random_screw_robot

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from benchmarks.bench_dynamics import poe_arm_from_robot, poe_dynamics_terms

SEED = 123456


@pytest.mark.soak
def test_random_arms_against_independent_references() -> None:
    rng = np.random.default_rng(SEED)
    h = 1e-6
    for _ in range(200):
        n = int(rng.integers(3, 9))
        types = ["prismatic" if rng.random() < 0.2 else "revolute" for _ in range(n)]
        robot = random_screw_robot(rng, n, joint_types=types)
        arm = poe_arm_from_robot(robot)
        q, qdot = rng.uniform(-np.pi, np.pi, n), rng.normal(size=n)
        np.testing.assert_allclose(
            robot.fk(q), poe_fk(robot.screws, robot.home_pose, q), atol=1e-12
        )
        g_inv = np.linalg.inv(robot.fk(q))
        fd = np.column_stack(
            [
                (log_se3(g_inv @ robot.fk(q + h * e)) - log_se3(g_inv @ robot.fk(q - h * e)))
                / (2 * h)
                for e in np.eye(n)
            ]
        )
        np.testing.assert_allclose(robot.body_jacobian(q), fd, atol=1e-8)
        terms = robot.dynamics_terms(q, qdot)
        base = poe_dynamics_terms(arm, q, qdot)
        for ours, ref in zip(
            (terms.g_st, terms.J_body, terms.Jdot_body, terms.M, terms.C, terms.N),
            base,
            strict=True,
        ):
            np.testing.assert_allclose(ours, ref, atol=1e-10)
        tau = robot.inverse_dynamics(q, qdot, qdot)
        np.testing.assert_allclose(robot.forward_dynamics(q, qdot, tau), qdot, atol=1e-7)
