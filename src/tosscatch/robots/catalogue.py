"""The robot catalogue: :func:`load_robot` by name (``rodyman``, ``panda``, ``ur5``,
``talos_left_arm``) or by URDF path, returning the :class:`Robot` the pipeline uses.

Every arm is filled in the same way: a serial chain of 1-DoF joints whose base frame is the
world frame (the URDF base is mounted at ``T_world_base``), the limits of the URDF in
:attr:`Robot.position_limits`, :attr:`Robot.velocity_limits`, :attr:`Robot.torque_limits`, a
``"tool"`` frame at the palm's centre with its z-axis along the palm's normal (out of the
flange), the hand's fingertips in that frame (:attr:`Robot.fingertips_tool`) and a home
configuration (:attr:`Robot.home_configuration`).

The URDF arms come from the ``example-robot-data`` package (the ``robots`` extra:
``pip install 'tosscatch[robots]'``), which installs its URDFs and meshes into the Python
environment; :func:`example_robot_data_dir` finds them offline through the package's installed
file list, never the network.

Choices shared by the catalogue's URDF arms (each entry states its own below):

- hand: the gripper is replaced by a flat three-finger tossing hand with today's RoDyMan
  fingertip layout (:data:`~tosscatch.robots.hand.TOSSING_HAND_FINGERTIPS_TOOL`); the mass of
  the shipped hand or gripper stays in the model (its joints locked) as the hand's mass;
- base: upright (z up, no rotation), placed so that the home palm is at
  :data:`HOME_PALM_WORLD`, where the RoDyMan toss starts (``scenarios.pizza.config``), so the
  scenario's camera and targets stay where they are;
- home: palm up, with the RoDyMan home orientation ``R_world_tool = diag(-1, -1, 1)`` unless
  the entry says otherwise (Talos), found as the entry states and rounded; the tests check
  that it is palm up, inside the limits, and away from singularities.
"""

from __future__ import annotations

import importlib.metadata
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from tosscatch import _validate as v
from tosscatch._validate import Array
from tosscatch.errors import RobotError
from tosscatch.robots.hand import TOSSING_HAND_FINGERTIPS_TOOL
from tosscatch.robots.robot import Robot
from tosscatch.robots.rodyman import rodyman_right_arm
from tosscatch.robots.urdf import arm_model

__all__ = [
    "CATALOGUE",
    "HOME_PALM_WORLD",
    "CatalogueArm",
    "example_robot_data_dir",
    "load_robot",
    "robot_names",
]

#: Where every catalogue arm's home palm is [m]: the RoDyMan toss start (``DEFAULT_Q0``).
HOME_PALM_WORLD: tuple[float, float, float] = (0.33, -0.25, 1.40)

_ERD_DIST = "example-robot-data"
_ERD_ROBOTS = "cmeel.prefix/share/example-robot-data/robots"


def _translation(x: float, y: float, z: float) -> Array:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


#: A half turn about x: flips a frame whose z-axis points back into the arm.
_ROT_X_PI: Array = np.diag([1.0, -1.0, -1.0, 1.0])


@dataclass(frozen=True)
class CatalogueArm:
    """One entry of :data:`CATALOGUE` (the sources are in the comments of each entry).

    Attributes:
        name: the catalogue name.
        urdf: the file, relative to :func:`example_robot_data_dir`.
        ee_frame: the URDF frame that carries the tool.
        T_ee_tool: the tool (palm centre, z along the palm's normal) in ``ee_frame``, (4, 4).
        joints: the joints kept, in chain order (``None``: the chain to ``ee_frame``).
        locked: values of the other joints [rad or m] (unlisted ones: 0).
        T_world_base: the base's mounting pose, (4, 4).
        home: the home configuration, (n,) [rad].
        fingertips_tool: the fingertips in the tool frame, (k, 3) [m].
        description: one line for listings.
        scenario: the pizza scenario's defaults for this arm, by dotted key (those of
            ``scenarios.pizza.config.ARM_DEFAULT_KEYS``), each stated with its source in the
            entry; a configuration that sets the key keeps its own value.
    """

    name: str
    urdf: str
    ee_frame: str
    T_ee_tool: Array
    joints: tuple[str, ...] | None
    locked: Mapping[str, float]
    T_world_base: Array
    home: tuple[float, ...]
    fingertips_tool: Array = field(default_factory=lambda: TOSSING_HAND_FINGERTIPS_TOOL)
    description: str = ""
    scenario: Mapping[str, float] = field(default_factory=dict)


