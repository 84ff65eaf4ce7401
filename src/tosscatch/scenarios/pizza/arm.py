"""The pizza pipeline's arm: the ``robot`` key of the configuration made a :class:`Robot`.

``robot = "rodyman"`` (default), a name of :data:`~tosscatch.robots.CATALOGUE` (``panda``,
``ur5``, ``talos_left_arm``) or the path of a ``.urdf`` file, with a ``[robot]`` table for
what a bare URDF cannot say (:class:`~tosscatch.scenarios.pizza.config.RobotParams`)::

    [robot]
    name = "my_arm.urdf"
    ee_frame = "flange"                 # the URDF frame that carries the hand
    base_xyz = [0.0, 0.0, 1.0]          # [m] the base's mounting pose in the world
    base_rpy = [0.0, 0.0, 0.0]          # [rad] URDF roll-pitch-yaw (fixed x, y, z)
    tool_xyz = [0.0, 0.0, 0.05]         # [m] the palm's centre in ee_frame
    tool_rpy = [0.0, 0.0, 0.0]          # [rad] z along the palm's normal
    fingertips = [[0.05, 0.0, 0.02], ...]   # [m] in the tool frame
    home = [0.0, ...]                   # [rad] the toss start unless q0 is given
    [robot.velocity_limits]             # only for limits the URDF lacks (or replaces)
    joint_6 = 3.0                       # [rad/s]

Every arm is built by :func:`~tosscatch.robots.load_robot`, so every later phase sees the
same :class:`Robot` API whatever the arm (the number of joints is ``robot.n``). A problem
with the arm is a :class:`~tosscatch.errors.ConfigError` on the field ``robot`` (``error:
robot: ...`` on the command line), raised by the configuration's validation before any work.

The toss start ``q0``: the configuration's when given; otherwise :data:`RODYMAN_Q0` for
RoDyMan (the start of the scenario since the first release) and the arm's
:attr:`~tosscatch.robots.Robot.home_configuration` for every other arm (the catalogue places
its arms' home palm up at the same point, :data:`~tosscatch.robots.HOME_PALM_WORLD`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from tosscatch._validate import Array
from tosscatch.errors import ConfigError, RobotError
from tosscatch.robots import Robot, load_robot

if TYPE_CHECKING:
    from tosscatch.scenarios.pizza.config import RobotParams

__all__ = ["RODYMAN_Q0", "build_arm", "toss_start"]

#: RoDyMan's toss start: tool at [0.33, -0.25, 1.40] m, tool z up [rad] (config docstring).
RODYMAN_Q0: tuple[float, ...] = (
    0.176027418840,
    -0.109882848673,
    0.096992309378,
    1.880406638453,
    -0.120100845779,
    1.014395099008,
    -0.040743193004,
)

# What load_robot calls a field, as the [robot] table spells it (for the messages).
_KEY_OF_ARGUMENT = {
    "T_ee_tool": "tool_xyz / tool_rpy",
    "T_world_base": "base_xyz / base_rpy",
    "fingertips_tool": "fingertips",
}


def _pose(xyz: Any, rpy: Any) -> Array | None:
    """The (4, 4) pose of a translation [m] and URDF roll-pitch-yaw [rad] (None: neither)."""
    if xyz is None and rpy is None:
        return None
    T = np.eye(4)
    if rpy is not None:
        T[:3, :3] = pin.rpy.rpyToMatrix(*(float(a) for a in rpy))
    if xyz is not None:
        T[:3, 3] = [float(x) for x in xyz]
    return T


def _limits(table: Mapping[str, Any], key: str) -> Mapping[str, Any] | None:
    if not isinstance(table, Mapping):
        raise ConfigError(f"robot.{key}", f"must be a table of joint = value, got {table!r}")
    return dict(table) or None


def build_arm(params: RobotParams, gravity: float) -> Robot:
    """The arm of ``params`` (module docstring) with standard gravity ``gravity`` [m/s^2].

    Raises:
        ConfigError: ``robot``, with what is wrong (unknown name, missing or unparsable file,
            no ``ee_frame`` or an unknown one, a limit the URDF lacks and the config does not
            give, example-robot-data not installed, a malformed ``[robot]`` value).
    """
    if not isinstance(params.name, str) or not params.name:
        raise ConfigError("robot", f"must be a robot name or a .urdf path, got {params.name!r}")
    if params.name.lower().endswith(".urdf") and not Path(params.name).is_file():
        raise ConfigError("robot", f"URDF file '{params.name}' does not exist")
    try:
        return load_robot(
            params.name,
            ee_frame=params.ee_frame,
            T_ee_tool=_pose(params.tool_xyz, params.tool_rpy),
            T_world_base=_pose(params.base_xyz, params.base_rpy),
            home=params.home,
            fingertips_tool=params.fingertips,
            position_limits=_limits(params.position_limits, "position_limits"),
            velocity_limits=_limits(params.velocity_limits, "velocity_limits"),
            torque_limits=_limits(params.torque_limits, "torque_limits"),
            gravity=gravity,
        )
    except RobotError as err:
        raise ConfigError("robot", _message(err)) from err


def _message(err: RobotError) -> str:
    """A RobotError of load_robot in the configuration's words."""
    detail = err.detail
    if err.field == "robot":
        return detail
    head, _, joint = err.field.partition("[")
    key = _KEY_OF_ARGUMENT.get(head, head)
    if head.endswith("_limits") and "give it as" in detail:
        detail = detail.split("; give it as")[0] + f"; give it in the config's [robot.{head}]"
    return f"{key}{'[' + joint if joint else ''}: {detail}"


def toss_start(q0: tuple[float, ...] | None, robot: Robot, name: str) -> tuple[float, ...]:
    """The toss's start configuration [rad]: ``q0``, else the arm's default (module docstring).

    ``name`` is the configuration's ``robot`` (``"rodyman"`` starts at :data:`RODYMAN_Q0`).

    Raises:
        ConfigError: ``q0`` of the wrong length, not finite, or outside a position limit.
    """
    if q0 is None:
        q0 = RODYMAN_Q0 if name == "rodyman" else tuple(robot.home_configuration.tolist())
    q = np.asarray(q0, dtype=float)
    if q.shape != (robot.n,):
        raise ConfigError(
            "q0", f"must have {robot.n} entries (the joints of {robot.name}), got {q.size}"
        )
    lower, upper = robot.position_limits
    for i, (x, lo, hi) in enumerate(zip(q, lower, upper, strict=True)):
        if not math.isfinite(x) or not lo <= x <= hi:
            raise ConfigError(
                f"q0[{i}]",
                f"must be within joint '{robot.joint_names[i]}''s limits [{lo:g}, {hi:g}] rad, "
                f"got {x:g}",
            )
    return tuple(float(x) for x in q)
