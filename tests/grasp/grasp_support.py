"""Shared builders for the grasp tests: the RoDyMan arm holding a dough with three fingers."""

from __future__ import annotations

import numpy as np

from manifold_support import exp_twist
from tosscatch.bodies.dough import Dough
from tosscatch.bodies.shape import SpinStretchShape
from tosscatch.grasp import GraspedSystem, contact_frames_under_disc, make_grasp
from tosscatch.robots import rodyman_home_configuration, rodyman_right_arm

RADIUS = 0.15  # [m]
THICKNESS = 0.01  # [m]
L_H = 0.025  # [m]


def grasp_offset() -> np.ndarray:
    g_to = np.eye(4)
    g_to[2, 3] = L_H
    return g_to


def make_system(gravity: float = 9.81, variable_shape: bool = False) -> GraspedSystem:
    robot = rodyman_right_arm(gravity=gravity)
    if variable_shape:
        dough = Dough(mass=0.4, shape=SpinStretchShape(r0=RADIUS, h0=THICKNESS, tau=0.05, t0=-1.0))
    else:
        dough = Dough(mass=0.4, radius=RADIUS, thickness=THICKNESS)
    grasp = make_grasp(
        contact_frames_under_disc(RADIUS, THICKNESS, phase=np.pi / 2),
        grasp_offset(),
        dough_radius=RADIUS,
    )
    return GraspedSystem(robot, dough, grasp, gravity)


def random_arm_state(rng: np.random.Generator, speed: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    q = rodyman_home_configuration() + rng.uniform(-0.4, 0.4, size=7)
    return q, speed * rng.normal(size=7)


def random_pose(rng: np.random.Generator) -> np.ndarray:
    """A random transform: the exponential of a Gaussian twist."""
    return exp_twist(rng.normal(size=6))
