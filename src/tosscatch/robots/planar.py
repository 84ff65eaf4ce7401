"""The vertically mounted planar 2R robot of Schill and Buss (Table I), optionally augmented.

Geometry and coordinates
------------------------
The paper's plane ``(x1, x2)`` (``x1`` horizontal, ``x2`` up) is mapped onto Pinocchio's world
``x-z`` plane with ``y = 0``: ``x1 -> world x``, ``x2 -> world z``; gravity is
``(0, 0, -9.81)`` m/s^2. Joint angles are measured counter-clockwise from the ``x1`` axis
(``q1`` absolute for link 1, ``q2`` relative to link 1), so both revolute axes point along
world ``-y`` (a rotation about ``-y`` by ``+q`` turns ``x`` towards ``z``).

Table I values (Schill and Buss): ``l1 = l2 = 0.32`` m, centres of mass ``a1 = 0.216`` m and
``a2 = 0.154`` m from the proximal joint along the link, ``m1 = 2.3`` kg, ``m2 = 1.3`` kg,
inertias about the centres of mass (about the joint-axis direction) ``I1 = 0.0333`` and
``I2 = 0.0215`` kg m^2, ``g = 9.81`` m/s^2.

Assumption (not in the paper, irrelevant to planar motion): the out-of-plane inertia of each
link is ``diag(I/100, I, I)`` in link axes (x along the link, y the joint axis, z in the
plane), a slender rod that satisfies the triangle inequalities.

The virtual nonprehensile joint (Schill Sec. II-A)
---------------------------------------------------
With ``virtual_joint=True`` a massless prismatic joint ``q3`` is appended at the end of link 2
and slides along the link-2 direction (the paddle), with range ``[0, q3_max]`` (Table I,
``Q3 bar`` in {1.5, 5.0} cm, the exploitable end-effector length). The frame ``"tool"`` is
the contact point ``p(q) = p_2R(q1, q2) + q3 * u(q1 + q2)``, ``u`` the unit link-2 direction;
``"paddle_base"`` is the end of link 2 (``q3 = 0``).
Because the joint is massless, :meth:`~tosscatch.robots.Robot.mass_matrix` is 3x3 with a
zero third row and column, its upper-left 2x2 block (and the first two entries of ``C`` and
``N``) are exactly those of the two actuated joints (Schill eq. (2)), and
:meth:`~tosscatch.robots.Robot.forward_dynamics` raises (the virtual joint has no
dynamics). Use ``robot.mass_matrix(q)[:2, :2]`` etc., or the 2-DoF model ``planar_2r()``.

The closed-form helpers :func:`planar_2r_position`, :func:`planar_2r_jacobian` and
:func:`planar_2r_jacobian_dot` give the augmented task map of Schill eq. (4) in the paper's
``(x1, x2)`` coordinates for ``q`` of length 2 or 3 (vectorised numpy, no Pinocchio).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tosscatch import _validate as v
from tosscatch._validate import Array
from tosscatch.errors import RobotError
from tosscatch.robots.robot import LinkInertia, Robot

__all__ = [
    "TABLE_I",
    "planar_2r",
    "planar_2r_jacobian",
    "planar_2r_jacobian_dot",
    "planar_2r_position",
]

#: Schill and Buss, Table I (SI units), plus the default virtual-joint range of case "a".
TABLE_I: dict[str, float] = {
    "l1": 0.32,  # [m] link 1 length
    "l2": 0.32,  # [m] link 2 length
    "a1": 0.216,  # [m] centre of mass of link 1 from joint 1
    "a2": 0.154,  # [m] centre of mass of link 2 from joint 2
    "m1": 2.3,  # [kg]
    "m2": 1.3,  # [kg]
    "I1": 0.0333,  # [kg m^2] about the centre of mass
    "I2": 0.0215,  # [kg m^2] about the centre of mass
    "g": 9.81,  # [m/s^2]
}

_AXIS = np.array([0.0, -1.0, 0.0])  # joint axes: world -y, so +q turns x1 towards x2


def _link_inertia(mass: float, com_x: float, I_c: float) -> LinkInertia:
    # Link along world x at q = 0: x along the link, y the joint axis, z in the plane.
    return LinkInertia(
        mass=mass,
        com=np.array([com_x, 0.0, 0.0]),
        inertia=np.diag([I_c / 100.0, I_c, I_c]),  # assumption: slender rod, see module doc
    )


def planar_2r(virtual_joint: bool = False, q3_max: float = 0.015) -> Robot:
    """The vertically mounted 2R arm of Schill and Buss with Table I parameters.

    Args:
        virtual_joint: append the massless prismatic joint ``q3`` along the end-effector
            (Schill Sec. II-A), so ``n = 3``.
        q3_max: exploitable end-effector length ``Q3 bar`` [m], > 0 (Table I: 0.015 or
            0.05); the range of ``q3`` is ``[0, q3_max]`` (``robot.joint_limits``).

    Returns:
        A :class:`Robot` with frames ``"tool"`` (end-effector contact point), ``"paddle_base"``
        (end of link 2) and ``"paddle_end"`` (``q3 = q3_max``, only with the virtual joint),
        ``params`` holding Table I plus ``q3_max``, ``virtual_joint`` and ``plane``.

    Raises:
        RobotError: ``q3_max`` not a positive finite number.
    """
    q3_max = v.positive(q3_max, "q3_max", RobotError)
    p = TABLE_I
    l1, l2 = p["l1"], p["l2"]
    omegas = [_AXIS, _AXIS]
    points = [np.zeros(3), np.array([l1, 0.0, 0.0])]
    inertias: list[LinkInertia | None] = [
        _link_inertia(p["m1"], p["a1"], p["I1"]),
        _link_inertia(p["m2"], l1 + p["a2"], p["I2"]),
    ]
    types = ["revolute", "revolute"]
    names = ["q1", "q2"]
    lower = [-np.inf, -np.inf]
    upper = [np.inf, np.inf]
    home = np.eye(4)
    home[:3, 3] = [l1 + l2, 0.0, 0.0]
    extra: dict[str, tuple[int, Any]] = {"paddle_base": (2, home.copy())}
    if virtual_joint:
        omegas.append(np.array([1.0, 0.0, 0.0]))  # link-2 direction at q = 0
        points.append(np.array([l1 + l2, 0.0, 0.0]))
        inertias.append(None)  # massless virtual joint
        types.append("prismatic")
        names.append("q3")
        lower.append(0.0)
        upper.append(q3_max)
        end = home.copy()
        end[0, 3] += q3_max
        extra["paddle_end"] = (2, end)
    params: dict[str, Any] = dict(p)
    params.update(q3_max=q3_max, virtual_joint=virtual_joint, plane="x1 -> world x, x2 -> world z")
    return Robot.from_screws(
        np.array(omegas),
        np.array(points),
        home,
        inertias,
        joint_types=types,
        joint_names=names,
        joint_limits=(np.array(lower), np.array(upper)),
        extra_frames=extra,
        gravity=(0.0, 0.0, -p["g"]),
        params=params,
        name="planar_2r_virtual" if virtual_joint else "planar_2r",
    )


def _planar_q(q: Any, field: str = "q") -> Array:
    arr = np.array(q, dtype=float) if not isinstance(q, np.ndarray) else q.astype(float)
    if arr.shape not in ((2,), (3,)):
        raise RobotError(field, f"must have shape (2,) or (3,), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise RobotError(field, "must be finite (no NaN or Inf)")
    return arr


def planar_2r_position(q: Any, l1: float = TABLE_I["l1"], l2: float = TABLE_I["l2"]) -> Array:
    """End-effector point in the paper's ``(x1, x2)`` plane, shape (2,) [m].

    ``x = l1 [c1, s1] + (l2 + q3) [c12, s12]`` with ``q3 = 0`` when ``q`` has length 2.

    Args:
        q: ``[q1, q2]`` [rad] or ``[q1, q2, q3]`` [rad, rad, m].
        l1, l2: link lengths [m] (Table I by default).
    """
    qv = _planar_q(q)
    r2 = l2 + (qv[2] if qv.size == 3 else 0.0)
    a1, a12 = qv[0], qv[0] + qv[1]
    return np.array(
        [l1 * np.cos(a1) + r2 * np.cos(a12), l1 * np.sin(a1) + r2 * np.sin(a12)], dtype=float
    )


def planar_2r_jacobian(q: Any, l1: float = TABLE_I["l1"], l2: float = TABLE_I["l2"]) -> Array:
    """``d x / d q`` of :func:`planar_2r_position`, shape (2, len(q)) (Schill eq. (4))."""
    qv = _planar_q(q)
    r2 = l2 + (qv[2] if qv.size == 3 else 0.0)
    s1, c1 = np.sin(qv[0]), np.cos(qv[0])
    s12, c12 = np.sin(qv[0] + qv[1]), np.cos(qv[0] + qv[1])
    J = np.array([[-l1 * s1 - r2 * s12, -r2 * s12], [l1 * c1 + r2 * c12, r2 * c12]])
    if qv.size == 3:
        J = np.column_stack((J, [c12, s12]))
    return J


def planar_2r_jacobian_dot(
    q: Any, qdot: Any, l1: float = TABLE_I["l1"], l2: float = TABLE_I["l2"]
) -> Array:
    """Time derivative of :func:`planar_2r_jacobian` along ``qdot``, shape (2, len(q)).

    So that ``xddot = J qddot + Jdot qdot``.
    """
    qv = _planar_q(q)
    dq = _planar_q(qdot, "qdot")
    if dq.shape != qv.shape:
        raise RobotError("qdot", f"must have shape {qv.shape} like q, got {dq.shape}")
    has3 = qv.size == 3
    r2 = l2 + (qv[2] if has3 else 0.0)
    r2dot = dq[2] if has3 else 0.0
    s1, c1 = np.sin(qv[0]), np.cos(qv[0])
    s12, c12 = np.sin(qv[0] + qv[1]), np.cos(qv[0] + qv[1])
    w1, w12 = dq[0], dq[0] + dq[1]
    # d/dt of each entry of planar_2r_jacobian.
    d_r2s12 = r2dot * s12 + r2 * c12 * w12
    d_r2c12 = r2dot * c12 - r2 * s12 * w12
    Jd = np.array(
        [[-l1 * c1 * w1 - d_r2s12, -d_r2s12], [-l1 * s1 * w1 + d_r2c12, d_r2c12]], dtype=float
    )
    if has3:
        Jd = np.column_stack((Jd, [-s12 * w12, c12 * w12]))
    return Jd