# Talos' half-sitting configuration (talos_data/srdf/talos.srdf, group "half_sitting"):
# every joint but the left arm is locked there; the grippers closed (0).
_TALOS_HALF_SITTING: dict[str, float] = {
    "torso_1_joint": 0.0,
    "torso_2_joint": 0.006761,
    "head_1_joint": 0.0,
    "head_2_joint": 0.0,
    "arm_right_1_joint": -0.25847,
    "arm_right_2_joint": -0.173046,
    "arm_right_3_joint": 0.0002,
    "arm_right_4_joint": -0.525366,
    "arm_right_5_joint": 0.0,
    "arm_right_6_joint": 0.0,
    "arm_right_7_joint": 0.1,
    **{f"leg_{side}_{i}_joint": 0.0 for side in ("left", "right") for i in (1, 2)},
    **{
        f"leg_{side}_{i}_joint": value
        for side in ("left", "right")
        for i, value in ((3, -0.411354), (4, 0.859395), (5, -0.448041), (6, -0.001708))
    },
    "gripper_left_joint": 0.0,
    "gripper_right_joint": 0.0,
}

#: The catalogue's URDF arms by name (``rodyman`` is built from screws, see :func:`load_robot`).
CATALOGUE: dict[str, CatalogueArm] = {
    "panda": CatalogueArm(
        name="panda",
        description="Franka Emika Panda, 7-DoF, with the Franka Hand's mass",
        urdf="panda_description/urdf/panda.urdf",
        # panda_hand: the hand's frame on the flange (z out of the flange); the palm is the
        # face the fingers are mounted on, 0.0584 m out (panda_finger_joint1's origin).
        ee_frame="panda_hand",
        T_ee_tool=_translation(0.0, 0.0, 0.0584),
        joints=None,  # panda_joint1..7, the chain to panda_hand
        locked={"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0},  # fingers closed
        # On a 1.10 m pedestal: home palm 0.5 m in front, 0.2 m right of and 0.3 m above
        # the base, placed at HOME_PALM_WORLD.
        T_world_base=_translation(-0.17, -0.05, 1.10),
        # Palm up at (0.5, -0.2, 0.3) m from the base, IK seeded from a grid search that
        # maximised the smallest distance to a limit (18 % of the joint's range) and the
        # Jacobian's smallest singular value.
        home=(0.468455, 1.097327, -0.745891, -1.993448, -1.810676, 0.671007, -1.15782),
    ),
    "ur5": CatalogueArm(
        name="ur5",
        description="Universal Robots UR5, 6-DoF (no hand mass in the URDF)",
        urdf="ur_description/urdf/ur5_robot.urdf",
        # tool0: the ROS-Industrial flange frame, z out of the flange; a flat hand on it.
        ee_frame="tool0",
        T_ee_tool=np.eye(4),
        joints=None,  # shoulder_pan .. wrist_3, the chain to tool0
        locked={},
        # On a 1.15 m pedestal: home palm (0.45, 0.11, 0.25) m from the base.
        T_world_base=_translation(-0.12, -0.36, 1.15),
        # Palm up, wrist 2 at -pi/2 (the wrist-3 axis vertical), IK seeded from
        # (0, -1.0, 1.5, 1.0, -1.57, 0); every joint at least 23 % of its range from a limit.
        home=(0.001888, -0.931771, 1.665256, 0.837311, -1.570796, -1.572685),
    ),
    "talos_left_arm": CatalogueArm(
        name="talos_left_arm",
        description="PAL Talos' left arm, 7-DoF, rest of the humanoid locked half-sitting",
        urdf="talos_data/robots/talos_reduced.urdf",
        # gripper_left_base_link: where the gripper meets the wrist's force-torque sensor;
        # its z-axis points back up the arm, so the tool is turned by pi about x.
        ee_frame="gripper_left_base_link",
        T_ee_tool=_ROT_X_PI,
        joints=tuple(f"arm_left_{i}_joint" for i in range(1, 8)),
        locked=_TALOS_HALF_SITTING,
        # The pelvis (base_link) 0.82 m up, 0.20 m lower than half-sitting's 1.019 m, so
        # that the home palm is at HOME_PALM_WORLD; in this fixed-base model the locked
        # legs carry nothing, so only this pose matters to the arm.
        T_world_base=_translation(0.13, -0.75469, 0.818369),
        # Palm up on a vertical forearm with the wrist straight (joints 5-7 at 0, mid-range):
        # the palm's normal is then joint 5's axis, so the toss's spin about the normal is
        # joint 5 alone (+-2.53 rad of range). Joints 1-4 minimise the 6-norm of the gravity
        # torque ratios |g_i| / tau_max,i (SLSQP from 40 random seeds) with every joint at
        # least 10 % of its range from a limit, the palm at least 0.2 m in front of and at
        # most 0.6 m above the pelvis and the Jacobian's smallest singular value >= 0.12. At
        # home the arm holds itself at 0.71 of joint 2's torque limit (the previous home,
        # palm up at (0.4, 0.4, 0.5) m from the pelvis by IK from a grid seed: 0.76, its toss
        # map feasible at h_d = 0.01 m only; this one's at 0.02 m); homes of lower gravity
        # torque (0.32-0.62 of a limit: the arm raised overhead, or the wrist bent 0.4-1.4
        # rad, so that several joints spin the palm) have no feasible cell on the toss map
        # (h_d 0.01-0.5 m x n_d 0.02-1). Palm at (0.2, 0.505, 0.582) m from the pelvis, its
        # yaw what the straight wrist gives (R_world_tool a turn of -119 deg about z, not
        # RoDyMan's diag(-1, -1, 1)); smallest distance to a limit 10 % of the joint's
        # range (the elbow).
        home=(-0.508588, 1.024299, 1.577722, -2.120575, 0.0, 0.0, 0.0),
        # The landing sized to this arm's catch window (measured at its map's cell, h_d 0.02 m,
        # n_d 0.02 rev, seed 0): the fixed-time plans from the brake's end stay within the
        # torque limits from 76.3 ms on (joint 2: gravity 0.71 of its limit, the rest the
        # hand's reversal of the brake's 0.24 m/s of separation), and the matched pose stays
        # within 0.9 of the speed limits until 107.7 ms (the dough then falls at 0.9 m/s), so
        # the landing has 31.4 ms. The generic landing (0.05 m/s, 2 mm gap: 45 ms, 76 ms with
        # its two forecast standard deviations) does not fit. 0.1 m/s closes the gap in 20 ms
        # plus half the ramp, touching at 0.1 m/s relative (catch.touch_speed_max 0.15); the
        # 20 ms ramp's peak closing acceleration, 1.875 x 0.1 / 0.02 = 9.4 m/s^2, is below g,
        # so the hand keeps falling during it (a 10 ms ramp, 18.8 m/s^2, pulled joint 2 to
        # 1.26 of its limit at 0.12 m/s).
        scenario={"catch.landing_speed": 0.1, "catch.landing_ramp": 0.02},
    ),
}


def robot_names() -> list[str]:
    """The names :func:`load_robot` accepts besides a URDF path."""
    return ["rodyman", *CATALOGUE]


def example_robot_data_dir() -> Path:
    """The ``robots`` folder installed by the ``example-robot-data`` package.

    Raises:
        RobotError: ``robot`` when the package is not installed (the message says how).
    """
    try:
        dist = importlib.metadata.distribution(_ERD_DIST)
    except importlib.metadata.PackageNotFoundError:
        raise RobotError(
            "robot",
            "the catalogue's URDF arms need the example-robot-data package: "
            "pip install 'tosscatch[robots]'",
        ) from None
    folder = Path(str(dist.locate_file(_ERD_ROBOTS)))
    if not folder.is_dir():
        raise RobotError("robot", f"example-robot-data is installed but '{folder}' is missing")
    return folder


def _mapping(x: Any, field: str) -> dict[str, Any]:
    if x is None:
        return {}
    if not isinstance(x, Mapping):
        raise RobotError(field, f"must be a mapping from joint name to value, got {x!r}")
    return dict(x)


def load_robot(
    robot: str | Path = "rodyman",
    *,
    ee_frame: str | None = None,
    T_ee_tool: Any = None,
    T_world_base: Any = None,
    home: Any = None,
    fingertips_tool: Any = None,
    joints: Sequence[str] | None = None,
    locked: Mapping[str, float] | None = None,
    position_limits: Mapping[str, tuple[float, float]] | None = None,
    velocity_limits: Mapping[str, float] | None = None,
    torque_limits: Mapping[str, float] | None = None,
    gravity: float = 9.81,
) -> Robot:
    """An arm from the catalogue or from a URDF file, as the :class:`Robot` of the pipeline.

    Args:
        robot: a name of :func:`robot_names` or the path of a ``.urdf`` file.
        ee_frame: the URDF frame that carries the tool (required for a path; a catalogue
            entry states its own).
        T_ee_tool: the tool (palm centre, z along the palm's normal) in ``ee_frame``, (4, 4).
        T_world_base: the base's mounting pose in the world, (4, 4).
        home: the home configuration, (n,) [rad or m]; for a path, default 0 moved into
            the limits.
        fingertips_tool: fingertips in the tool frame, (k, 3) [m]; default the RoDyMan
            layout (:data:`~tosscatch.robots.hand.TOSSING_HAND_FINGERTIPS_TOOL`).
        joints: the joints to keep (default the chain from the base to ``ee_frame``).
        locked: values of the other joints [rad or m] (default 0, moved into their range).
        position_limits, velocity_limits, torque_limits: per joint, for limits the URDF lacks
            (or to replace its own): ``(lower, upper)`` [rad or m], [rad/s or m/s], [N m or N].
        gravity: standard gravity [m/s^2] >= 0, along the world's -z.

    Any argument given replaces the catalogue entry's choice (an ``ee_frame`` of the caller's
    takes ``T_ee_tool`` as given, default the identity). ``rodyman`` is the arm of
    :func:`~tosscatch.robots.rodyman_right_arm` and takes only ``gravity`` and
    ``fingertips_tool`` (its hand).

    Raises:
        RobotError: ``robot`` (unknown name, missing or unparsable file, example-robot-data
            not installed), ``ee_frame`` (missing or unknown), a limit the URDF lacks naming
            its joint (``velocity_limits: joint 'j2' has no velocity limit ...``), or a
            malformed argument under its own name.
    """
    g = v.nonnegative(gravity, "gravity", RobotError)
    if isinstance(robot, str) and robot == "rodyman":
        return _rodyman(g, locals())
    entry, path = _locate(robot, ee_frame)
    built = arm_model(
        path,
        ee_frame if ee_frame is not None else entry.ee_frame,  # type: ignore[union-attr]
        # Another ee_frame than the entry's carries the tool at its origin unless told.
        T_ee_tool=T_ee_tool if ee_frame is not None else _pick(T_ee_tool, entry, "T_ee_tool"),
        joints=joints if joints is not None else (entry.joints if entry else None),
        locked=_mapping(locked, "locked") if locked is not None else _pick(None, entry, "locked"),
        position_limits=_mapping(position_limits, "position_limits"),
        velocity_limits=_mapping(velocity_limits, "velocity_limits"),
        torque_limits=_mapping(torque_limits, "torque_limits"),
        T_world_base=_pick(T_world_base, entry, "T_world_base"),
        gravity=(0.0, 0.0, -g),
    )
    model = built.model
    q_home = _pick(home, entry, "home")
    if q_home is None:
        q_home = np.clip(np.zeros(model.nq), model.lowerPositionLimit, model.upperPositionLimit)
    params = {
        "robot": entry.name if entry else str(path),
        "urdf": str(path),
        "ee_frame": model.frames[model.frames[model.getFrameId("tool")].parentFrame].name,
        "joints": list(built.joints),
        "locked": dict(built.locked),
        "continuous_joints": list(built.continuous),
        "gravity": g,
    }
    return Robot(
        model,
        tool_frame="tool",
        params=params,
        name=entry.name if entry else path.stem,
        home_configuration=q_home,
        fingertips_tool=(
            fingertips_tool
            if fingertips_tool is not None
            else (entry.fingertips_tool if entry else TOSSING_HAND_FINGERTIPS_TOOL)
        ),
        T_world_base=_pick(T_world_base, entry, "T_world_base"),
    )


def _locate(robot: str | Path, ee_frame: str | None) -> tuple[CatalogueArm | None, Path]:
    """The catalogue entry (None for a path) and the URDF file of ``robot``."""
    entry = CATALOGUE.get(robot) if isinstance(robot, str) else None
    if entry is not None:
        return entry, example_robot_data_dir() / entry.urdf
    path = Path(robot)
    if path.suffix.lower() != ".urdf":
        raise RobotError(
            "robot", f"unknown robot {str(robot)!r}; use one of {robot_names()} or a .urdf path"
        )
    if ee_frame is None:
        raise RobotError("ee_frame", f"required with a URDF path ('{path.name}')")
    return None, path


def _pick(given: Any, entry: CatalogueArm | None, key: str) -> Any:
    """The caller's value, else the entry's (None for a bare URDF path)."""
    if given is not None:
        return given
    return None if entry is None else getattr(entry, key)


_URDF_ONLY = (
    "ee_frame",
    "T_ee_tool",
    "T_world_base",
    "home",
    "fingertips_tool",
    "joints",
    "locked",
    "position_limits",
    "velocity_limits",
    "torque_limits",
)


def _rodyman(gravity: float, arguments: Mapping[str, Any]) -> Robot:
    """RoDyMan's screw arm; only its hand (``fingertips_tool``) may be replaced."""
    unused = [k for k in _URDF_ONLY if arguments[k] is not None and k != "fingertips_tool"]
    if unused:
        raise RobotError(
            unused[0],
            "rodyman is built from screws and takes only gravity and fingertips_tool "
            "(see RODYMAN_PARAMS)",
        )
    robot = rodyman_right_arm(gravity=gravity)
    tips = arguments["fingertips_tool"]
    if tips is not None:
        robot.fingertips_tool = v.matrix(tips, (None, 3), "fingertips_tool", RobotError)
    return robot
