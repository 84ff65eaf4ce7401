r"""The arm's serial chain as plain arrays, and compiled kernels for its dynamics terms.

Pinocchio cannot be called from numba, so a kernel that integrates the arm (the grasp DAE's
step) needs the arm's model in arrays: :func:`chain_of` reads them once off a Pinocchio
model whose joints are all 1-DoF revolute or prismatic joints in one chain (joint ``i``'s
parent is ``i - 1``), as :class:`~tosscatch.robots.Robot` holds them (locked joints and the
hand are already merged into the link inertias by the model's construction).

The kernels (``*_unchecked``: no input checks; ``q`` and ``qdot`` finite float64 (n,)
arrays) compute, in the world frame, with twists ``[v; w]``:

- forward pass: ``T_i = T_{i-1} X_i exp(S_i q_i)`` (Pinocchio's joint placement times the
  joint's motion), the joint screw ``S_i`` in world coordinates, the body velocity
  ``V_i = V_{i-1} + S_i qdot_i`` and ``Sdot_i = ad(V_i) S_i``, the world spatial inertia
  ``Y_i`` of each link;
- ``M`` by composite inertias (CRBA): ``M_ij = S_i . Yc_j S_j`` for ``i <= j``, ``Yc_j`` the
  sum of ``Y_k`` for ``k >= j``;
- the Coriolis matrix of Christoffel symbols (Pinocchio's ``computeCoriolisMatrix``;
  Echeandia and Wensing, *Numerical methods to compute the Coriolis matrix and Christoffel
  symbols for rigid-body systems*, J. Comput. Nonlinear Dyn. 2021, eq. (20)):
  ``C = sum_k J_k^T (Y_k Jdot_k + B_k J_k)`` with
  ``B_k = 1/2 (ad*(V_k) Y_k - Y_k ad(V_k) + bar(Y_k V_k))``, ``bar(h) V = ad*(V) h``. For a
  chain ``C_ij = S_i . (Yc_m Sdot_j + Bc_m S_j)``, ``m = max(i, j)``, ``Bc_m`` the sum of
  ``B_k`` for ``k >= m``; ``Mdot = C + C^T`` since ``B_k + B_k^T = Ydot_k``;
- gravity ``N_i = S_i . Yc_i a_0`` with the base's acceleration ``a_0 = [-g; 0]``;
- for a caller that needs only ``C qdot + N`` (the grasp DAE's stages):
  :func:`dynamics_bias_into`, the same ``g_st``, ``J``, ``Jdot`` and ``M`` and the bias by
  RNEA at ``qddot = 0`` (O(n) 6-vector products, where ``C`` takes O(n^2));
- the tool pose ``g_st = T_k X_tool`` (``k`` the tool frame's joint), its body Jacobian
  (Pinocchio ``LOCAL``) ``J_j = Ad_{g_st}^-1 S_j`` for ``j <= k`` and the time variation
  ``Jdot_j = Ad_{g_st}^-1 ad(V_j - V_k) S_j`` (the derivative of ``Ad_{g_st}^-1`` adds
  ``-ad(V_k)``);
- kinematics only (:func:`tool_kinematics_into`, the inverse kinematics' descent): the
  same forward pass over the tool's joints, ``g_st`` and ``J_b``;
- RNEA: ``a_i = a_{i-1} + S_i qddot_i + Sdot_i qdot_i``, ``f_i = Y_i a_i + ad*(V_i) Y_i V_i``,
  ``tau_i = S_i . sum_{k >= i} f_k`` (:func:`rnea_unchecked`; :func:`tool_velocity_into`
  then :func:`rnea_into` give ``Jdot`` and the torques at one state from one forward pass);
- the weighted minimum-norm joint velocity of a body twist, ``W^-1 J^T (J W^-1 J^T)^-1 V``
  (:func:`weighted_velocity_into`: the toss's resolved rates and the catch pose check's).

The tests compare every term with Pinocchio on every arm of the catalogue and ``C`` with
finite differences of ``M``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numba import njit

from tosscatch._gauss import solve_in_place
from tosscatch._validate import Array
from tosscatch.errors import RobotError

__all__ = [
    "Chain",
    "chain_of",
    "dynamics_bias_into",
    "dynamics_terms_into",
    "dynamics_terms_unchecked",
    "rnea_into",
    "rnea_unchecked",
    "tool_kinematics_into",
    "tool_velocity_into",
    "weighted_gram_solve",
    "weighted_velocity_into",
]

_AXIS_TOL = 1e-12  # [-] a joint's motion subspace must be a unit axis to rounding


@dataclass(frozen=True)
class Chain:
    """A serial arm as arrays (the kernels' arguments, in this order).

    Attributes:
        placements: joint ``i``'s frame in joint ``i - 1``'s at ``q_i = 0`` (joint 0: in the
            base), (n, 4, 4) [-, m].
        axes: joint axes in their own frames, unit, (n, 3).
        revolute: ``True`` for a revolute joint, ``False`` for a prismatic one, (n,).
        mass: link masses, (n,) [kg]. com: centres of mass in the joint frames, (n, 3) [m].
        inertia: rotational inertias about the centres of mass, joint-frame axes,
            (n, 3, 3) [kg m^2].
        tool: the tool frame in its joint's frame, (4, 4).
        support: number of joints that move the tool (the tool's joint is ``support - 1``;
            0: the tool is on the base).
        gravity: gravity acceleration in the base frame, (3,) [m/s^2].
    """

    placements: Array
    axes: Array
    revolute: Array
    mass: Array
    com: Array
    inertia: Array
    tool: Array
    support: int
    gravity: Array

    @property
    def n(self) -> int:
        return int(self.axes.shape[0])

    def arrays(self) -> tuple[Array, Array, Array, Array, Array, Array, Array, int, Array]:
        """The fields in the kernels' argument order."""
        return (
            self.placements, self.axes, self.revolute, self.mass, self.com, self.inertia,
            self.tool, self.support, self.gravity,
        )  # fmt: skip


def _joint_axis(model: pin.Model, jid: int) -> tuple[Array, bool]:
    """A 1-DoF joint's unit axis and kind, read off its motion subspace ``S = [v; w]``."""
    joint = model.joints[jid]
    jdata = joint.createData()
    joint.calc(jdata, np.zeros(1))
    S = np.array(jdata.S, dtype=float).reshape(6)
    v, w = S[:3], S[3:]
    for axis, other, revolute in ((w, v, True), (v, w, False)):
        if abs(np.linalg.norm(axis) - 1.0) < _AXIS_TOL and np.all(np.abs(other) < _AXIS_TOL):
            return axis.copy(), revolute
    raise RobotError(
        "model", f"joint '{model.names[jid]}' is neither a revolute nor a prismatic joint"
    )


def chain_of(model: pin.Model, tool_frame_id: int) -> Chain:
    """The chain of ``model`` with the tool at frame ``tool_frame_id`` (module docstring).

    Raises:
        RobotError: a joint whose parent is not the previous joint, or one that is neither
            revolute nor prismatic.
    """
    n = model.njoints - 1
    placements = np.empty((n, 4, 4))
    axes = np.empty((n, 3))
    revolute = np.empty(n, dtype=np.bool_)
    mass, com, inertia = np.empty(n), np.empty((n, 3)), np.empty((n, 3, 3))
    for i in range(n):
        jid = i + 1
        if model.parents[jid] != i or model.joints[jid].idx_v != i:
            raise RobotError("model", f"joint '{model.names[jid]}' does not follow joint {i}")
        placements[i] = model.jointPlacements[jid].homogeneous
        axes[i], revolute[i] = _joint_axis(model, jid)
        link = model.inertias[jid]
        mass[i], com[i], inertia[i] = link.mass, link.lever, link.inertia
    frame = model.frames[tool_frame_id]
    return Chain(
        placements, axes, revolute, mass, com, inertia,
        np.array(frame.placement.homogeneous), int(frame.parentJoint),
        np.array(model.gravity.linear, dtype=float),
    )  # fmt: skip


# ---------------------------------------------------------------------- spatial algebra


@njit(cache=True)
def _bracket_rows(X: Array, i: int, Y: Array, j: int, out: Array, k: int) -> None:
    """``out[k] = ad(X[i]) Y[j]`` (rows by index: no views)."""
    v0, v1, v2, w0, w1, w2 = X[i, 0], X[i, 1], X[i, 2], X[i, 3], X[i, 4], X[i, 5]
    u0, u1, u2, z0, z1, z2 = Y[j, 0], Y[j, 1], Y[j, 2], Y[j, 3], Y[j, 4], Y[j, 5]
    out[k, 0] = w1 * u2 - w2 * u1 + v1 * z2 - v2 * z1
    out[k, 1] = w2 * u0 - w0 * u2 + v2 * z0 - v0 * z2
    out[k, 2] = w0 * u1 - w1 * u0 + v0 * z1 - v1 * z0
    out[k, 3] = w1 * z2 - w2 * z1
    out[k, 4] = w2 * z0 - w0 * z2
    out[k, 5] = w0 * z1 - w1 * z0


@njit(cache=True)
def _dual_bracket(x: Array, h: Array, out: Array) -> None:
    """``out = ad*(x) h = [w x f; v x f + w x m]`` for ``x = [v; w]``, wrench ``h = [f; m]``
    (``ad*(x) = -ad(x)^T``)."""
    v0, v1, v2, w0, w1, w2 = x[0], x[1], x[2], x[3], x[4], x[5]
    f0, f1, f2, m0, m1, m2 = h[0], h[1], h[2], h[3], h[4], h[5]
    out[0] = w1 * f2 - w2 * f1
    out[1] = w2 * f0 - w0 * f2
    out[2] = w0 * f1 - w1 * f0
    out[3] = v1 * f2 - v2 * f1 + w1 * m2 - w2 * m1
    out[4] = v2 * f0 - v0 * f2 + w2 * m0 - w0 * m2
    out[5] = v0 * f1 - v1 * f0 + w0 * m1 - w1 * m0


@njit(cache=True)
def _world_inertia(T: Array, m: float, c: Array, I_c: Array, RI: Array, Y: Array) -> None:
    """``Y`` (6, 6): the spatial inertia ``[[m 1, -m c^], [m c^, I - m c^ c^]]`` about the
    world origin of a link with mass ``m``, centre ``c`` and inertia ``I_c`` in frame ``T``
    (``RI`` (3, 3) scratch)."""
    x = T[0, 3] + T[0, 0] * c[0] + T[0, 1] * c[1] + T[0, 2] * c[2]
    y = T[1, 3] + T[1, 0] * c[0] + T[1, 1] * c[1] + T[1, 2] * c[2]
    z = T[2, 3] + T[2, 0] * c[0] + T[2, 1] * c[1] + T[2, 2] * c[2]
    for a in range(3):
        for b in range(3):
            RI[a, b] = T[a, 0] * I_c[0, b] + T[a, 1] * I_c[1, b] + T[a, 2] * I_c[2, b]
    for a in range(3):
        for b in range(a, 3):
            Y[3 + a, 3 + b] = RI[a, 0] * T[b, 0] + RI[a, 1] * T[b, 1] + RI[a, 2] * T[b, 2]
    # - m c^ c^ = m (|c|^2 1 - c c^T)
    Y[3, 3] += m * (y * y + z * z)
    Y[4, 4] += m * (x * x + z * z)
    Y[5, 5] += m * (x * x + y * y)
    Y[3, 4] -= m * x * y
    Y[3, 5] -= m * x * z
    Y[4, 5] -= m * y * z
    Y[4, 3], Y[5, 3], Y[5, 4] = Y[3, 4], Y[3, 5], Y[4, 5]
    for a in range(3):
        for b in range(3):
            Y[a, b] = m if a == b else 0.0
    mx, my, mz = m * x, m * y, m * z
    Y[0, 3], Y[0, 4], Y[0, 5] = 0.0, mz, -my  # -m c^
    Y[1, 3], Y[1, 4], Y[1, 5] = -mz, 0.0, mx
    Y[2, 3], Y[2, 4], Y[2, 5] = my, -mx, 0.0
    for a in range(3):
        for b in range(3):
            Y[3 + a, b] = Y[b, 3 + a]


@njit(cache=True)
def _coriolis_inertia(Y: Array, V: Array, P: Array, B: Array) -> None:
    """``B += 1/2 (ad*(V) Y - Y ad(V) + bar(Y V))`` (module docstring), written as
    ``-sym(P) + bar(Y V) / 2`` with ``P = Y ad(V)`` (``ad*(V) Y = -P^T``, ``Y`` symmetric;
    ``P`` (6, 6) scratch). Row ``[y, z]`` of ``Y`` gives row ``[y x w, y x v + z x w]``."""
    v0, v1, v2, w0, w1, w2 = V[0], V[1], V[2], V[3], V[4], V[5]
    for a in range(6):
        y0, y1, y2, z0, z1, z2 = Y[a, 0], Y[a, 1], Y[a, 2], Y[a, 3], Y[a, 4], Y[a, 5]
        P[a, 0] = y1 * w2 - y2 * w1
        P[a, 1] = y2 * w0 - y0 * w2
        P[a, 2] = y0 * w1 - y1 * w0
        P[a, 3] = y1 * v2 - y2 * v1 + z1 * w2 - z2 * w1
        P[a, 4] = y2 * v0 - y0 * v2 + z2 * w0 - z0 * w2
        P[a, 5] = y0 * v1 - y1 * v0 + z0 * w1 - z1 * w0
    for a in range(6):
        for b in range(6):
            B[a, b] -= 0.5 * (P[a, b] + P[b, a])
    h0, h1, h2, h3, h4, h5 = (
        Y[0, 0] * v0 + Y[0, 4] * w1 + Y[0, 5] * w2,
        Y[1, 1] * v1 + Y[1, 3] * w0 + Y[1, 5] * w2,
        Y[2, 2] * v2 + Y[2, 3] * w0 + Y[2, 4] * w1,
        _row_dot(Y, 3, V), _row_dot(Y, 4, V), _row_dot(Y, 5, V),
    )  # fmt: skip
    # bar(h) = -[[0, f^], [f^, m^]] for h = [f; m]
    for o, p in ((0, 3), (3, 0)):
        B[o + 0, p + 1] += 0.5 * h2
        B[o + 0, p + 2] -= 0.5 * h1
        B[o + 1, p + 0] -= 0.5 * h2
        B[o + 1, p + 2] += 0.5 * h0
        B[o + 2, p + 0] += 0.5 * h1
        B[o + 2, p + 1] -= 0.5 * h0
    B[3, 4] += 0.5 * h5
    B[3, 5] -= 0.5 * h4
    B[4, 3] -= 0.5 * h5
    B[4, 5] += 0.5 * h3
    B[5, 3] += 0.5 * h4
    B[5, 4] -= 0.5 * h3


@njit(cache=True)
def _joint_motion(axes: Array, revolute: Array, q: Array, i: int, E: Array) -> None:
    """``E[0]`` (4, 4): joint ``i``'s motion ``exp(S q_i)`` in its own frame (Rodrigues)."""
    for a in range(4):
        for b in range(4):
            E[0, a, b] = 1.0 if a == b else 0.0
    x, y, z, qi = axes[i, 0], axes[i, 1], axes[i, 2], q[i]
    if not revolute[i]:
        E[0, 0, 3], E[0, 1, 3], E[0, 2, 3] = x * qi, y * qi, z * qi
        return
    s, c = np.sin(qi), np.cos(qi)
    k = 1.0 - c
    E[0, 0, 0], E[0, 0, 1], E[0, 0, 2] = c + k * x * x, k * x * y - s * z, k * x * z + s * y
    E[0, 1, 0], E[0, 1, 1], E[0, 1, 2] = k * x * y + s * z, c + k * y * y, k * y * z - s * x
    E[0, 2, 0], E[0, 2, 1], E[0, 2, 2] = k * x * z - s * y, k * y * z + s * x, c + k * z * z


@njit(cache=True)
def _matmul4(A: Array, B: Array, out: Array) -> None:
    for a in range(3):
        for b in range(4):
            out[a, b] = A[a, 0] * B[0, b] + A[a, 1] * B[1, b] + A[a, 2] * B[2, b]
        out[a, 3] += A[a, 3]
    out[3, 0], out[3, 1], out[3, 2], out[3, 3] = 0.0, 0.0, 0.0, 1.0


@njit(cache=True)
def _matmul4_at(A: Array, ia: int, B: Array, ib: int, out: Array, io: int) -> None:
    """``out[io] = A[ia] B[ib]`` of stacked (.., 4, 4) transforms, rows by index (as
    :func:`_matmul4`, without its views)."""
    for a in range(3):
        for b in range(4):
            out[io, a, b] = (
                A[ia, a, 0] * B[ib, 0, b] + A[ia, a, 1] * B[ib, 1, b] + A[ia, a, 2] * B[ib, 2, b]
            )
        out[io, a, 3] += A[ia, a, 3]
    out[io, 3, 0], out[io, 3, 1], out[io, 3, 2], out[io, 3, 3] = 0.0, 0.0, 0.0, 1.0


@njit(cache=True)
def _joint_frame(
    placements: Array, axes: Array, revolute: Array, q: Array, i: int, T: Array, S: Array,
    E: Array,
) -> None:  # fmt: skip
    """Joint ``i``'s frame ``T[i]`` (4, 4) from ``T[i - 1]`` and its world screw ``S[i]``
    (``E`` (2, 4, 4) scratch: the joint's motion, then the placement times it)."""
    _joint_motion(axes, revolute, q, i, E)
    if i == 0:
        _matmul4_at(placements, 0, E, 0, T, 0)
    else:
        _matmul4_at(placements, i, E, 0, E, 1)
        _matmul4_at(T, i - 1, E, 1, T, i)
    ax0, ax1, ax2 = axes[i, 0], axes[i, 1], axes[i, 2]
    w0 = T[i, 0, 0] * ax0 + T[i, 0, 1] * ax1 + T[i, 0, 2] * ax2
    w1 = T[i, 1, 0] * ax0 + T[i, 1, 1] * ax1 + T[i, 1, 2] * ax2
    w2 = T[i, 2, 0] * ax0 + T[i, 2, 1] * ax1 + T[i, 2, 2] * ax2
    if revolute[i]:  # [p x w; w]
        px, py, pz = T[i, 0, 3], T[i, 1, 3], T[i, 2, 3]
        S[i, 0] = py * w2 - pz * w1
        S[i, 1] = pz * w0 - px * w2
        S[i, 2] = px * w1 - py * w0
        S[i, 3], S[i, 4], S[i, 5] = w0, w1, w2
    else:  # [w; 0]
        S[i, 0], S[i, 1], S[i, 2] = w0, w1, w2
        S[i, 3], S[i, 4], S[i, 5] = 0.0, 0.0, 0.0


@njit(cache=True)
def _forward(
    placements: Array, axes: Array, revolute: Array, q: Array, qdot: Array,
    T: Array, S: Array, V: Array, Sdot: Array,
) -> None:  # fmt: skip
    """Joint frames ``T`` (n, 4, 4), world screws ``S``, velocities ``V``, ``Sdot`` (n, 6)."""
    n = q.shape[0]
    E = np.empty((2, 4, 4))
    for i in range(n):
        _joint_frame(placements, axes, revolute, q, i, T, S, E)
        for r in range(6):
            V[i, r] = (V[i - 1, r] if i > 0 else 0.0) + S[i, r] * qdot[i]
        _bracket_rows(V, i, S, i, Sdot, i)


@njit(cache=True)
def _to_body(g: Array, X: Array, i: int, out: Array, col: int) -> None:
    """Column ``col`` of ``out`` = ``Ad_g^-1 X[i]``: ``[R^T (v - p x w); R^T w]``."""
    w0, w1, w2 = X[i, 3], X[i, 4], X[i, 5]
    v0 = X[i, 0] - (g[1, 3] * w2 - g[2, 3] * w1)
    v1 = X[i, 1] - (g[2, 3] * w0 - g[0, 3] * w2)
    v2 = X[i, 2] - (g[0, 3] * w1 - g[1, 3] * w0)
    for r in range(3):
        out[r, col] = g[0, r] * v0 + g[1, r] * v1 + g[2, r] * v2
        out[3 + r, col] = g[0, r] * w0 + g[1, r] * w1 + g[2, r] * w2


@njit(cache=True)
def _tool_terms(
    T: Array, S: Array, V: Array, tool: Array, support: int,
    g_st: Array, J: Array, Jdot: Array,
) -> None:  # fmt: skip
    """``g_st``, ``J_body`` and ``Jdot_body`` of the tool (module docstring)."""
    n = S.shape[0]
    if support > 0:
        _matmul4(T[support - 1], tool, g_st)
    else:
        g_st[:, :] = tool
    buf = np.empty((2, 6))  # V_j - V_tool, then its bracket with S_j
    for j in range(n):
        if j >= support:
            for r in range(6):
                J[r, j] = 0.0
                Jdot[r, j] = 0.0
            continue
        _to_body(g_st, S, j, J, j)
        for r in range(6):
            buf[0, r] = V[j, r] - V[support - 1, r]
        _bracket_rows(buf, 0, S, j, buf, 1)
        _to_body(g_st, buf, 1, Jdot, j)


@njit(cache=True)
def tool_kinematics_into(
    placements: Array, axes: Array, revolute: Array, tool: Array, support: int, q: Array,
    T: Array, S: Array, E: Array, g_st: Array, J: Array,
) -> None:  # fmt: skip
    """Fill the tool pose ``g_st`` (4, 4) and its body Jacobian ``J`` (6, n) (Pinocchio
    ``LOCAL``) at ``q``: the forward pass of the joints that move the tool, no velocities
    (scratch: ``T`` (n, 4, 4), ``S`` (n, 6), ``E`` (2, 4, 4), reused by a caller's loop)."""
    n = q.shape[0]
    for i in range(support):
        _joint_frame(placements, axes, revolute, q, i, T, S, E)
    if support > 0:
        _matmul4(T[support - 1], tool, g_st)
    else:
        g_st[:, :] = tool
    for j in range(n):
        if j < support:
            _to_body(g_st, S, j, J, j)
        else:
            for r in range(6):
                J[r, j] = 0.0


@njit(cache=True)
def tool_velocity_into(
    placements: Array, axes: Array, revolute: Array, tool: Array, support: int, q: Array,
    qdot: Array, T: Array, S: Array, V: Array, Sdot: Array, g_st: Array, J: Array,
    Jdot: Array,
) -> None:  # fmt: skip
    """Fill ``g_st`` (4, 4), ``J`` and ``Jdot`` (6, n) (Pinocchio ``LOCAL``) at
    ``(q, qdot)``, and leave the forward pass in ``T`` (n, 4, 4), ``S``, ``V``, ``Sdot``
    (n, 6) for :func:`rnea_into` at the same state."""
    _forward(placements, axes, revolute, q, qdot, T, S, V, Sdot)
    _tool_terms(T, S, V, tool, support, g_st, J, Jdot)


# Rows are addressed by index, not by views: a view in a loop costs a reference count.


@njit(cache=True)
def _row_dot(A: Array, i: int, x: Array) -> float:
    """``A[i] . x`` for 6-vectors."""
    return (
        A[i, 0] * x[0] + A[i, 1] * x[1] + A[i, 2] * x[2]
        + A[i, 3] * x[3] + A[i, 4] * x[4] + A[i, 5] * x[5]
    )  # fmt: skip


@njit(cache=True)
def _rows_dot(A: Array, i: int, B: Array, j: int) -> float:
    """``A[i] . B[j]`` for 6-vectors."""
    return (
        A[i, 0] * B[j, 0] + A[i, 1] * B[j, 1] + A[i, 2] * B[j, 2]
        + A[i, 3] * B[j, 3] + A[i, 4] * B[j, 4] + A[i, 5] * B[j, 5]
    )  # fmt: skip


@njit(cache=True)
def _mat_row(A: Array, X: Array, j: int, out: Array) -> None:
    """``out = A X[j]`` for a (6, 6) ``A``."""
    for r in range(6):
        out[r] = _rows_dot(A, r, X, j)


@njit(cache=True)
def _composite_column(Yc: Array, Y: Array, S: Array, m: int, u: Array, M: Array) -> None:
    """Link ``m``'s world inertia ``Y`` added to the composite ``Yc`` (links ``m .. n-1``),
    ``u = Yc S_m``, and ``M_im = M_mi = S_i . u`` for ``i <= m``: one step of the composite
    inertias' backward pass, shared by every routine that fills ``M``."""
    for a in range(6):
        for b in range(6):
            Yc[a, b] += Y[a, b]
    _mat_row(Yc, S, m, u)
    for i in range(m + 1):
        M[i, m] = _row_dot(S, i, u)
        M[m, i] = M[i, m]


@njit(cache=True)
def _joint_space(
    T: Array, S: Array, V: Array, Sdot: Array, mass: Array, com: Array, inertia: Array,
    gravity: Array, M: Array, C: Array, N: Array,
) -> None:  # fmt: skip
    """``M``, ``C`` and ``N`` by composite inertias (module docstring), last joint first."""
    n = S.shape[0]
    mats = np.zeros((4, 6, 6))
    Yc, Bc, Y, P = mats[0], mats[1], mats[2], mats[3]
    RI = np.empty((3, 3))
    vecs = np.zeros((5, 6))
    a0, u, w, F, tmp = vecs[0], vecs[1], vecs[2], vecs[3], vecs[4]  # u = Yc_m S_m, w = Bc_m^T S_m
    a0[0], a0[1], a0[2] = -gravity[0], -gravity[1], -gravity[2]
    for m in range(n - 1, -1, -1):
        _world_inertia(T[m], mass[m], com[m], inertia[m], RI, Y)
        _composite_column(Yc, Y, S, m, u, M)
        _coriolis_inertia(Y, V[m], P, Bc)
        _mat_row(Yc, Sdot, m, F)
        _mat_row(Bc, S, m, tmp)
        for r in range(6):
            F[r] += tmp[r]
            w[r] = Bc[0, r] * S[m, 0] + Bc[1, r] * S[m, 1] + Bc[2, r] * S[m, 2]
            w[r] += Bc[3, r] * S[m, 3] + Bc[4, r] * S[m, 4] + Bc[5, r] * S[m, 5]
        for i in range(m + 1):
            C[i, m] = _row_dot(S, i, F)
        for j in range(m):
            C[m, j] = _row_dot(Sdot, j, u) + _row_dot(S, j, w)
        N[m] = u[0] * a0[0] + u[1] * a0[1] + u[2] * a0[2]  # S_m . Yc a0 = Yc S_m . a0


@njit(cache=True)
def dynamics_terms_into(
    placements: Array, axes: Array, revolute: Array, mass: Array, com: Array,
    inertia: Array, tool: Array, support: int, gravity: Array, q: Array, qdot: Array,
    g_st: Array, J: Array, Jdot: Array, M: Array, C: Array, N: Array,
) -> None:  # fmt: skip
    """Fill ``g_st`` (4, 4), ``J`` and ``Jdot`` (6, n), ``M`` and ``C`` (n, n), ``N`` (n,)
    at ``(q, qdot)`` (the fields of :class:`~tosscatch.robots.DynamicsTerms`), in one pass."""
    n = q.shape[0]
    T = np.empty((n, 4, 4))
    SV = np.empty((3, n, 6))
    S, V, Sdot = SV[0], SV[1], SV[2]
    _forward(placements, axes, revolute, q, qdot, T, S, V, Sdot)
    _tool_terms(T, S, V, tool, support, g_st, J, Jdot)
    _joint_space(T, S, V, Sdot, mass, com, inertia, gravity, M, C, N)


@njit(cache=True)
def _mass_and_bias(
    T: Array, S: Array, V: Array, Sdot: Array, mass: Array, com: Array, inertia: Array,
    gravity: Array, qdot: Array, M: Array, bias: Array, acc: Array, Y6: Array, v6: Array,
) -> None:  # fmt: skip
    """``M`` by composite inertias as :func:`_joint_space` (the same sums in the same order)
    and ``bias = C qdot + N`` by RNEA at ``qddot = 0`` (:func:`rnea_into`'s recursion), one
    backward pass sharing each link's ``Y_i`` (scratch: ``acc`` (n, 6), ``Y6`` (3, 6, 6),
    ``v6`` (4, 6))."""
    n = S.shape[0]
    for r in range(6):  # acc_i = a_0 + sum_{k <= i} Sdot_k qdot_k
        acc[0, r] = (-gravity[r] if r < 3 else 0.0) + Sdot[0, r] * qdot[0]
    for i in range(1, n):
        for r in range(6):
            acc[i, r] = acc[i - 1, r] + Sdot[i, r] * qdot[i]
    Yc, Y, RI = Y6[0], Y6[1], Y6[2]
    u, h, fv, total = v6[0], v6[1], v6[2], v6[3]
    for a in range(6):
        total[a] = 0.0
        for b in range(6):
            Yc[a, b] = 0.0
    for m in range(n - 1, -1, -1):
        _world_inertia(T[m], mass[m], com[m], inertia[m], RI, Y)
        _mat_row(Y, V, m, h)  # f_m = Y_m acc_m + ad*(V_m) Y_m V_m
        _dual_bracket(V[m], h, fv)
        for r in range(6):
            total[r] += _rows_dot(Y, r, acc, m) + fv[r]
        bias[m] = _row_dot(S, m, total)
        _composite_column(Yc, Y, S, m, u, M)


@njit(cache=True)
def dynamics_bias_into(
    placements: Array, axes: Array, revolute: Array, mass: Array, com: Array,
    inertia: Array, tool: Array, support: int, gravity: Array, q: Array, qdot: Array,
    g_st: Array, J: Array, Jdot: Array, M: Array, bias: Array, T: Array, SV: Array,
    Y6: Array, v6: Array,
) -> None:  # fmt: skip
    """Fill ``g_st``, ``J``, ``Jdot`` and ``M`` as :func:`dynamics_terms_into` does (to the
    bit) and the bias ``C qdot + N`` (n,) by RNEA instead of ``C``: O(n) 6-vector products
    where ``C`` takes O(n^2), for a caller that needs only ``C qdot`` (the grasp DAE's
    stages). Scratch: ``T`` (n, 4, 4), ``SV`` (4, n, 6), ``Y6`` (3, 6, 6), ``v6`` (4, 6)."""
    S, V, Sdot, acc = SV[0], SV[1], SV[2], SV[3]
    _forward(placements, axes, revolute, q, qdot, T, S, V, Sdot)
    _tool_terms(T, S, V, tool, support, g_st, J, Jdot)
    _mass_and_bias(T, S, V, Sdot, mass, com, inertia, gravity, qdot, M, bias, acc, Y6, v6)


@njit(cache=True)
def dynamics_terms_unchecked(
    placements: Array, axes: Array, revolute: Array, mass: Array, com: Array,
    inertia: Array, tool: Array, support: int, gravity: Array, q: Array, qdot: Array,
) -> tuple[Array, Array, Array, Array, Array, Array]:  # fmt: skip
    """``(g_st, J_body, Jdot_body, M, C, N)`` at ``(q, qdot)`` in fresh arrays
    (:func:`dynamics_terms_into`)."""
    n = q.shape[0]
    g_st = np.empty((4, 4))
    J = np.empty((6, n))
    Jdot = np.empty((6, n))
    M = np.empty((n, n))
    C = np.empty((n, n))
    N = np.empty(n)
    dynamics_terms_into(
        placements, axes, revolute, mass, com, inertia, tool, support, gravity, q, qdot,
        g_st, J, Jdot, M, C, N,
    )  # fmt: skip
    return g_st, J, Jdot, M, C, N


@njit(cache=True)
def weighted_gram_solve(J: Array, W_inv: Array, X: Array) -> bool:
    """``X <- (J W^-1 J^T)^-1 X`` for ``J`` (6, n), ``W^-1 = diag(W_inv)`` (n,) and ``X``
    (6, r); False (``X`` undefined): a zero pivot."""
    n = J.shape[1]
    S = np.empty((6, 6))  # J W^-1 J^T
    for a in range(6):
        for b in range(6):
            s = 0.0
            for k in range(n):
                s += J[a, k] * W_inv[k] * J[b, k]
            S[a, b] = s
    return solve_in_place(S, X)


@njit(cache=True)
def weighted_velocity_into(J: Array, W_inv: Array, X: Array, qdot: Array) -> bool:
    """``qdot = W^-1 J^T (J W^-1 J^T)^-1 V`` (n,) (the compiled
    :func:`~tosscatch.robots.joint_reach.weighted_velocity`) with ``W^-1 = diag(W_inv)`` (n,)
    and ``V`` the column ``X`` (6, 1), which the solve overwrites; False (``qdot``
    undefined): ``J W^-1 J^T`` has a zero pivot."""
    if not weighted_gram_solve(J, W_inv, X):
        return False
    for k in range(J.shape[1]):
        s = 0.0
        for a in range(6):
            s += J[a, k] * W_inv[k] * X[a, 0]
        qdot[k] = s
    return True


@njit(cache=True)
def rnea_into(
    T: Array, S: Array, V: Array, Sdot: Array, mass: Array, com: Array, inertia: Array,
    gravity: Array, qdot: Array, qddot: Array, tau: Array,
) -> None:  # fmt: skip
    """Fill ``tau`` (n,) with ``M qddot + C qdot + N`` by RNEA (module docstring) from a
    forward pass already done at ``(q, qdot)`` (``T``, ``S``, ``V``, ``Sdot`` as
    :func:`tool_velocity_into` leaves them)."""
    n = qdot.shape[0]
    acc = np.zeros(6)
    acc[0], acc[1], acc[2] = -gravity[0], -gravity[1], -gravity[2]
    f = np.zeros((n, 6))
    Y = np.empty((6, 6))
    RI = np.empty((3, 3))
    h = np.empty(6)
    fv = np.empty(6)
    for i in range(n):
        for r in range(6):
            acc[r] += S[i, r] * qddot[i] + Sdot[i, r] * qdot[i]
        _world_inertia(T[i], mass[i], com[i], inertia[i], RI, Y)
        _mat_row(Y, V, i, h)
        _dual_bracket(V[i], h, fv)
        for r in range(6):
            f[i, r] = _row_dot(Y, r, acc) + fv[r]
    total = np.zeros(6)
    for i in range(n - 1, -1, -1):
        for r in range(6):
            total[r] += f[i, r]
        tau[i] = _row_dot(S, i, total)


@njit(cache=True)
def rnea_unchecked(
    placements: Array, axes: Array, revolute: Array, mass: Array, com: Array,
    inertia: Array, gravity: Array, q: Array, qdot: Array, qddot: Array,
) -> Array:  # fmt: skip
    """Joint torques ``tau = M qddot + C qdot + N`` (n,) by RNEA (module docstring)."""
    n = q.shape[0]
    T = np.empty((n, 4, 4))
    S = np.empty((n, 6))
    V = np.empty((n, 6))
    Sdot = np.empty((n, 6))
    _forward(placements, axes, revolute, q, qdot, T, S, V, Sdot)
    tau = np.empty(n)
    rnea_into(T, S, V, Sdot, mass, com, inertia, gravity, qdot, qddot, tau)
    return tau
