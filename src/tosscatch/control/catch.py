r"""Catching controller: SE(3) potential field, velocity-level computed torque, null-space ascent.

Satici Sec. VI-B. The tool pose ``g = (R, p)`` (world) must follow a planned pose
``g* = (R*, p*)`` with planned body twist ``V*`` and its time derivative ``V*'``.

**Potential** (Satici eq. (17))::

    Psi(g; g*) = k_R |(I - R*^T R) e3|^2 + k_p/2 |R^T (p - p*)|^2
               = 2 k_R (1 - z . z*) + k_p/2 |p - p*|^2,      z = R e3,  z* = R* e3.

Only the tool's z-axis is steered to the plan's z-axis: a rotation about z costs nothing.

**Gradient** (derived here; the printed ``V_des`` has sign/transpose ambiguities). Perturb
the tool along a body twist ``xi = [v; w]``: ``g exp(s xi^)``, so ``dp = R v`` and
``dz = R (w x e3)``. Then::

    d/ds Psi = k_p (p - p*)^T R v - 2 k_R z*^T R (w x e3)
             = v . [k_p R^T (p - p*)] + w . [-2 k_R e3 x (R^T z*)],

so the left-trivialised gradient (body coordinates, Euclidean metric on ``[v; w]``) is::

    G = grad Psi = [k_p R^T (p - p*);  -2 k_R e3 x a],      a = R^T z*.

It is checked against finite differences of ``Psi`` along ``exp`` of body twists in the
tests. The printed field ``-k_R R (R^T R* e3 e3^T - e3 e3^T R*^T R)`` is the matrix
``-k_R R hat(e3 x a)``: the same axis ``e3 x a`` up to a factor 2, a sign and a spurious
left factor ``R``.

**Desired twist with a moving plan.** The plan's own body twist is transported to the tool
frame and added as feed-forward::

    V_des = Ad_{g^-1 g*} V*  -  G.

With ``V = V_des`` the error dynamics are exactly those of a fixed target: for
``e = p - p*``, ``e' = w*_s x e - k_p e`` (``w*_s = R* w*``, a rotation of ``e`` plus
decay), so ``|e|`` decays at rate ``k_p``; for ``c = z . z*``, ``c' = 2 k_R (1 - c^2)``
(the feed-forward rotates ``z`` and ``z*`` together and drops out of ``c'``). Hence
``dPsi/dt = -|G|^2 <= 0`` along the moving plan: ``Psi`` decreases monotonically, the
translational part like ``exp(-2 k_p t)``, the rotational part like ``exp(-4 k_R t)`` near
alignment.

**Its time derivative** (used as feed-forward so that the velocity error obeys
``E' = -k_d E`` exactly, ``E = V - V_des``). With ``h = g^-1 g*``, ``V_ff = Ad_h V*``::

    d/dt V_ff = Ad_h V*' + ad(V_ff) V                          (h^-1 h' = V* - Ad_{h^-1} V)
    d/dt G    = [k_p (v - w x e_b - R^T R* v*);  -2 k_R e3 x (-w x a + R^T R* (w* x e3))],

with ``e_b = R^T (p - p*)`` and ``V = [v; w]`` the tool's actual body twist. The tests
check this against a finite difference along known curves.

**Velocity-level computed torque.** With the arm dynamics ``M qdd + C qd + N = tau``
(Satici eq. (8)) and ``V = J qd`` (body Jacobian), ``V' = J M^-1 (tau - C qd - N) + J' qd``.
The equation after eq. (17) is missing from the text; we reconstruct it as::

    tau   = C qd + N + tau'
    tau'  = Jt^+ (a_des - J' qd) + (I - Jt^+ Jt) eta,       Jt = J M^-1,
    a_des = -k_d (V - V_des) + V_des',

with ``Jt^+ = Jt^T (Jt Jt^T)^-1`` the right (Moore–Penrose) pseudo-inverse. Then
``V' = Jt tau' + J' qd = a_des`` exactly because ``Jt (I - Jt^+ Jt) = 0``: the null-space
torque cannot change the task acceleration (tested to round-off). ``Jt^+`` picks the
minimum-norm torque for the task.

**Null-space term.** The paper's ``eta = grad sqrt(det(Jt Jt^T))`` is a gradient in joint
space, while the projector acts on torques; the gradient has to be turned into a torque.
We choose the torque whose joint acceleration is the kinetic-energy-metric gradient of the
dynamic manipulability ``w(q)`` projected onto the self-motion manifold ``ker J``, minus a
damping of the self-motion velocity (without it the undamped null-space motion drifts)::

    eta = N_M^T (k_n grad_q w - k_v M qd),
    N_M = I - M^-1 J^T (J M^-1 J^T)^-1 J          (dynamically consistent null-space projector).

``M N_M M^-1 = N_M^T`` and ``Jt N_M^T x = J N_M M^-1 x = 0``, so ``eta`` already lies in
``ker Jt`` and ``(I - Jt^+ Jt) eta = eta``: the paper's projector leaves this choice
unchanged (it is kept as a guard against round-off). The resulting joint acceleration is
``qdd_n = N_M (k_n M^-1 grad_q w - k_v qd)``: with the arm at rest,
``w'' = k_n grad_q w^T N_M M^-1 grad_q w >= 0`` (``N_M M^-1`` is symmetric positive
semi-definite), so the null-space term alone increases the manipulability (tested), and the
damping turns it into a gradient flow ``qd_n -> (k_n/k_v) N_M M^-1 grad_q w`` in the null
space.

**Self-motion towards the limit-weighted velocity** (``joint_weights``, beyond the paper).
The damping above pulls the self-motion to rest, which leaves the kinetic-energy-minimal
joint velocity ``J_M^# V`` (``J_M^# = M^-1 J^T (J M^-1 J^T)^-1``): a fast spin about the
tool's z-axis is then shared by every joint whose axis has a component along it, in the
ratio of their inertias, not of their speed limits (on the default run, 49 rad/s of dough
spin put joint 6 at 1.4 times its limit while the continuous wrist roll, 60 rad/s, had
room). With weights ``W = diag(w_i)`` (``w_i = 1 / qdot_max,i^2`` makes ``qd^T W qd`` the
sum of squared limit usages) the velocity that realises the same tool twist with the least
weighted norm is ``qd* = W^-1 J^T (J W^-1 J^T)^-1 V``, ``V = J qd``. Damping the difference
instead of ``qd``,

    eta = N_M^T (k_n grad_q w - k_v M (qd - qd*)),

gives ``qdd_n = N_M (... - k_v (qd - qd*))``, and ``qd - qd*`` lies in ``ker J`` (both give
``V``), where ``N_M`` is the identity: the self-motion converges to ``qd*`` at rate ``k_v``
while the task acceleration is unchanged (the projector argument above).

That holds for a slowly moving ``qd*``; a tool twist that changes within ``1 / k_v`` (the
matched catch's tilt rates, which the rotation plan builds up in its last ~20 ms) moves
``qd*`` faster than the damping follows, and the lag shows as joint speed beyond the
weighted solution. Besides, the task torque's acceleration ``qdd_t = M^-1 Jt^+ (a_des - J'
qd)`` is the right inverse ``K = M^-2 J^T (J M^-2 J^T)^-1`` of J applied to the task, not
``J_M^# = M^-1 J^T (J M^-1 J^T)^-1``: it has a self-motion of its own, ``N_M qdd_t``. The
feed-forward of both (:func:`weighted_velocity_rate` for ``qd*'``, with ``V' = a_des``, exact
under this law) removes them:

    eta = N_M^T (k_n grad_q w + M (qd*' - qdd_t - k_v (qd - qd*))).

With ``e = qd - qd*``: ``qdd = qdd_t + N_M (qd*' - qdd_t - k_v e)`` (plus the ascent), so
``e' = qdd - qd*' = (I - N_M) (qdd_t - qd*') - k_v e = J_M^# J (qdd_t - qd*') - k_v e``, and
with ``J qdd_t = a_des - J' qd``, ``J qd*' = a_des - J' qd*``: ``e' = -k_v e - J_M^# J' e``.
The error decays at ``k_v`` however fast ``qd*`` moves (the last term keeps ``e`` in the
turning ``ker J``); tested by central differences along the motion. Without weights
``qd* = 0``, the paper-compatible law.

**On the plan** (pose and twist the plan's, ``qd = qd*``): ``G = 0``, ``V = V_des``, so
``a_des = V*'`` and, with ``e = 0``, ``qdd = (I - N_M) qdd_t + N_M qd*' = qd*'`` (``(I - N_M)
x`` depends on ``J x`` only): the weighted law's torque is the inverse dynamics of the
limit-weighted resolved rates, the motion whose torques the catch window's torque edge
computes (:func:`~tosscatch.planning.catch.plan_torques.plan_torques`); tested to round-off.
An executed torque above the edge's therefore comes from the arm being off the plan
(feedback, self-motion error) or from a plan that changes under it (replans).

Scaling: ``w`` itself spans many decades (about 2e10 for the RoDyMan arm, whose light wrist
makes ``M^-1`` large), so a fixed ``k_n`` on ``grad_q w`` would be meaningless. The caller
passes ``grad_q log w = grad_q w / w`` instead: the same ascent direction, scale-free
[1/rad], so ``k_n`` is a torque [N m]. Any positive multiple of ``grad_q w`` keeps the
ascent property above.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.linalg.lapack import dposv as _dposv
from scipy.linalg.lapack import dpotrf as _dpotrf
from scipy.linalg.lapack import dpotrs as _dpotrs

from tosscatch._validate import Array, nonnegative, positive, transform, vector
from tosscatch.errors import ControlError
from tosscatch.lie.fast import Vec3, cross3, matvec3
from tosscatch.robots import DynamicsTerms, task_manipulability
from tosscatch.robots.joint_reach import velocity_limit_weights, weighted_velocity

__all__ = [
    "CatchCommand",
    "CatchGains",
    "CatchReference",
    "catch_torque",
    "catch_torque_unchecked",
    "desired_body_twist",
    "potential",
    "potential_gradient",
    "velocity_limit_weights",
    "weighted_velocity",
    "weighted_velocity_rate",
    "z_axis_angle",
]

logger = logging.getLogger(__name__)

_E3 = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class CatchGains:
    """Gains of the catching controller (Satici Sec. VI-B).

    Attributes:
        k_R: rotational potential gain [1/s]; the z-axis misalignment ``1 - z.z*`` decays
            at rate ``4 k_R`` near alignment.
        k_p: translational potential gain [1/s]; the position error decays at rate ``k_p``.
        k_d: velocity-error rate [1/s]: ``(V - V_des)' = -k_d (V - V_des)``.
        k_n: null-space manipulability-ascent gain [N m] on ``grad_q log w``.
        k_v: null-space damping rate [1/s].
    """

    k_R: float = 15.0
    k_p: float = 25.0
    k_d: float = 80.0
    k_n: float = 0.0
    k_v: float = 10.0

    def validate(self) -> CatchGains:
        """Return ``self`` if every gain is in range; raise :class:`ControlError` otherwise."""
        positive(self.k_R, "k_R", ControlError)
        positive(self.k_p, "k_p", ControlError)
        positive(self.k_d, "k_d", ControlError)
        nonnegative(self.k_n, "k_n", ControlError)
        nonnegative(self.k_v, "k_v", ControlError)
        return self


@dataclass(frozen=True)
class CatchReference:
    """One sample of the planned tool motion.

    Attributes:
        T_world_ref: planned tool pose ``g*`` (4, 4), world.
        V_ref_body: planned body twist ``V* = [v*; w*]`` (6,) [m/s, rad/s].
        Vdot_ref_body: time derivative of ``V*`` (6,) [m/s^2, rad/s^2].
    """

    T_world_ref: Array
    V_ref_body: Array
    Vdot_ref_body: Array

    @staticmethod
    def fixed(T_world_ref: Any) -> CatchReference:
        """A target at rest."""
        T = transform(T_world_ref, "T_world_ref", ControlError)
        return CatchReference(T, np.zeros(6), np.zeros(6))


@dataclass(frozen=True)
class CatchCommand:
    """Output of one controller evaluation.

    Attributes:
        tau: joint torques (n,) [N m] = ``C qd + N + tau_task + tau_null``.
        tau_task: ``Jt^+ (a_des - J' qd)`` (n,) [N m].
        tau_null: ``(I - Jt^+ Jt) eta`` (n,) [N m].
        V_body: the tool's body twist ``J qd`` (6,).
        V_des_body: the desired body twist (6,).
        a_des_body: the commanded body acceleration ``V'`` (6,).
        psi: the potential ``Psi`` (Satici eq. (17)) [units of k_p m^2].
        manipulability: the dynamic manipulability ``sqrt(det(Jt Jt^T))`` at this state,
            a by-product of the Cholesky factor of ``Jt Jt^T``.
    """

    tau: Array
    tau_task: Array
    tau_null: Array
    V_body: Array
    V_des_body: Array
    a_des_body: Array
    psi: float
    manipulability: float


def _potential(R: Array, p: Array, R_ref: Array, p_ref: Array, k_R: float, k_p: float) -> float:
    d = _E3 - R_ref.T @ R[:, 2]  # (I - R*^T R) e3
    e = p - p_ref
    return float(k_R * (d @ d) + 0.5 * k_p * (e @ e))


def _gradient(R: Array, p: Array, R_ref: Array, p_ref: Array, k_R: float, k_p: float) -> Array:
    """The left-trivialised gradient ``G = [k_p R^T (p - p*); -2 k_R e3 x R^T z*]`` (6,)."""
    e_b = R.T @ (p - p_ref)
    a = R.T @ R_ref[:, 2]
    # -2 k_R e3 x a = -2 k_R [-a_y, a_x, 0]
    return np.array(
        [k_p * e_b[0], k_p * e_b[1], k_p * e_b[2], 2.0 * k_R * a[1], -2.0 * k_R * a[0], 0.0]
    )


def _desired_twist(
    T: Array, V: Array, ref: CatchReference, k_R: float, k_p: float
) -> tuple[Array, Array, float]:
    """Return ``(V_des, V_des', Psi)`` at tool pose ``T`` with actual body twist ``V``.

    See the module docstring for the formulas; ``h = g^-1 g*`` has ``R_h = R^T R*`` and
    ``p_h = R^T (p* - p) = -e_b``.
    """
    R, R_ref = T[:3, :3], ref.T_world_ref[:3, :3]
    dp_arr = T[:3, 3] - ref.T_world_ref[:3, 3]
    e_b: Vec3 = tuple((R.T @ dp_arr).tolist())
    R_h = (R.T @ R_ref).tolist()
    dp = dp_arr.tolist()
    a: Vec3 = (R_h[0][2], R_h[1][2], R_h[2][2])  # R^T z*
    Vs = ref.V_ref_body.tolist()
    Vsd = ref.Vdot_ref_body.tolist()
    Vl = V.tolist()
    v_s: Vec3 = (Vs[0], Vs[1], Vs[2])
    w_s: Vec3 = (Vs[3], Vs[4], Vs[5])
    v: Vec3 = (Vl[0], Vl[1], Vl[2])
    w: Vec3 = (Vl[3], Vl[4], Vl[5])
    p_h: Vec3 = (-e_b[0], -e_b[1], -e_b[2])
    # feed-forward V_ff = Ad_h V*
    w_ff = matvec3(R_h, w_s)
    Rv = matvec3(R_h, v_s)
    c = cross3(p_h, w_ff)
    v_ff = (Rv[0] + c[0], Rv[1] + c[1], Rv[2] + c[2])
    # d/dt V_ff = Ad_h V*' + ad(V_ff) V
    wd = matvec3(R_h, (Vsd[3], Vsd[4], Vsd[5]))
    Rvd = matvec3(R_h, (Vsd[0], Vsd[1], Vsd[2]))
    c = cross3(p_h, wd)
    c1, c2, c3 = cross3(w_ff, v), cross3(v_ff, w), cross3(w_ff, w)
    dv_ff = [Rvd[i] + c[i] + c1[i] + c2[i] for i in range(3)]
    dw_ff = [wd[i] + c3[i] for i in range(3)]
    # G and d/dt G
    c = cross3(w, e_b)
    dG_lin = [k_p * (v[i] - c[i] - Rv[i]) for i in range(3)]
    c = cross3(w, a)
    b = matvec3(R_h, cross3(w_s, (0.0, 0.0, 1.0)))
    da = (b[0] - c[0], b[1] - c[1])
    kr2 = 2.0 * k_R
    V_des = np.array(
        [
            v_ff[0] - k_p * e_b[0],
            v_ff[1] - k_p * e_b[1],
            v_ff[2] - k_p * e_b[2],
            w_ff[0] - kr2 * a[1],
            w_ff[1] + kr2 * a[0],
            w_ff[2],
        ]
    )
    dV_des = np.array(
        [
            dv_ff[0] - dG_lin[0],
            dv_ff[1] - dG_lin[1],
            dv_ff[2] - dG_lin[2],
            dw_ff[0] - kr2 * da[1],
            dw_ff[1] + kr2 * da[0],
            dw_ff[2],
        ]
    )
    # Psi = 2 k_R (1 - z . z*) + k_p/2 |p - p*|^2   (Satici eq. (17))
    psi = kr2 * (1.0 - a[2]) + 0.5 * k_p * (dp[0] * dp[0] + dp[1] * dp[1] + dp[2] * dp[2])
    return V_des, dV_des, psi


def potential(T_world_tool: Any, T_world_ref: Any, k_R: float, k_p: float) -> float:
    """The catching potential ``Psi`` (Satici eq. (17)).

    Args:
        T_world_tool: tool pose ``g`` (4, 4).
        T_world_ref: planned pose ``g*`` (4, 4).
        k_R: rotational gain [1/s]; k_p: translational gain [1/s].
    """
    T = transform(T_world_tool, "T_world_tool", ControlError)
    Tr = transform(T_world_ref, "T_world_ref", ControlError)
    k_R = positive(k_R, "k_R", ControlError)
    k_p = positive(k_p, "k_p", ControlError)
    return _potential(T[:3, :3], T[:3, 3], Tr[:3, :3], Tr[:3, 3], k_R, k_p)


def potential_gradient(T_world_tool: Any, T_world_ref: Any, k_R: float, k_p: float) -> Array:
    """Left-trivialised gradient of ``Psi`` in body coordinates ``[v; w]`` (6,).

    ``d/ds Psi(g exp(s xi^)) = grad . xi`` for every body twist ``xi``.
    """
    T = transform(T_world_tool, "T_world_tool", ControlError)
    Tr = transform(T_world_ref, "T_world_ref", ControlError)
    k_R = positive(k_R, "k_R", ControlError)
    k_p = positive(k_p, "k_p", ControlError)
    return _gradient(T[:3, :3], T[:3, 3], Tr[:3, :3], Tr[:3, 3], k_R, k_p)


def desired_body_twist(
    T_world_tool: Any, V_body: Any, reference: CatchReference, gains: CatchGains
) -> tuple[Array, Array]:
    """``V_des = Ad_{g^-1 g*} V* - grad Psi`` and its time derivative along the motion.

    Args:
        T_world_tool: tool pose ``g`` (4, 4).
        V_body: the tool's actual body twist (6,) (the derivative depends on it).
        reference: the plan sample ``(g*, V*, V*')``.
        gains: controller gains (``k_R``, ``k_p`` are used).

    Returns:
        ``(V_des, dV_des/dt)``, each (6,) in tool body coordinates.
    """
    T = transform(T_world_tool, "T_world_tool", ControlError)
    V = vector(V_body, 6, "V_body", ControlError)
    ref = _checked_reference(reference)
    gains.validate()
    V_des, dV_des, _ = _desired_twist(T, V, ref, gains.k_R, gains.k_p)
    return V_des, dV_des


def _checked_reference(reference: CatchReference) -> CatchReference:
    if not isinstance(reference, CatchReference):
        raise ControlError("reference", f"must be a CatchReference, got {type(reference).__name__}")
    return CatchReference(
        transform(reference.T_world_ref, "reference.T_world_ref", ControlError),
        vector(reference.V_ref_body, 6, "reference.V_ref_body", ControlError),
        vector(reference.Vdot_ref_body, 6, "reference.Vdot_ref_body", ControlError),
    )


def weighted_velocity_rate(
    J: Array, Jdot: Array, V: Array, Vdot: Array, joint_weights: Array
) -> tuple[Array, Array]:
    """(qd*, qd*') (n,) each: the limit-weighted joint velocity of body twist ``V`` (module
    docstring) and its time derivative along ``J' = Jdot``, ``V' = Vdot`` [rad/s, rad/s^2].

    ``qd* = W^-1 J^T lam`` with ``S lam = V``, ``S = J W^-1 J^T``; differentiating,
    ``S lam' = V' - S' lam`` with ``S' = J' W^-1 J^T + J W^-1 J'^T``, and ``qd*' = W^-1 (J'^T
    lam + J^T lam')``.
    """
    JW = J / joint_weights  # J W^-1 (6, n)
    S = JW @ J.T
    lam = np.linalg.solve(S, V)
    JdW = Jdot / joint_weights
    dS = JdW @ J.T + JW @ Jdot.T
    dlam = np.linalg.solve(S, Vdot - dS @ lam)
    return JW.T @ lam, JdW.T @ lam + JW.T @ dlam


def catch_torque_unchecked(
    terms: DynamicsTerms,
    qdot: Array,
    reference: CatchReference,
    gains: CatchGains,
    grad_manipulability: Array | None = None,
    joint_weights: Array | None = None,
) -> CatchCommand:
    """:func:`catch_torque` without input checks, for the 1 kHz loop.

    The caller guarantees ``qdot`` (n,) finite float64, a reference with a valid pose and
    a validated ``gains`` (the checks cost about twice the law itself), and ``joint_weights``
    None or (n,) positive finite.
    """
    g_st, J, Jdot, M, C, N = terms.g_st, terms.J_body, terms.Jdot_body, terms.M, terms.C, terms.N
    V = J @ qdot
    V_des, dV_des, psi = _desired_twist(g_st, V, reference, gains.k_R, gains.k_p)
    a_des = -gains.k_d * (V - V_des) + dV_des
    # LAPACK directly: numpy.linalg costs ~10 us per call on these small matrices.
    # One Cholesky factorisation of M gives M^-1 J^T and so Jt = J M^-1 (M symmetric).
    L_M, info_M = _dpotrf(M, lower=1)
    Minv_JT, _ = _dpotrs(L_M, J.T, lower=1)  # (n, 6)
    Jt = Minv_JT.T
    L_A, info_A = _dpotrf(Jt @ Jt.T, lower=1)  # Jt Jt^T (6, 6)
    if info_M != 0 or info_A != 0:
        nan = np.full(qdot.shape[0], np.nan)
        return CatchCommand(nan, nan, nan, V, V_des, a_des, psi, 0.0)
    y, _ = _dpotrs(L_A, a_des - Jdot @ qdot, lower=1)
    tau_task = Jt.T @ y  # Jt^+ (a_des - J' qd)
    tau_null = np.zeros(qdot.shape[0])
    if grad_manipulability is not None and (gains.k_n > 0.0 or gains.k_v > 0.0):
        if joint_weights is None:
            x = gains.k_n * grad_manipulability - gains.k_v * (M @ qdot)
        else:
            qd_star, qdd_star = weighted_velocity_rate(J, Jdot, V, a_des, joint_weights)
            qdd_task, _ = _dpotrs(L_M, tau_task, lower=1)  # the task torque's own self-motion
            x = gains.k_n * grad_manipulability + M @ (
                qdd_star - qdd_task - gains.k_v * (qdot - qd_star)
            )
        # eta = N_M^T x = x - J^T (J M^-1 J^T)^-1 J M^-1 x
        _, lam, info_L = _dposv(J @ Minv_JT, Jt @ x, lower=1)
        eta = x - J.T @ lam
        # (I - Jt^+ Jt) eta: a no-op in exact arithmetic, kept against round-off.
        z, _ = _dpotrs(L_A, Jt @ eta, lower=1)
        tau_null = eta - Jt.T @ z
        if info_L != 0:
            tau_null = np.full(qdot.shape[0], np.nan)
    tau = C @ qdot + N + tau_task + tau_null
    w = task_manipulability(Jt)  # the index of robots.manipulability, from this Jt
    return CatchCommand(tau, tau_task, tau_null, V, V_des, a_des, psi, w)


def catch_torque(
    terms: DynamicsTerms,
    qdot: Any,
    reference: CatchReference,
    gains: CatchGains,
    grad_manipulability: Any = None,
    joint_weights: Any = None,
) -> CatchCommand:
    """Joint torques of the catching controller (Satici Sec. VI-B, reconstructed law).

    ``tau = C qd + N + Jt^+ (a_des - J' qd) + (I - Jt^+ Jt) eta`` with ``Jt = J M^-1``,
    ``a_des = -k_d (V - V_des) + V_des'`` and
    ``eta = N_M^T (k_n grad_q w - k_v M qd)``; see the module docstring for the derivation.
    A singular task Jacobian gives NaN torques (the caller's loop stops on them).

    Args:
        terms: the arm's dynamics at the current state
            (:meth:`~tosscatch.robots.Robot.dynamics_terms`): tool pose, body Jacobian and
            its rate, ``M``, ``C``, ``N``; shapes are the robot's, so they are not checked.
        qdot: joint velocities (n,) [rad/s].
        reference: the plan sample.
        gains: controller gains.
        grad_manipulability: the ascent direction of the dynamic manipulability, normally
            ``grad_q log w`` with ``w = sqrt(det(Jt Jt^T))`` (n,) [1/rad], or ``None`` to
            switch the null-space term off.
        joint_weights: ``W`` (n,) > 0 of the self-motion's target ``qd*`` (module
            docstring; e.g. :func:`velocity_limit_weights`), or ``None`` (``qd* = 0``).

    Raises:
        ControlError: on malformed inputs.
    """
    if not isinstance(terms, DynamicsTerms):
        raise ControlError("terms", f"must be a DynamicsTerms, got {type(terms).__name__}")
    n = terms.M.shape[0]
    qd = vector(qdot, n, "qdot", ControlError)
    grad = None
    if grad_manipulability is not None:
        grad = vector(grad_manipulability, n, "grad_manipulability", ControlError)
    weights = None
    if joint_weights is not None:
        weights = vector(joint_weights, n, "joint_weights", ControlError)
        if not np.all(weights > 0.0):
            raise ControlError("joint_weights", "must be > 0 for every joint")
    ref = _checked_reference(reference)
    return catch_torque_unchecked(terms, qd, ref, gains.validate(), grad, weights)


def z_axis_angle(R_a: Any, R_b: Any) -> float:
    """Angle between the z-axes of two rotations [rad], in [0, pi]."""
    Ra = np.asarray(R_a, dtype=np.float64)
    Rb = np.asarray(R_b, dtype=np.float64)
    c = float(np.clip(Ra[:, 2] @ Rb[:, 2], -1.0, 1.0))
    return math.acos(c)
