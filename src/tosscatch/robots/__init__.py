"""Robots: a :class:`Robot` wrapping a Pinocchio model and data, and the papers' robots.

- :class:`Robot` — built from screws (product of exponentials, Satici eq. (4)) or from URDF;
  forward kinematics, body Jacobian and its derivative, ``M``, ``C``, ``N``, inverse and
  forward dynamics, :class:`DynamicsTerms` for control loops.
- :func:`rodyman_right_arm` — the 7-DoF S-R-S arm of Satici Sec. VII (assumed lengths and
  masses in :data:`RODYMAN_PARAMS`), :func:`rodyman_home_configuration` (palm up).
- :func:`planar_2r` — the vertically mounted 2R arm of Schill and Buss (Table I), optionally
  with the virtual nonprehensile prismatic joint; closed-form planar helpers.
- :func:`dynamic_manipulability` and its gradient (Satici Sec. VI).
- :func:`inverse_kinematics` — damped least squares on SE(3), within the joint limits.
- :func:`load_robot` — the catalogue (``rodyman``, ``panda``, ``ur5``, ``talos_left_arm``;
  the URDF arms need the ``robots`` extra) or any URDF path with a named end-effector frame,
  its limits read from the file (:mod:`tosscatch.robots.urdf`).
"""

from tosscatch.robots.catalogue import (
    CATALOGUE,
    HOME_PALM_WORLD,
    CatalogueArm,
    example_robot_data_dir,
    load_robot,
    robot_names,
)
from tosscatch.robots.hand import TOSSING_HAND_FINGERTIPS_TOOL, fingertips_on_circle
from tosscatch.robots.ik import IKResult, inverse_kinematics
from tosscatch.robots.limits import LimitUsage, limit_usage
from tosscatch.robots.manipulability import (
    dynamic_manipulability,
    dynamic_manipulability_gradient,
    dynamic_manipulability_unchecked,
    task_manipulability,
)
from tosscatch.robots.planar import (
    TABLE_I,
    planar_2r,
    planar_2r_jacobian,
    planar_2r_jacobian_dot,
    planar_2r_position,
)
from tosscatch.robots.robot import DynamicsTerms, LinkInertia, Robot
from tosscatch.robots.rodyman import (
    RODYMAN_LIMITS,
    RODYMAN_PARAMS,
    rodyman_home_configuration,
    rodyman_right_arm,
)

__all__ = [
    "CATALOGUE",
    "HOME_PALM_WORLD",
    "RODYMAN_LIMITS",
    "RODYMAN_PARAMS",
    "TABLE_I",
    "TOSSING_HAND_FINGERTIPS_TOOL",
    "CatalogueArm",
    "DynamicsTerms",
    "IKResult",
    "LimitUsage",
    "LinkInertia",
    "Robot",
    "dynamic_manipulability",
    "dynamic_manipulability_gradient",
    "dynamic_manipulability_unchecked",
    "example_robot_data_dir",
    "fingertips_on_circle",
    "inverse_kinematics",
    "limit_usage",
    "load_robot",
    "planar_2r",
    "planar_2r_jacobian",
    "planar_2r_jacobian_dot",
    "planar_2r_position",
    "robot_names",
    "rodyman_home_configuration",
    "rodyman_right_arm",
    "task_manipulability",
]
