"""A toss problem built from primitives (no scenario layer): RoDyMan, a 0.4 kg dough, 3 fingers."""

from __future__ import annotations

import numpy as np

from tosscatch.bodies import Dough
from tosscatch.bodies.projectile import desired_release_twist
from tosscatch.grasp import contact_frames_under_disc, make_grasp
from tosscatch.planning.toss import TossProblem
from tosscatch.robots import rodyman_right_arm
from tosscatch.robots.rodyman import rodyman_home_configuration

RADIUS, THICKNESS, L_H = 0.15, 0.01, 0.025  # [m]
MU, GAMMA = 0.8, 0.005  # [-], [m]
PERTURBATION = np.array([0.1, -0.1, 0.0, 0.75, -0.5, 0.0])  # the paper's, body [m/s, rad/s]


def make_problem(h_d: float, n_d: float, **options: object) -> TossProblem:
    """The toss to ``(h_d, n_d)`` with the paper's perturbation."""
    dough = Dough(mass=0.4, radius=RADIUS, thickness=THICKNESS)
    g_oc = contact_frames_under_disc(
        RADIUS, THICKNESS, count=3, radius_fraction=0.6, phase=np.pi / 2
    )
    g_to = np.eye(4)
    g_to[2, 3] = L_H
    grasp = make_grasp(g_oc, g_to, dough_radius=RADIUS)
    V = desired_release_twist(h_d, n_d) + PERTURBATION
    settings: dict = {"mu": MU, "torsional_friction": GAMMA, **options}
    return TossProblem(
        rodyman_right_arm(), dough, grasp, rodyman_home_configuration(), V, **settings
    )
