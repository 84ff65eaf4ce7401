"""The robot and the nominal tasks of the paddle scenario (Schill Sec. IV-B and Table I)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from tosscatch.redundancy.augmented_kinematics import AugmentedPlanarArm
from tosscatch.redundancy.ballistic_path import BallisticPath
from tosscatch.redundancy.constraints import ArmDynamics, ConstraintLimits, ReflectedInertia
from tosscatch.redundancy.resolution import PaddleTask
from tosscatch.robots import TABLE_I, planar_2r

if TYPE_CHECKING:
    from tosscatch.scenarios.paddle.config import PaddleConfig, TaskConfig

__all__ = ["make_dynamics", "make_tasks", "nominal_path", "planar_arm"]


def planar_arm(t: TaskConfig) -> AugmentedPlanarArm:
    """Table I link lengths with the configured paddle direction and elbow branch."""
    return AugmentedPlanarArm(
        TABLE_I["l1"], TABLE_I["l2"], math.radians(t.virtual_joint_angle_deg), t.elbow
    )


def make_dynamics(config: PaddleConfig) -> ArmDynamics:
    """Table I rigid-body model, plus ``task.rotor_inertia`` when it is not zero."""
    robot = planar_2r()
    if any(config.task.rotor_inertia):
        return ReflectedInertia(robot, config.task.rotor_inertia)
    return robot


def nominal_path(t: TaskConfig) -> BallisticPath:
    """The part's path from ``x0`` [m] with speed ``v0`` [m/s] and heading ``heading_deg``."""
    return BallisticPath(t.x0, t.v0, math.radians(t.heading_deg), t.g)


def make_tasks(config: PaddleConfig, robot: ArmDynamics | None = None) -> dict[str, PaddleTask]:
    """The nominal tasks of cases ``"a"`` and ``"b"`` (one per ``task.q3_max``)."""
    t = config.task
    robot = make_dynamics(config) if robot is None else robot
    path = nominal_path(t)
    tasks = {}
    for label, q3 in zip("ab", t.q3_max, strict=True):
        limits = ConstraintLimits(
            (-math.inf, -math.inf, 0.0),
            (math.inf, math.inf, q3),
            (t.qdot_limits[0],) * 2,
            (t.qdot_limits[1],) * 2,
            (t.tau_limits[0],) * 2,
            (t.tau_limits[1],) * 2,
        )
        tasks[label] = PaddleTask(planar_arm(t), robot, limits, path, t.t_f, t.dt, 0.0)
    return tasks
