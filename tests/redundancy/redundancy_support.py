"""Shared helpers of the redundancy tests: an independent closed-form 2R model and tasks."""

from __future__ import annotations

import math

import numpy as np

from tosscatch.redundancy.augmented_kinematics import AugmentedPlanarArm
from tosscatch.redundancy.ballistic_path import BallisticPath
from tosscatch.redundancy.constraints import ConstraintLimits
from tosscatch.redundancy.resolution import PaddleTask
from tosscatch.robots import planar_2r

# Schill Table I, written out again so the closed form does not share code with the robot.
L1, A1, A2 = 0.32, 0.216, 0.154
M1, M2 = 2.3, 1.3
I1, I2 = 0.0333, 0.0215
G = 9.81


class ClosedForm2R:
    """Textbook dynamics of a vertical 2R arm (e.g. Spong, Hutchinson, Vidyasagar, ch. 7).

    ``q1`` from the horizontal, ``q2`` relative, gravity along ``-x2``; link inertias about
    the centres of mass.
    """

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        c2 = math.cos(q[1])
        m11 = I1 + I2 + M1 * A1**2 + M2 * (L1**2 + A2**2 + 2 * L1 * A2 * c2)
        m12 = I2 + M2 * (A2**2 + L1 * A2 * c2)
        m22 = I2 + M2 * A2**2
        return np.array([[m11, m12], [m12, m22]])

    def coriolis_matrix(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        h = -M2 * L1 * A2 * math.sin(q[1])
        return np.array([[h * qd[1], h * (qd[0] + qd[1])], [-h * qd[0], 0.0]])

    def gravity(self, q: np.ndarray) -> np.ndarray:
        c1, c12 = math.cos(q[0]), math.cos(q[0] + q[1])
        return np.array([(M1 * A1 + M2 * L1) * G * c1 + M2 * A2 * G * c12, M2 * A2 * G * c12])


def nominal_path() -> BallisticPath:
    """Schill Table I: x0 = [0.13, 0.56] m, v0 = 4.2 m/s, heading -39 deg."""
    return BallisticPath((0.13, 0.56), 4.2, math.radians(-39.0))


def make_task(q3_max: float, dynamics: object | None = None, **kw: object) -> PaddleTask:
    """The nominal task of Schill Sec. IV-B for one end-effector length."""
    limits = ConstraintLimits.symmetric(q3_max, [6.0, 6.0], [50.0, 50.0])
    dyn = planar_2r() if dynamics is None else dynamics
    return PaddleTask(AugmentedPlanarArm(0.32, 0.32), dyn, limits, nominal_path(), **kw)  # type: ignore[arg-type]
