"""The :class:`Robot`: one Pinocchio model and its data, with the quantities the papers use.

Conventions (Murray, Li and Sastry, *A Mathematical Introduction to Robotic Manipulation*,
which both papers follow, and Pinocchio agree on them):

- twists are 6-vectors ``[v; w]`` (linear first);
- ``g_st(q)`` is the 4x4 pose of the tool frame ``t`` in the base frame ``s``;
- the *body* Jacobian ``J_body`` gives the body twist of the tool,
  ``V_st^b = (g_st^-1 g_st_dot)^vee = J_body(q) qdot`` (Satici Sec. III). Pinocchio's
  ``LOCAL`` frame Jacobian is exactly this matrix (rows ``[v; w]`` in tool coordinates);
  the tests check it against finite differences of ``fk`` through the SE(3) log map;
- the *world-aligned* Jacobian (Pinocchio's ``LOCAL_WORLD_ALIGNED``, what mink and pink use)
  gives the tool origin's velocity and the angular velocity, both in base coordinates:
  ``blockdiag(R_st, R_st) J_body``;
- the spatial screw of joint ``i`` at ``q = 0`` is ``xi_i = [-w_i x q_i; w_i]`` (Satici
  Sec. III), equal to column ``i`` of Pinocchio's ``WORLD`` joint Jacobian at ``q = 0``;
- the joint-space dynamics are ``M(q) qddot + C(q, qdot) qdot + N(q) = tau``
  (Satici eq. (8), Schill eq. (2)), with Pinocchio's Coriolis matrix, which satisfies
  ``Mdot = C + C^T`` (so ``Mdot - 2 C`` is skew-symmetric) and equals the
  Christoffel-symbol matrix (the tests compare it with an independent NumPy implementation).

Construction from screws (:meth:`Robot.from_screws`) places each revolute joint frame at the
point ``q_i`` with its z-axis along ``w_i`` (a prismatic joint: z-axis along the direction
of travel). With joint ``i`` placed relative to joint ``i - 1`` by
``X_i = T_{i-1}(0)^-1 T_i(0)``, induction on ``i`` gives
``T_i(q) = e^{xi_1 q_1} ... e^{xi_i q_i} T_i(0)`` because
``e^{xi_i q_i} = T_i(0) Rz(q_i) T_i(0)^-1``; the operational frame ``"tool"`` is attached to
the last joint at ``T_n(0)^-1 g_st(0)``, so ``fk`` reproduces Satici eq. (4) exactly.

Hot loops (the 1 kHz pizza controller) call :meth:`Robot.dynamics_terms`, which validates its
two inputs once and then calls the documented fast path :meth:`Robot.dynamics_terms_unchecked`.
"""

from __future__ import annotations

import logging
import math
import types
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from tosscatch import _validate as v
from tosscatch._validate import Array
from tosscatch.errors import RobotError
from tosscatch.robots.chain import Chain, chain_of

__all__ = ["DynamicsTerms", "LinkInertia", "Robot"]

log = logging.getLogger(__name__)

_LOCAL = pin.ReferenceFrame.LOCAL
_WORLD = pin.ReferenceFrame.WORLD
_WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_UNIT_AXIS_TOL = 1e-6  # [-] allowed | |w| - 1 | for joint axes given by the user
_DEFAULT_GRAVITY = (0.0, 0.0, -9.81)  # [m/s^2] world z up


@dataclass(frozen=True)
class LinkInertia:
    """Mass properties of one link, given in the *base* frame at ``q = 0``.

    Attributes:
        mass: link mass [kg], > 0.
        com: centre of mass in base coordinates at ``q = 0``, shape (3,) [m].
        inertia: rotational inertia about the centre of mass, in base axes at ``q = 0``,
            shape (3, 3) [kg m^2], symmetric positive definite.
    """

    mass: float
    com: Array
    inertia: Array


@dataclass(frozen=True)
class DynamicsTerms:
    """Everything a controller step needs, computed together (see :meth:`Robot.dynamics_terms`).

    Units are for revolute joints (prismatic-joint entries use m instead of rad).

    Attributes:
        g_st: tool pose in the base frame, shape (4, 4) [-, m].
        J_body: body Jacobian of the tool, rows ``[v; w]``, shape (6, n) [m/rad; -].
        Jdot_body: its time derivative along ``qdot``, shape (6, n) [m/(rad s); 1/s].
        M: joint-space mass matrix ``M_r`` of Satici eq. (8), shape (n, n) [kg m^2].
        C: Coriolis matrix ``C_r`` (Christoffel form, ``Mdot - 2 C`` skew-symmetric),
            shape (n, n) [kg m^2/s].
        N: generalised gravity ``N(q)``, shape (n,) [N m].
    """

    g_st: Array
    J_body: Array
    Jdot_body: Array
    M: Array
    C: Array
    N: Array


