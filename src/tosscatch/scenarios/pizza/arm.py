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

The hand's grasp: ``[robot] fingertips``, when given, are the grasp's contact points
(:func:`grasp_on_fingertips`): finger ``i`` touches the dough's lower face under fingertip
``(x_i, y_i, z)`` and the dough's centre is ``l_h = z + thickness / 2`` above the palm, so
``validate`` sets ``l_h`` from them (:func:`hand_l_h`). They replace the ``[fingers]``
layout (``count``, ``radius_fraction``, ``phase_deg``): giving one of those as well, or an
``l_h`` other than its default that disagrees, is refused (:func:`check_fingertips`);
``[fingers]``' ``mu``, ``torsional_friction`` and ``min_normal_force`` still apply. Without
them the grasp is the ``[fingers]`` layout with ``l_h`` as before, for every arm: its
defaults are the catalogue's hand (:data:`~tosscatch.robots.TOSSING_HAND_FINGERTIPS_TOOL`,
the fingertips every catalogue entry carries).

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
from tosscatch.errors import ConfigError, GraspError, RobotError
from tosscatch.grasp import make_grasp
from tosscatch.robots import Robot, load_robot

if TYPE_CHECKING:
    from tosscatch.scenarios.pizza.config import RobotParams

__all__ = [
    "RODYMAN_Q0",
    "build_arm",
    "check_fingertips",
    "fingertips_of",
    "grasp_on_fingertips",
    "hand_l_h",
    "toss_start",
]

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


# ------------------------------------------------------------------ the hand's grasp

#: The ``[fingers]`` keys that ``[robot] fingertips`` replace.
_LAYOUT_KEYS = ("count", "radius_fraction", "phase_deg")
#: Fingertips whose heights differ by more than this [m] would tilt the dough.
_FLAT_TOLERANCE_M = 1e-9


def fingertips_of(config: Any) -> Array | None:
    """The ``[robot] fingertips`` (k, 3) [m] of a configuration or toss setup, or None."""
    tips = getattr(config, "fingertips_tool", None)
    if tips is None and hasattr(config, "robot"):
        tips = config.robot.fingertips
    return None if tips is None else np.asarray(tips, dtype=float)


def grasp_on_fingertips(fingertips_tool: Array, thickness: float) -> tuple[Array, Array]:
    """The contact frames ``g_oc`` (k, 4, 4) and the offset ``g_to`` (4, 4) of a dough of
    ``thickness`` [m] lying flat on ``fingertips_tool`` (k, 3) [m] (module docstring).

    The contact frames have the dough's axes (z up into the dough), as
    :func:`~tosscatch.grasp.contact_frames_under_disc`'s; all fingertips share one height
    (:func:`check_fingertips`), the first's is used.
    """
    tips = np.asarray(fingertips_tool, dtype=float)
    g_oc = np.tile(np.eye(4), (len(tips), 1, 1))
    g_oc[:, :2, 3] = tips[:, :2]
    g_oc[:, 2, 3] = -0.5 * thickness
    g_to = np.eye(4)
    g_to[2, 3] = tips[0, 2] + 0.5 * thickness
    return g_oc, g_to


def hand_l_h(fingertips_tool: Array, thickness: float) -> float:
    """The palm-to-dough-centre distance [m] of a dough of ``thickness`` on the fingertips."""
    return float(fingertips_tool[0, 2] + 0.5 * thickness)


def check_fingertips(config: Any) -> float | None:
    """Check ``[robot] fingertips`` against the rest of ``config``; their ``l_h`` [m] or None.

    Raises:
        ConfigError: ``robot.fingertips`` (not finite (k, 3) with 1-12 rows, heights that
            differ, below the palm, outside the dough, or a layout that does not fix the
            dough), a ``[fingers]`` layout key given as well, or an ``l_h`` that disagrees.
    """
    tips = fingertips_of(config)
    if tips is None:
        return None
    field = "robot.fingertips"
    if tips.ndim != 2 or tips.shape[1] != 3 or not 1 <= len(tips) <= 12:
        raise ConfigError(field, f"must be 1-12 points [x, y, z] [m], got shape {tips.shape}")
    if not np.all(np.isfinite(tips)):
        raise ConfigError(field, "must be finite")
    z = tips[:, 2]
    if np.ptp(z) > _FLAT_TOLERANCE_M:
        raise ConfigError(
            field, f"must all have the same z (the dough lies flat on them), got {z.tolist()} m"
        )
    if z[0] < 0.0:
        raise ConfigError(field, f"z must be >= 0 (on or above the palm), got {z[0]:g} m")
    radius, thickness = config.dough.radius, config.dough.thickness
    radial = np.hypot(tips[:, 0], tips[:, 1])
    i = int(np.argmax(radial))
    if radial[i] > radius:
        raise ConfigError(
            f"{field}[{i}]",
            f"is {radial[i]:g} m from the palm's normal, outside the dough (dough.radius = "
            f"{radius:g} m)",
        )
    _check_layout_left_out(config)
    l_h = hand_l_h(tips, thickness)
    default_l_h = type(config)().l_h
    if config.l_h not in (default_l_h, l_h):
        raise ConfigError(
            "l_h",
            f"is set by robot.fingertips to z + dough.thickness / 2 = {l_h:g} m; leave it out "
            f"(got {config.l_h:g} m)",
        )
    _check_fixes_the_dough(tips, thickness, radius)
    return l_h


def _check_layout_left_out(config: Any) -> None:
    default = type(config.fingers)()
    for key in _LAYOUT_KEYS:
        if getattr(config.fingers, key) != getattr(default, key):
            raise ConfigError(
                f"fingers.{key}",
                "the grasp's contacts are robot.fingertips; leave the [fingers] layout out "
                "(or robot.fingertips)",
            )


def _check_fixes_the_dough(tips: Array, thickness: float, radius: float) -> None:
    try:
        make_grasp(*grasp_on_fingertips(tips, thickness), dough_radius=radius)
    except GraspError as err:
        raise ConfigError("robot.fingertips", err.detail) from err
