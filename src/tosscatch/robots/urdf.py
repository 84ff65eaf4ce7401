"""An arm from a URDF file: its joint limits as the file states them, a reduced serial model.

Steps, each a function of its own:

1. :func:`read_joint_limits` parses the file's ``<joint>`` elements (ElementTree), so that a
   limit the file does not state is seen as missing rather than as Pinocchio's default 0;
2. :func:`arm_model` builds the Pinocchio model from the same text, with every
   ``continuous`` joint read as a revolute joint without position limits (Pinocchio would
   otherwise give it ``nq = 2``, a unit complex number), keeps the chosen joints (by default
   the chain from the root to the end-effector frame) and locks every other one at a stated
   value (``pin.buildReducedModel``);
3. the limits of the kept joints are set from the file, or from the caller where the file has
   none (zero or missing), and a limit that is still missing is refused, naming the joint;
4. the base is mounted at ``T_world_base`` and the tool frame added on the end-effector frame.

Continuous joints have no position limit (``-inf, inf``); every kept joint needs a velocity
and an effort limit.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from tosscatch import _validate as v
from tosscatch._validate import Array
from tosscatch.errors import RobotError

__all__ = ["ArmModel", "UrdfJoint", "arm_model", "read_joint_limits"]

_MOVING = ("revolute", "continuous", "prismatic")
_ROOT_FIELD = "robot"  # the field of every error about the file itself


@dataclass(frozen=True)
class UrdfJoint:
    """One moving joint as the URDF states it (``None``: the file does not give it).

    Attributes:
        name: the joint's name.
        kind: ``"revolute"``, ``"continuous"`` or ``"prismatic"``.
        lower, upper: position limits [rad or m].
        velocity: speed limit [rad/s or m/s].
        effort: torque or force limit [N m or N].
    """

    name: str
    kind: str
    lower: float | None
    upper: float | None
    velocity: float | None
    effort: float | None


@dataclass(frozen=True)
class ArmModel:
    """What :func:`arm_model` built.

    Attributes:
        model: the reduced Pinocchio model, base mounted in the world, with a ``"tool"`` frame.
        joints: names of the kept joints, in the order of ``q``.
        locked: every other moving joint and the value it is locked at [rad or m].
        continuous: the kept joints without position limits.
    """

    model: pin.Model
    joints: tuple[str, ...]
    locked: Mapping[str, float]
    continuous: tuple[str, ...]


def _attr(element: ET.Element | None, key: str) -> float | None:
    if element is None or element.get(key) is None:
        return None
    try:
        return float(element.get(key, ""))
    except ValueError:
        return None


def _parse(file: Path) -> ET.Element:
    if not file.is_file():
        raise RobotError(_ROOT_FIELD, f"URDF file '{file}' does not exist")
    try:
        return ET.parse(file).getroot()
    except (ET.ParseError, OSError) as err:
        raise RobotError(_ROOT_FIELD, f"cannot parse URDF '{file}': {err}") from err


def read_joint_limits(path: str | Path) -> dict[str, UrdfJoint]:
    """The moving joints of a URDF file and the limits its ``<limit>`` elements state.

    Raises:
        RobotError: ``robot`` when the file is missing or is not XML.
    """
    root = _parse(Path(path))
    out: dict[str, UrdfJoint] = {}
    for joint in root.iter("joint"):
        kind = joint.get("type", "")
        if kind not in _MOVING:
            continue
        limit = joint.find("limit")
        out[joint.get("name", "")] = UrdfJoint(
            name=joint.get("name", ""),
            kind=kind,
            lower=None if kind == "continuous" else _attr(limit, "lower"),
            upper=None if kind == "continuous" else _attr(limit, "upper"),
            velocity=_attr(limit, "velocity"),
            effort=_attr(limit, "effort"),
        )
    return out


def _model_from_text(file: Path, root: ET.Element) -> pin.Model:
    """Pinocchio's model of the file, continuous joints read as revolute ones.

    urdfdom refuses a moving joint whose ``<limit>`` lacks an attribute; those are filled
    with placeholders here so that :func:`_joint_limits` can name what the file lacks (or
    take the caller's value). The placeholders never reach the returned robot.
    """
    for joint in root.iter("joint"):
        kind = joint.get("type")
        if kind not in _MOVING:
            continue
        limit = joint.find("limit")
        if limit is None:
            limit = ET.SubElement(joint, "limit")
        if kind == "continuous":
            joint.set("type", "revolute")
            limit.set("lower", str(-math.pi))  # set to -inf, inf afterwards
            limit.set("upper", str(math.pi))
        for key in ("lower", "upper", "velocity", "effort"):
            limit.set(key, limit.get(key, "0"))
    try:
        return pin.buildModelFromXML(ET.tostring(root, encoding="unicode"))
    except (RuntimeError, ValueError) as err:
        raise RobotError(_ROOT_FIELD, f"cannot build a model from URDF '{file}': {err}") from err


def _chain_to(model: pin.Model, ee_frame: str, file: Path) -> list[str]:
    if not model.existFrame(ee_frame):
        names = sorted({f.name for f in model.frames} - {"universe"})
        raise RobotError(
            "ee_frame", f"frame '{ee_frame}' does not exist in '{file.name}'; available: {names}"
        )
    parent = model.frames[model.getFrameId(ee_frame)].parentJoint
    return [model.names[j] for j in model.supports[parent] if j != 0]


def _kept_and_locked(
    model: pin.Model, keep: Sequence[str], locked: Mapping[str, Any], urdf: Mapping[str, UrdfJoint]
) -> tuple[list[int], Array, dict[str, float]]:
    """Joint ids to lock, the reference configuration and the locked values by name."""
    names = list(model.names)[1:]
    for key in keep:
        if key not in names:
            raise RobotError("joints", f"unknown joint '{key}'; joints of the URDF: {names}")
    for key in locked:
        if key not in names or key in keep:
            others = [n for n in names if n not in keep]
            raise RobotError(f"locked[{key!r}]", f"not a joint to lock; lockable: {others}")
    q_ref = pin.neutral(model)
    values: dict[str, float] = {}
    lock_ids = []
    for name in names:
        if name in keep:
            continue
        jid = model.getJointId(name)
        joint = model.joints[jid]
        if joint.nq == 1:
            value = v.scalar(locked.get(name, 0.0), f"locked[{name!r}]", RobotError)
            info = urdf.get(name)
            lo, hi = (info.lower, info.upper) if info is not None else (None, None)
            if lo is not None and hi is not None and lo < hi:
                if name not in locked:
                    value = min(max(value, lo), hi)  # the default 0 moved into the range
                elif not lo <= value <= hi:
                    raise RobotError(
                        f"locked[{name!r}]", f"must be in [{lo:g}, {hi:g}], got {value:g}"
                    )
            q_ref[joint.idx_q] = value
            values[name] = value
        lock_ids.append(jid)
    return lock_ids, q_ref, values


def _override(given: Mapping[str, Any] | None, field: str, joints: Sequence[str]) -> dict:
    out = dict(given or {})
    for key in out:
        if key not in joints:
            raise RobotError(f"{field}[{key!r}]", f"not a kept joint; kept joints: {list(joints)}")
    return out


def _missing(field: str, joint: str, what: str, file: Path) -> RobotError:
    return RobotError(
        field,
        f"joint '{joint}' has no {what} in '{file.name}' (zero or missing); "
        f"give it as {field}={{'{joint}': ...}}",
    )


def _joint_limits(
    joint: UrdfJoint,
    overrides: tuple[dict, dict, dict],
    file: Path,
) -> tuple[float, float, float, float]:
    """``(lower, upper, velocity, effort)`` of one kept joint: the caller's, else the file's."""
    pos, vel, eff = overrides
    name = joint.name
    if name in pos:
        field = f"position_limits[{name!r}]"
        try:
            lo, hi = (v.scalar(x, field, RobotError) for x in pos[name])
        except (TypeError, ValueError) as err:
            raise RobotError(field, "must be a (lower, upper) pair [rad or m]") from err
        if not lo < hi:
            raise RobotError(field, f"lower must be < upper, got ({lo:g}, {hi:g})")
    elif joint.kind == "continuous":
        lo, hi = -math.inf, math.inf
    elif joint.lower is None or joint.upper is None or joint.lower == joint.upper:
        raise _missing("position_limits", name, "position limit (lower, upper)", file)
    else:
        lo, hi = joint.lower, joint.upper
    rates = []
    for field, given, stated, what in (
        ("velocity_limits", vel, joint.velocity, "velocity limit"),
        ("torque_limits", eff, joint.effort, "effort limit"),
    ):
        if name in given:
            rates.append(v.positive(given[name], f"{field}[{name!r}]", RobotError))
        elif stated is None or not stated > 0.0:
            raise _missing(field, name, what, file)
        else:
            rates.append(stated)
    return lo, hi, rates[0], rates[1]


def _mount(model: pin.Model, T_world_base: Array) -> None:
    """Move everything attached to the base (joint 0) by ``T_world_base``."""
    M = pin.SE3(T_world_base[:3, :3].copy(), T_world_base[:3, 3].copy())
    for jid in range(1, model.njoints):
        if model.parents[jid] == 0:
            model.jointPlacements[jid] = M * model.jointPlacements[jid]
    for fid in range(1, len(model.frames)):
        frame = model.frames[fid]
        if frame.parentJoint == 0:
            frame.placement = M * frame.placement
            model.frames[fid] = frame


def _add_tool(model: pin.Model, ee_frame: str, T_ee_tool: Array) -> None:
    if model.existFrame("tool"):
        raise RobotError("ee_frame", "the URDF already has a frame named 'tool'")
    src_id = model.getFrameId(ee_frame)
    src = model.frames[src_id]
    placement = src.placement * pin.SE3(T_ee_tool[:3, :3].copy(), T_ee_tool[:3, 3].copy())
    model.addFrame(pin.Frame("tool", src.parentJoint, src_id, placement, pin.OP_FRAME))


def _check_serial(model: pin.Model, joints: Sequence[str]) -> None:
    for jid in range(1, model.njoints):
        if model.parents[jid] != jid - 1:
            raise RobotError(
                "joints", f"the kept joints {list(joints)} are not one serial chain from the base"
            )


def arm_model(
    path: str | Path,
    ee_frame: str,
    *,
    T_ee_tool: Any = None,
    joints: Sequence[str] | None = None,
    locked: Mapping[str, float] | None = None,
    position_limits: Mapping[str, tuple[float, float]] | None = None,
    velocity_limits: Mapping[str, float] | None = None,
    torque_limits: Mapping[str, float] | None = None,
    T_world_base: Any = None,
    gravity: Any = (0.0, 0.0, -9.81),
) -> ArmModel:
    """A serial arm from a URDF file (module docstring), ready for :class:`Robot`.

    Args:
        path: the ``.urdf`` file.
        ee_frame: the URDF frame (link or joint) on which the tool frame is placed.
        T_ee_tool: tool pose in ``ee_frame``, shape (4, 4) (default the identity).
        joints: the joints to keep, from the base out (default: the chain to ``ee_frame``).
        locked: values of locked joints [rad or m] (default 0, moved into the joint's range).
        position_limits, velocity_limits, torque_limits: per joint name, replacing the file's
            ``(lower, upper)`` [rad or m], ``velocity`` [rad/s or m/s], ``effort`` [N m or N].
        T_world_base: the base's mounting pose in the world, shape (4, 4) (default identity).
        gravity: gravity in the world, shape (3,) [m/s^2].

    Raises:
        RobotError: ``robot`` (missing or unparsable file), ``ee_frame`` (unknown frame, the
            message lists the available ones), ``joints``, ``locked[...]``, and
            ``position_limits`` / ``velocity_limits`` / ``torque_limits`` naming a joint whose
            limit the file lacks or a given value out of range.
    """
    file = Path(path)
    root = _parse(file)
    if not isinstance(ee_frame, str):
        raise RobotError("ee_frame", f"must be a frame name, got {type(ee_frame).__name__}")
    T_tool = np.eye(4) if T_ee_tool is None else v.transform(T_ee_tool, "T_ee_tool", RobotError)
    T_base = (
        np.eye(4) if T_world_base is None else v.transform(T_world_base, "T_world_base", RobotError)
    )
    grav = v.vector(gravity, 3, "gravity", RobotError)
    urdf = read_joint_limits(file)
    full = _model_from_text(file, root)
    chain = _chain_to(full, ee_frame, file)
    keep = list(joints) if joints is not None else chain
    if not keep:
        raise RobotError("joints", f"no moving joint between the base and '{ee_frame}'")
    lock_ids, q_ref, values = _kept_and_locked(full, keep, locked or {}, urdf)
    model = pin.buildReducedModel(full, lock_ids, q_ref) if lock_ids else full
    kept = [model.names[j] for j in range(1, model.njoints)]
    _check_serial(model, kept)
    overrides = (
        _override(position_limits, "position_limits", kept),
        _override(velocity_limits, "velocity_limits", kept),
        _override(torque_limits, "torque_limits", kept),
    )
    limits = np.array([_joint_limits(urdf[name], overrides, file) for name in kept])
    model.lowerPositionLimit = limits[:, 0].copy()
    model.upperPositionLimit = limits[:, 1].copy()
    model.velocityLimit = limits[:, 2].copy()
    model.effortLimit = limits[:, 3].copy()
    model.gravity = pin.Motion(grav, np.zeros(3))
    _mount(model, T_base)
    _add_tool(model, ee_frame, T_tool)
    continuous = tuple(n for n in kept if urdf[n].kind == "continuous")
    return ArmModel(model=model, joints=tuple(kept), locked=values, continuous=continuous)