def _frame_with_z(axis: Array) -> Array:
    """A rotation whose third column is the unit vector ``axis`` (first column chosen freely)."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = helper - axis * float(axis @ helper)
    x /= np.linalg.norm(x)
    y = np.cross(axis, x)
    return np.column_stack((x, y, axis))


def _positive_or_inf(limits: Any) -> Array:
    """Limits with the zeros of a URDF that states none read as inf (no limit)."""
    out = np.array(limits, dtype=float)
    out[~(out > 0.0)] = np.inf
    return out


def _se3(T: Any) -> pin.SE3:
    return pin.SE3(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))


def _as_link_inertia(item: Any, field: str) -> LinkInertia | None:
    """Validate one entry of ``inertias``: a LinkInertia, a (mass, com, inertia) triple, or None."""
    if item is None:
        return None
    if isinstance(item, LinkInertia):
        mass, com, inertia = item.mass, item.com, item.inertia
    else:
        try:
            mass, com, inertia = item
        except (TypeError, ValueError) as err:
            raise RobotError(
                field, "must be a LinkInertia, a (mass, com, inertia) triple or None"
            ) from err
    return LinkInertia(
        mass=v.positive(mass, f"{field}.mass", RobotError),
        com=v.vector(com, 3, f"{field}.com", RobotError),
        inertia=v.spd(inertia, f"{field}.inertia", RobotError),
    )


def _screw_geometry(omegas: Any, points: Any, home_pose: Any) -> tuple[Array, Array, Array]:
    """Validated unit axes (n, 3), points (n, 3) [m] and home pose (4, 4) of :meth:`from_screws`."""
    W = v.matrix(omegas, (None, 3), "omegas", RobotError)
    n = W.shape[0]
    if n == 0:
        raise RobotError("omegas", "must hold at least one joint axis, got shape (0, 3)")
    P = v.matrix(points, (n, 3), "points", RobotError)
    g0 = v.transform(home_pose, "home_pose", RobotError)
    for i in range(n):
        norm = float(np.linalg.norm(W[i]))
        if abs(norm - 1.0) > _UNIT_AXIS_TOL:
            raise RobotError(f"omegas[{i}]", f"must be a unit vector, got norm {norm:.9g}")
    return W / np.linalg.norm(W, axis=1, keepdims=True), P, g0


def _link_inertias(inertias: Sequence[Any], n: int) -> list[LinkInertia | None]:
    if len(inertias) != n:
        raise RobotError("inertias", f"must have {n} entries (one per link), got {len(inertias)}")
    return [_as_link_inertia(item, f"inertias[{i}]") for i, item in enumerate(inertias)]


def _joint_types(joint_types: Sequence[str] | None, n: int) -> list[str]:
    types_ = list(joint_types) if joint_types is not None else ["revolute"] * n
    if len(types_) != n:
        raise RobotError("joint_types", f"must have {n} entries, got {len(types_)}")
    for i, kind in enumerate(types_):
        if kind not in ("revolute", "prismatic"):
            raise RobotError(
                f"joint_types[{i}]", f"must be 'revolute' or 'prismatic', got {kind!r}"
            )
    return types_


def _joint_names(joint_names: Sequence[str] | None, n: int) -> list[str]:
    names = list(joint_names) if joint_names is not None else [f"joint{i + 1}" for i in range(n)]
    if len(names) != n or len(set(names)) != n or "tool" in names:
        raise RobotError("joint_names", f"must be {n} distinct names other than 'tool'")
    return names


def _position_limits(joint_limits: tuple[Any, Any] | None, n: int) -> tuple[Array, Array]:
    """``(lower, upper)`` [rad or m]; unlimited (+-inf) when not given."""
    if joint_limits is None:
        return np.full(n, -np.inf), np.full(n, np.inf)
    lower = np.array(joint_limits[0], dtype=float)
    upper = np.array(joint_limits[1], dtype=float)
    if lower.shape != (n,) or upper.shape != (n,) or np.isnan(lower).any() or np.isnan(upper).any():
        raise RobotError("joint_limits", f"must be (lower, upper), each shape ({n},)")
    if np.any(lower > upper):
        raise RobotError("joint_limits", "lower must be <= upper for every joint")
    return lower, upper


def _rate_limits(given: Any, n: int, field: str) -> Array:
    """Speed or torque limits, shape (n,), > 0 (inf: none; the default)."""
    if given is None:
        return np.full(n, np.inf)
    try:
        limit = np.array(given, dtype=float)
    except (TypeError, ValueError) as err:
        raise RobotError(field, f"must be numeric, got {type(given).__name__}") from err
    if limit.shape != (n,):
        raise RobotError(field, f"must have shape ({n},), got {limit.shape}")
    if np.any(np.isnan(limit)) or np.any(limit <= 0.0):
        raise RobotError(field, f"must be > 0 for every joint, got {limit.tolist()}")
    return limit


def _add_screw_chain(
    model: pin.Model,
    W: Array,
    P: Array,
    links: Sequence[LinkInertia | None],
    types_: Sequence[str],
    names: Sequence[str],
    limits: tuple[Array, Array, Array, Array],
) -> tuple[list[Array], int]:
    """Append the joints, bodies and ``link{i}`` frames (module docstring).

    Returns ``T_k(0)`` for k = 0 (base) .. n and the index of the last body frame.

    ``limits`` is ``(lower, upper, speed_max, torque_max)``, each shape (n,).
    """
    lower, upper, speed_max, torque_max = limits
    joint_poses = [np.eye(4)]  # T_k(0) for k = 0 (base) .. n
    prev_frame = 0
    for i, (axis, point) in enumerate(zip(W, P, strict=True)):
        T_i = np.eye(4)
        T_i[:3, :3] = _frame_with_z(axis)
        T_i[:3, 3] = point
        X_i = np.linalg.solve(joint_poses[-1], T_i)  # T_{i-1}(0)^-1 T_i(0)
        joint = pin.JointModelRZ() if types_[i] == "revolute" else pin.JointModelPZ()
        sl = slice(i, i + 1)
        jid = model.addJoint(
            i, joint, _se3(X_i), names[i], torque_max[sl], speed_max[sl], lower[sl], upper[sl]
        )  # parent i: the previous joint (0 = the base); effort [N m], velocity [rad/s]
        joint_frame = model.addJointFrame(jid, prev_frame)
        link = links[i]
        if link is not None:
            R_i, p_i = T_i[:3, :3], T_i[:3, 3]
            inertia = pin.Inertia(link.mass, R_i.T @ (link.com - p_i), R_i.T @ link.inertia @ R_i)
            model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        prev_frame = model.addBodyFrame(f"link{i + 1}", jid, pin.SE3.Identity(), joint_frame)
        joint_poses.append(T_i)
    return joint_poses, prev_frame


def _add_extra_frames(
    model: pin.Model, extra_frames: Mapping[str, tuple[int, Any]], joint_poses: Sequence[Array]
) -> None:
    """Operational frames ``name -> (k, T)``, ``T`` in the base frame at ``q = 0``."""
    n = len(joint_poses) - 1
    for frame_name, (k, T) in extra_frames.items():
        field = f"extra_frames[{frame_name!r}]"
        if model.existFrame(frame_name):
            raise RobotError(field, "name already used by another frame")
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 0 <= k <= n:
            raise RobotError(f"{field}[0]", f"must be a joint index in [0, {n}], got {k!r}")
        T_f = v.transform(T, f"{field}[1]", RobotError)
        T_k = joint_poses[int(k)]
        model.addFrame(
            pin.Frame(frame_name, int(k), 0, _se3(np.linalg.solve(T_k, T_f)), pin.OP_FRAME)
        )


class Robot:
    """A serial robot: a Pinocchio model, its data, and named frames.

    This is the one stateful holder of a robot (STYLE.md item 2): every method writes into the
    same Pinocchio ``data``, so a ``Robot`` must not be shared between threads. Methods take
    the joint state explicitly and never depend on a previous call.

    Build one with :meth:`from_screws`, :meth:`from_urdf` or a catalog function
    (:func:`~tosscatch.robots.rodyman_right_arm`, :func:`~tosscatch.robots.planar_2r`).

    Attributes:
        n: number of joints (= ``model.nq`` = ``model.nv``).
        model: the Pinocchio model (treat as read-only).
        data: the Pinocchio data written by every call.
        name: a label.
    """

    def __init__(
        self,
        model: pin.Model,
        *,
        tool_frame: str = "tool",
        params: Mapping[str, Any] | None = None,
        name: str = "robot",
        home_configuration: Any = None,
        fingertips_tool: Any = None,
        T_world_base: Any = None,
    ) -> None:
        """Wrap a Pinocchio model whose joints are all 1-DoF (revolute or prismatic).

        Args:
            model: the Pinocchio model; its base frame is the world frame of every method.
            tool_frame: the frame called the tool ``t``.
            params: documented parameters, exposed read-only as :attr:`params`.
            name: a label.
            home_configuration: the arm's home ``q``, shape (n,) [rad or m] (default zeros).
            fingertips_tool: fingertip positions of the hand in the tool frame, shape (k, 3)
                [m], or ``None`` for an arm without a hand.
            T_world_base: the mounting pose of the arm's URDF base in the world, shape (4, 4),
                recorded only: it must already be part of ``model`` (as
                :func:`~tosscatch.robots.load_robot` does), default the identity.

        Raises:
            RobotError: a joint with ``nq != 1`` or ``nv != 1``; ``tool_frame`` not in the model;
                a malformed ``home_configuration``, ``fingertips_tool`` or ``T_world_base``.
        """
        for jid in range(1, model.njoints):
            joint = model.joints[jid]
            if joint.nq != 1 or joint.nv != 1:
                raise RobotError(
                    "model",
                    f"joint '{model.names[jid]}' ({joint.shortname()}) has nq={joint.nq}, "
                    f"nv={joint.nv}; only 1-DoF revolute or prismatic joints are supported",
                )
        self.model: pin.Model = model
        self.data: pin.Data = model.createData()
        self.n: int = int(model.nv)
        self.name = name
        self._params: Mapping[str, Any] = types.MappingProxyType(dict(params or {}))
        self._frame_ids: dict[str, int] = {}
        for fid, frame in enumerate(model.frames):
            self._frame_ids.setdefault(frame.name, fid)
        if tool_frame not in self._frame_ids:
            raise RobotError("tool_frame", self._unknown_frame_message(tool_frame))
        self._tool_id = self._frame_ids[tool_frame]
        self.tool_frame = tool_frame
        self.home_configuration: Array = (
            np.zeros(self.n)
            if home_configuration is None
            else v.vector(home_configuration, self.n, "home_configuration", RobotError)
        )
        self.fingertips_tool: Array | None = (
            None
            if fingertips_tool is None
            else v.matrix(fingertips_tool, (None, 3), "fingertips_tool", RobotError)
        )
        self.T_world_base: Array = (
            np.eye(4)
            if T_world_base is None
            else v.transform(T_world_base, "T_world_base", RobotError)
        )
        # Joint frames in the order of the chain, for drawing the arm.
        self._joint_ids = list(range(1, model.njoints))
        rows, cols = np.indices((self.n, self.n))
        # flat (row-major) index of the upper-triangle entry (min(i, j), max(i, j))
        self._symmetric_flat = np.minimum(rows, cols) * self.n + np.maximum(rows, cols)

    # ------------------------------------------------------------------ builders

    @classmethod
    def from_screws(
        cls,
        omegas: Any,
        points: Any,
        home_pose: Any,
        inertias: Sequence[Any],
        *,
        joint_types: Sequence[str] | None = None,
        joint_names: Sequence[str] | None = None,
        joint_limits: tuple[Any, Any] | None = None,
        velocity_limits: Any = None,
        torque_limits: Any = None,
        extra_frames: Mapping[str, tuple[int, Any]] | None = None,
        gravity: Any = _DEFAULT_GRAVITY,
        params: Mapping[str, Any] | None = None,
        name: str = "screw_robot",
        home_configuration: Any = None,
        fingertips_tool: Any = None,
    ) -> Robot:
        """Build a serial robot from its product-of-exponentials description (Satici eq. (4)).

        Args:
            omegas: joint axes ``w_i`` in the base frame at ``q = 0``, shape (n, 3), unit norm.
                For a prismatic joint, the unit direction of travel.
            points: a point ``q_i`` on each axis in the base frame at ``q = 0``, shape (n, 3)
                [m]. For a prismatic joint it only places the joint frame (for drawing).
            home_pose: the tool pose ``g_st(0)``, shape (4, 4).
            inertias: per link ``i`` (the body moved by joint ``i``): a :class:`LinkInertia`,
                a ``(mass [kg], com (3,) [m], inertia (3, 3) [kg m^2])`` triple in base
                coordinates at ``q = 0`` (inertia about the centre of mass, base axes), or
                ``None`` for a massless link.
            joint_types: ``"revolute"`` (default) or ``"prismatic"`` per joint.
            joint_names: names of the joints (default ``joint1..jointn``).
            joint_limits: ``(lower, upper)`` position limits, each shape (n,) [rad or m];
                default unlimited (``-inf``, ``inf``).
            velocity_limits: largest joint speed per joint, shape (n,) [rad/s or m/s], > 0;
                default unlimited (``inf``).
            torque_limits: largest joint torque per joint, shape (n,) [N m or N], > 0;
                default unlimited (``inf``).
            extra_frames: more operational frames, ``name -> (k, T)``: rigidly attached to
                the body moved by joint ``k`` (1..n; 0 = the base), with pose ``T`` (4, 4)
                in the base frame at ``q = 0``.
            gravity: gravity acceleration in the base frame, shape (3,) [m/s^2].
            params: documented model parameters exposed read-only as :attr:`params`.
            name: a label.
            home_configuration: the home ``q``, shape (n,) (default zeros; see :class:`Robot`).
            fingertips_tool: the hand's fingertips in the tool frame, shape (k, 3) [m], or None.

        Returns:
            A robot with frames ``joint{i}`` (or the given names), ``link{i}`` and ``tool``.

        Raises:
            RobotError: naming the offending field (shapes, non-unit axis, mass <= 0,
                inertia not SPD, non-rigid home pose, unknown joint type, limits).
        """
        W, P, g0 = _screw_geometry(omegas, points, home_pose)
        n = W.shape[0]
        links = _link_inertias(inertias, n)
        types_ = _joint_types(joint_types, n)
        names = _joint_names(joint_names, n)
        lower, upper = _position_limits(joint_limits, n)
        speed_max = _rate_limits(velocity_limits, n, "velocity_limits")
        torque_max = _rate_limits(torque_limits, n, "torque_limits")
        grav = v.vector(gravity, 3, "gravity", RobotError)
        model = pin.Model()
        model.name = name
        model.gravity = pin.Motion(grav, np.zeros(3))
        joint_poses, last_frame = _add_screw_chain(
            model, W, P, links, types_, names, (lower, upper, speed_max, torque_max)
        )
        tool = pin.Frame(
            "tool",
            n,
            last_frame,
            _se3(np.linalg.solve(joint_poses[n], g0)),
            pin.OP_FRAME,
        )
        model.addFrame(tool)
        _add_extra_frames(model, extra_frames or {}, joint_poses)
        return cls(
            model,
            tool_frame="tool",
            params=params,
            name=name,
            home_configuration=home_configuration,
            fingertips_tool=fingertips_tool,
        )

    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        tool_frame: str,
        *,
        gravity: Any = _DEFAULT_GRAVITY,
        params: Mapping[str, Any] | None = None,
    ) -> Robot:
        """Load a serial robot from a URDF file (fixed base).

        Args:
            path: the ``.urdf`` file.
            tool_frame: name of the URDF link (or joint) whose frame is the tool ``t``; an
                operational frame ``"tool"`` is added at the same place unless it is already
                called ``"tool"``.
            gravity: gravity in the base frame, shape (3,) [m/s^2].
            params: documented parameters exposed as :attr:`params`.

        Raises:
            RobotError: ``path`` missing or unparsable; ``tool_frame`` unknown (the message
                lists the available frames); joints that are not 1-DoF.
        """
        file = Path(path)
        if not file.is_file():
            raise RobotError("path", f"URDF file '{file}' does not exist")
        if not isinstance(tool_frame, str):
            raise RobotError("tool_frame", f"must be a frame name, got {type(tool_frame).__name__}")
        grav = v.vector(gravity, 3, "gravity", RobotError)
        try:
            model = pin.buildModelFromUrdf(str(file))
        except (RuntimeError, ValueError) as err:
            raise RobotError("path", f"cannot parse URDF '{file}': {err}") from err
        model.gravity = pin.Motion(grav, np.zeros(3))
        if not model.existFrame(tool_frame):
            names = [f.name for f in model.frames]
            raise RobotError(
                "tool_frame", f"frame '{tool_frame}' does not exist; available frames: {names}"
            )
        if tool_frame != "tool" and model.existFrame("tool"):
            raise RobotError(
                "tool_frame", "the URDF already has a frame named 'tool'; pass tool_frame='tool'"
            )
        if tool_frame != "tool":
            src = model.frames[model.getFrameId(tool_frame)]
            model.addFrame(
                pin.Frame(
                    "tool",
                    src.parentJoint,
                    model.getFrameId(tool_frame),
                    src.placement,
                    pin.OP_FRAME,
                )
            )
        return cls(model, tool_frame="tool", params=params, name=model.name or file.stem)

    def with_gravity(self, gravity: Any) -> Robot:
        """A copy of this robot with another gravity vector (e.g. zeros for energy tests).

        Args:
            gravity: gravity acceleration in the base frame, shape (3,) [m/s^2].
        """
        grav = v.vector(gravity, 3, "gravity", RobotError)
        model = self.model.copy()
        model.gravity = pin.Motion(grav, np.zeros(3))
        return Robot(
            model,
            tool_frame=self.tool_frame,
            params=self._params,
            name=self.name,
            home_configuration=self.home_configuration,
            fingertips_tool=self.fingertips_tool,
            T_world_base=self.T_world_base,
        )

    # ------------------------------------------------------------------ descriptors

    @property
    def params(self) -> Mapping[str, Any]:
        """Documented model parameters (read-only mapping; catalog robots state their sources)."""
        return self._params

    @property
    def frame_names(self) -> list[str]:
        """Names of all frames, in model order (``"universe"``, joints, links, ``"tool"``...)."""
        return list(self._frame_ids)

    @property
    def joint_names(self) -> list[str]:
        """Names of the joints in the order of ``q``."""
        return [self.model.names[j] for j in self._joint_ids]

    @property
    def gravity_vector(self) -> Array:
        """Gravity acceleration in the base frame, shape (3,) [m/s^2]."""
        return np.array(self.model.gravity.linear, dtype=float)

    @property
    def velocity_limits(self) -> Array:
        """Largest joint speeds, shape (n,) [rad/s or m/s] (inf: none; a URDF's ``velocity``)."""
        return _positive_or_inf(self.model.velocityLimit)

    @property
    def torque_limits(self) -> Array:
        """Largest joint torques, shape (n,) [N m or N] (inf: none; a URDF's ``effort``)."""
        return _positive_or_inf(self.model.effortLimit)

    @property
    def joint_limits(self) -> tuple[Array, Array]:
        """``(lower, upper)`` joint position limits, each shape (n,) [rad or m] (+-inf: none)."""
        return (
            np.array(self.model.lowerPositionLimit, dtype=float),
            np.array(self.model.upperPositionLimit, dtype=float),
        )

    @property
    def position_limits(self) -> tuple[Array, Array]:
        """The same as :attr:`joint_limits`, named beside :attr:`velocity_limits` and
        :attr:`torque_limits`."""
        return self.joint_limits

    @property
    def tool_frame_id(self) -> int:
        """Pinocchio index of the tool frame (for the ``*_unchecked`` hot-loop functions)."""
        return self._tool_id

    @cached_property
    def chain(self) -> Chain:
        """The model as the arrays of the compiled kernels of :mod:`tosscatch.robots.chain`,
        tool at :attr:`tool_frame_id` (read off the model once, on first use)."""
        return chain_of(self.model, self._tool_id)

    @property
    def screws(self) -> Array:
        """Spatial screw axes ``xi_i = [-w_i x q_i; w_i]`` at ``q = 0``, shape (n, 6).

        Read off the model as the columns of the spatial (``WORLD``) Jacobian at ``q = 0``,
        so it holds for robots loaded from URDF too (prismatic joints give ``[v_i; 0]``).
        """
        pin.computeJointJacobians(self.model, self.data, np.zeros(self.n))
        return np.array(self.data.J.T)  # column i: joint i's spatial axis in the base frame

    @property
    def home_pose(self) -> Array:
        """Tool pose at ``q = 0``, ``g_st(0)``, shape (4, 4)."""
        return self.fk(np.zeros(self.n))

    # ------------------------------------------------------------------ validation

    def _unknown_frame_message(self, frame: str) -> str:
        return f"frame '{frame}' does not exist; available frames: {list(self._frame_ids)}"

    def frame_id(self, frame: str) -> int:
        """Pinocchio index of a named frame.

        Raises:
            RobotError: unknown name (the message lists the available frames).
        """
        try:
            return self._frame_ids[frame]
        except (KeyError, TypeError):
            raise RobotError("frame", self._unknown_frame_message(str(frame))) from None

    def _symmetric_from_upper(self, upper: Array) -> Array:
        """A fresh symmetric copy of a matrix of which Pinocchio filled the upper triangle only
        (``crba``, ``computeMinverse``)."""
        return upper.take(self._symmetric_flat)  # one gather: entry (i, j) from (i, j) or (j, i)

    def _q(self, q: Any, field: str = "q") -> Array:
        return v.vector(q, self.n, field, RobotError)

    def _q_fast(self, q: Any, field: str) -> Array:
        """Cheap check for hot loops: a finite float64 (n,) array passes through uncopied."""
        if (
            isinstance(q, np.ndarray)
            and q.dtype == np.float64
            and q.shape == (self.n,)
            and np.isfinite(q).all()
        ):
            return q
        return v.vector(q, self.n, field, RobotError)  # raises with the field name, or converts

    # ------------------------------------------------------------------ kinematics

    def fk(self, q: Any, frame: str = "tool") -> Array:
        """Pose of ``frame`` in the base frame, ``g_st(q)`` for the tool, shape (4, 4).

        Args:
            q: joint positions, shape (n,) [rad or m].
            frame: a name from :attr:`frame_names`.
        """
        fid = self.frame_id(frame)
        qv = self._q(q)
        pin.forwardKinematics(self.model, self.data, qv)
        return np.array(pin.updateFramePlacement(self.model, self.data, fid).homogeneous)

    def joint_origins_world(self, q: Any) -> Array:
        """Base origin, every joint origin, and the tool origin, shape (n + 2, 3) [m].

        A polyline for drawing the arm (coincident joints, as in a spherical shoulder, repeat
        the same point).
        """
        qv = self._q(q)
        pin.forwardKinematics(self.model, self.data, qv)
        tool = pin.updateFramePlacement(self.model, self.data, self._tool_id).translation
        pts = [np.zeros(3)] + [self.data.oMi[j].translation for j in self._joint_ids] + [tool]
        return np.array(pts, dtype=float)

    def body_jacobian(self, q: Any, frame: str = "tool") -> Array:
        """Body Jacobian of ``frame``: ``V^b = J qdot``, shape (6, n), rows ``[v; w]``.

        Murray-Li-Sastry's body manipulator Jacobian (Satici Sec. III); Pinocchio ``LOCAL``.
        """
        fid = self.frame_id(frame)
        qv = self._q(q)
        return np.array(pin.computeFrameJacobian(self.model, self.data, qv, fid, _LOCAL))

    def spatial_jacobian(self, q: Any, frame: str = "tool") -> Array:
        """Spatial Jacobian: ``V^s = J^s qdot`` (``V^s = Ad_g V^b``), shape (6, n).

        Independent of ``frame`` for a rigid attachment; the argument selects the chain.
        """
        fid = self.frame_id(frame)
        qv = self._q(q)
        return np.array(pin.computeFrameJacobian(self.model, self.data, qv, fid, _WORLD))

    def world_aligned_jacobian(self, q: Any, frame: str = "tool") -> Array:
        """Jacobian of ``frame`` in world-aligned axes, shape (6, n), rows ``[v; w]``.

        ``v`` is the velocity of the frame's origin and ``w`` its angular velocity, both in
        base (world) coordinates: Pinocchio's ``LOCAL_WORLD_ALIGNED``, the Jacobian mink and
        pink use. It equals ``blockdiag(R, R) J_body`` with ``R`` the frame's rotation.
        """
        fid = self.frame_id(frame)
        qv = self._q(q)
        return np.array(pin.computeFrameJacobian(self.model, self.data, qv, fid, _WORLD_ALIGNED))

    def body_jacobian_dot(self, q: Any, qdot: Any, frame: str = "tool") -> Array:
        """Time derivative of :meth:`body_jacobian` along ``qdot``, shape (6, n).

        ``d/dt J_body(q(t))`` with ``q_dot = qdot``; it gives the body acceleration
        ``Vdot^b = J qddot + Jdot qdot``.
        """
        fid = self.frame_id(frame)
        qv = self._q(q)
        dq = self._q(qdot, "qdot")
        pin.computeJointJacobiansTimeVariation(self.model, self.data, qv, dq)
        pin.updateFramePlacement(self.model, self.data, fid)
        return np.array(pin.getFrameJacobianTimeVariation(self.model, self.data, fid, _LOCAL))

    # ------------------------------------------------------------------ dynamics

    def mass_matrix(self, q: Any) -> Array:
        """Joint-space mass matrix ``M_r(q)`` (Satici eq. (8)), symmetric, shape (n, n)."""
        qv = self._q(q)
        return self._symmetric_from_upper(pin.crba(self.model, self.data, qv, pin.Convention.WORLD))

    def coriolis_matrix(self, q: Any, qdot: Any) -> Array:
        """Coriolis matrix ``C_r(q, qdot)`` with ``Mdot - 2 C`` skew-symmetric, shape (n, n)."""
        qv = self._q(q)
        dq = self._q(qdot, "qdot")
        return np.array(pin.computeCoriolisMatrix(self.model, self.data, qv, dq))

    def gravity(self, q: Any) -> Array:
        """Generalised gravity ``N(q) = dU/dq``, shape (n,) [N m or N]."""
        qv = self._q(q)
        return np.array(pin.computeGeneralizedGravity(self.model, self.data, qv))

    def inverse_dynamics(self, q: Any, qdot: Any, qddot: Any) -> Array:
        """Joint torques ``tau = M qddot + C qdot + N``, shape (n,) (RNEA)."""
        qv = self._q(q)
        dq = self._q(qdot, "qdot")
        ddq = self._q(qddot, "qddot")
        return np.array(pin.rnea(self.model, self.data, qv, dq, ddq))

    def forward_dynamics(self, q: Any, qdot: Any, tau: Any) -> Array:
        """Joint accelerations ``qddot = M^-1 (tau - C qdot - N)``, shape (n,) (ABA).

        Raises:
            RobotError: ``tau`` when the mass matrix is singular (a robot with massless
                virtual joints has no forward dynamics).
        """
        qv = self._q(q)
        dq = self._q(qdot, "qdot")
        tv = self._q(tau, "tau")
        ddq = np.array(pin.aba(self.model, self.data, qv, dq, tv))
        if not np.all(np.isfinite(ddq)):
            raise RobotError(
                "tau",
                "forward dynamics undefined: the mass matrix is singular "
                "(massless joints have no inertia to accelerate)",
            )
        return ddq

    def kinetic_energy(self, q: Any, qdot: Any) -> float:
        """``T = 1/2 qdot^T M(q) qdot`` [J]."""
        qv = self._q(q)
        dq = self._q(qdot, "qdot")
        return float(pin.computeKineticEnergy(self.model, self.data, qv, dq))

    def potential_energy(self, q: Any) -> float:
        """Gravitational potential ``U(q) = -sum_i m_i g . c_i(q)`` [J] (``N = dU/dq``)."""
        qv = self._q(q)
        return float(pin.computePotentialEnergy(self.model, self.data, qv))

    def dynamics_terms(self, q: Any, qdot: Any) -> DynamicsTerms:
        """``g_st``, ``J_body``, ``Jdot_body``, ``M``, ``C``, ``N`` at one state, for the tool.

        Validates ``q`` and ``qdot`` (shape and finiteness) and calls
        :meth:`dynamics_terms_unchecked`.
        """
        n = self.n
        if (  # the common case in one test: float64 (n,) arrays, finite. The sum is of
            # Python floats, which never warn (NumPy's sum warns on inf - inf); one that
            # overflows, beyond 1e307, only sends finite input down the full check below.
            type(q) is np.ndarray
            and type(qdot) is np.ndarray
            and q.dtype == np.float64
            and qdot.dtype == np.float64
            and q.shape == (n,)
            and qdot.shape == (n,)
            and math.isfinite(sum(q.tolist()) + sum(qdot.tolist()))
        ):
            return self.dynamics_terms_unchecked(q, qdot)
        return self.dynamics_terms_unchecked(self._q_fast(q, "q"), self._q_fast(qdot, "qdot"))

    def dynamics_terms_unchecked(self, q: Array, qdot: Array) -> DynamicsTerms:
        """Fast path of :meth:`dynamics_terms`: no input checks.

        For internal hot loops only: ``q`` and ``qdot`` must already be finite float64
        arrays of shape (n,). Three Pinocchio passes (CRBA, generalised gravity, the Coriolis
        matrix, which also leaves the joint Jacobians and their time variation in ``data``),
        then three cheap frame read-outs.
        """
        model, data, fid = self.model, self.data, self._tool_id
        M = self._symmetric_from_upper(pin.crba(model, data, q, pin.Convention.WORLD))
        N = pin.computeGeneralizedGravity(model, data, q).copy()
        # Last: computeCoriolisMatrix also leaves the kinematics, data.J and data.dJ for (q, qdot).
        C = pin.computeCoriolisMatrix(model, data, q, qdot).copy()
        g_st = pin.updateFramePlacement(model, data, fid).homogeneous
        J = pin.getFrameJacobian(model, data, fid, _LOCAL)
        Jdot = pin.getFrameJacobianTimeVariation(model, data, fid, _LOCAL)
        return DynamicsTerms(g_st, J, Jdot, M, C, N)  # positional: the fields' order

    def kinematics_unchecked(self, q: Array) -> tuple[Array, Array]:
        """``(g_st, J_body)`` of the tool without input checks (hot loops; ``q`` a finite
        float64 (n,) array): fresh arrays, bit for bit :meth:`fk` and :meth:`body_jacobian`."""
        model, data, fid = self.model, self.data, self._tool_id
        pin.forwardKinematics(model, data, q)
        g_st = np.array(pin.updateFramePlacement(model, data, fid).homogeneous)
        return g_st, pin.computeFrameJacobian(model, data, q, fid, _LOCAL)

    def body_jacobian_dot_unchecked(self, q: Array, qdot: Array) -> Array:
        """:meth:`body_jacobian_dot` of the tool without input checks (hot loops)."""
        model, data, fid = self.model, self.data, self._tool_id
        pin.computeJointJacobiansTimeVariation(model, data, q, qdot)
        pin.updateFramePlacement(model, data, fid)
        return pin.getFrameJacobianTimeVariation(model, data, fid, _LOCAL)

    def inverse_dynamics_unchecked(self, q: Array, qdot: Array, qddot: Array) -> Array:
        """:meth:`inverse_dynamics` (RNEA) without input checks (hot loops), a fresh array."""
        return np.array(pin.rnea(self.model, self.data, q, qdot, qddot))

    def __repr__(self) -> str:
        return f"Robot(name={self.name!r}, n={self.n}, frames={len(self._frame_ids)})"
