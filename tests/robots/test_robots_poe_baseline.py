"""Two independent implementations agree: Pinocchio terms and the NumPy PoE baseline.

The baseline in ``benchmarks/bench_dynamics.py`` computes FK by Rodrigues' formula, Jacobians
by adjoints, ``M`` by link Jacobians and ``C`` by Christoffel symbols (Murray-Li-Sastry), with
no Pinocchio call beyond reading the mass properties at q = 0.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from robots_support import random_screw_robot

from tosscatch.robots import Robot, rodyman_right_arm

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from benchmarks.bench_dynamics import poe_arm_from_robot, poe_dynamics_terms

ROBOTS = [
    ("rodyman", rodyman_right_arm()),
    ("random6", random_screw_robot(np.random.default_rng(3), 6)),
]


@pytest.mark.parametrize(("name", "robot"), ROBOTS, ids=[n for n, _ in ROBOTS])
def test_pinocchio_terms_equal_the_poe_baseline(name: str, robot: Robot) -> None:
    arm = poe_arm_from_robot(robot)
    rng = np.random.default_rng(17)
    for _ in range(5):
        q, qdot = rng.uniform(-np.pi, np.pi, robot.n), rng.normal(size=robot.n)
        ours = robot.dynamics_terms(q, qdot)
        g_st, J, Jdot, M, C, N = poe_dynamics_terms(arm, q, qdot)
        np.testing.assert_allclose(ours.g_st, g_st, atol=1e-12)
        np.testing.assert_allclose(ours.J_body, J, atol=1e-12)
        np.testing.assert_allclose(ours.Jdot_body, Jdot, atol=1e-12)
        np.testing.assert_allclose(ours.M, M, atol=1e-12)
        np.testing.assert_allclose(ours.C, C, atol=1e-12)  # Pinocchio's C is Christoffel's
        np.testing.assert_allclose(ours.N, N, atol=1e-11)
