"""The toss controller of Satici Sec. VI-A: exponential convergence to the release twist.

Contact-force law (Satici eq. (15)). Choose the fingers' wrench on the dough as

    F_o = sum_i Ad^T B_c lambda_i = -M_o K_d (V_so - V_so,d) + phi_o,

so that the object dynamics ``M_o Vdot_so + phi_o = F_o`` (eq. (9)) become
``Vdot_so = -K_d (V_so - V_so,d)``: the body twist converges exponentially with rates given
by the eigenvalues of the symmetric positive-definite ``K_d`` (phi_o includes the
variable-inertia terms, so the convergence is exact for a changing shape too).

Joint torques (Satici eq. (16), signs derived here from eq. (11) rather than copied). From
``M Vdot + Phi = T + A^T Lambda`` and ``A Vdot + chi = 0`` with ``T = [0; tau]``:

    A M^-1 T = A M^-1 Phi - A M^-1 A^T Lambda - chi,

and ``A M^-1 T = A_r M_r^-1 tau =: G tau`` with the arm block
``A_r = -B_c^T [Ad_{g_ct_1} J; ...; Ad_{g_ct_k} J]`` (the paper's ``Ad^-1_{g_tc}``), i.e.
``G = -B_c^T [Ad_{g_ct_i}]_i J M_r^-1``. Using the 6 independent rows, ``G`` is 6 x 7 of rank
6 and ``tau = G^+ (A M^-1 Phi - A M^-1 A^T Lambda - chi)`` is the minimum-norm torque that
produces the multipliers ``Lambda``. ``Lambda`` (6 independent-row multipliers) is the unique
solution of ``A_o^T Lambda = F_o`` with the invertible 6 x 6 object block ``A_o``; any other
solution of the underdetermined eq. (15) over all 4k finger components differs by internal
forces that leave ``A^T Lambda`` and hence ``tau`` unchanged. How the fingers share the
wrench is :func:`tosscatch.grasp.forces.distribute_wrench`.

Planned feed-forward (beyond the paper). Along a planned toss
(:func:`tosscatch.planning.toss.plan_toss`) the desired twist is a function of time with a
known rate; eq. (15) becomes ``F_o = M_o (Vdot_so,d - K_d (V_so - V_so,d)) + phi_o``, so the
error obeys ``edot = -K_d e`` while the dough follows the plan instead of converging to a
constant twist from rest. On a redundant arm the torques of eq. (16) are fixed only up to the
null space of ``G``; with a reference torque ``tau_ref`` (the plan's, plus a joint-space
correction towards the plan's joint motion) the command is the torque closest to it that
produces the multipliers, ``tau = tau_ref + G^+ (rhs - G tau_ref)``, so that the arm's
self-motion follows the plan too.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal, cast

import numpy as np

from tosscatch import _validate as v
from tosscatch._validate import Array
from tosscatch.control import _kernels
from tosscatch.errors import ControlError
from tosscatch.grasp.dynamics import GraspedSystem, GraspState, SystemTerms
from tosscatch.robots.robot import DynamicsTerms

__all__ = ["TicksStatus", "TossCommand", "TossController"]

#: Why :meth:`TossController.tracking_ticks` stopped (its docstring).
TicksStatus = Literal["done", "declined", "not_finite"]
_TICKS_STATUS: dict[int, TicksStatus] = {
    _kernels.TICKS_DONE: "done", _kernels.TICK_DECLINED: "declined",
    _kernels.TICK_NOT_FINITE: "not_finite",
}  # fmt: skip


@dataclass(frozen=True)
class TossCommand:
    """One evaluation of the toss law.

    Attributes:
        tau: joint torques, (n,) [N m] (Satici eq. (16)).
        F_o: commanded body wrench of the fingers on the dough, (6,) [N, N m] (eq. (15)).
        Lambda: independent-row multipliers behind ``F_o``, (6,).
        twist_error: ``V_so - V_so,d``, (6,) [m/s, rad/s], body frame.
        torque_residual: ``|G tau - rhs|`` of eq. (16) (0 up to rounding when the arm can
            produce the required hand acceleration).
    """

    tau: Array
    F_o: Array
    Lambda: Array
    twist_error: Array
    torque_residual: float


class TossController:
    """Satici eqs. (15)-(16) for a desired body release twist.

    Args:
        K_d: convergence gain, (6, 6), symmetric positive definite [1/s].
        V_d: desired body twist of the dough at release ``[v; w]``, (6,) [m/s, rad/s].

    Raises:
        ControlError: ``K_d`` not symmetric positive definite or ``V_d`` malformed.
    """

    def __init__(self, K_d: Any, V_d: Any) -> None:
        self.K_d = v.spd(K_d, "K_d", ControlError)
        if self.K_d.shape != (6, 6):
            raise ControlError("K_d", f"must have shape (6, 6), got {self.K_d.shape}")
        self.V_d = v.vector(V_d, 6, "V_d", ControlError)

    def desired_wrench(
        self, M_o: Array, phi_o: Array, V_so: Array, V_d: Array | None = None,
        Vdot_d: Array | None = None,
    ) -> Array:  # fmt: skip
        """``M_o (Vdot_d - K_d (V_so - V_d)) + phi_o`` (Satici eq. (15) with feed-forward
        ``Vdot_d``, default 0 and ``V_d`` the constant release twist), (6,) [N, N m]."""
        target = self.V_d if V_d is None else V_d
        accel = -(self.K_d @ (V_so - target))
        if Vdot_d is not None:
            accel = accel + Vdot_d
        return M_o @ accel + phi_o

    def command(
        self,
        terms: SystemTerms,
        V_so: Array,
        *,
        V_d: Array | None = None,
        Vdot_d: Array | None = None,
        tau_ref: Array | None = None,
    ) -> TossCommand:
        """Torques of Satici eq. (16) at the state that produced ``terms``.

        Args:
            terms: :meth:`~tosscatch.grasp.GraspedSystem.terms` at the current state.
            V_so: the dough body twist of that state, (6,).
            V_d, Vdot_d: the planned twist and its rate at this time (6,) (default: the
                constant release twist, zero rate).
            tau_ref: a reference torque (n,) [N m] that fixes the null-space part (module
                docstring); default: the minimum-norm torque.
        """
        target = self.V_d if V_d is None else V_d
        n = terms.arm.M.shape[0]
        base = np.zeros(n) if tau_ref is None else np.asarray(tau_ref, dtype=np.float64)
        rate = np.zeros(6) if Vdot_d is None else np.asarray(Vdot_d, dtype=np.float64)
        tau, F_o, Lam, residual, regular = _kernels.toss_torques(
            self.K_d, terms.M_o, terms.phi_o, V_so, target, rate, terms.M, terms.Phi, terms.A,
            terms.chi, terms.arm.M, base,
        )  # fmt: skip
        if not regular:  # a rank-deficient G: lstsq's pseudo-inverse (module docstring)
            return self._command_lapack(terms, V_so, target, Vdot_d, base)
        return TossCommand(
            tau=tau, F_o=F_o, Lambda=Lam, twist_error=V_so - target, torque_residual=residual
        )

    def _command_lapack(
        self, terms: SystemTerms, V_so: Array, target: Array, Vdot_d: Array | None, base: Array
    ) -> TossCommand:
        """:meth:`command` by LAPACK (``solve``, ``inv``, ``lstsq``): the path for a singular
        or rank-deficient system, where ``lstsq`` returns the pseudo-inverse's torque."""
        F_o = self.desired_wrench(terms.M_o, terms.phi_o, V_so, target, Vdot_d)
        A, M = terms.A, terms.M
        Lam = np.asarray(np.linalg.solve(A[:, :6].T, F_o), dtype=np.float64)
        Mi_Phi = np.linalg.solve(M, terms.Phi)
        Mi_AtL = np.linalg.solve(M, A.T @ Lam)
        rhs = A @ Mi_Phi - A @ Mi_AtL - terms.chi
        G = A[:, 6:] @ np.linalg.inv(terms.arm.M)
        step = np.linalg.lstsq(G, rhs - G @ base, rcond=None)[0]
        tau = np.asarray(base + step, dtype=np.float64)
        return TossCommand(
            tau=tau,
            F_o=F_o,
            Lambda=Lam,
            twist_error=V_so - target,
            torque_residual=float(np.linalg.norm(G @ tau - rhs)),
        )

    def tracking_tick(
        self, system: GraspedSystem, state: GraspState, tau_prev: Array, ref: Array,
        dt: float, substeps: int, joint_gains: tuple[float, float],
    ) -> tuple[Array, Array, DynamicsTerms, GraspState] | None:  # fmt: skip
        """One tick of :func:`tosscatch.planning.toss.track_motion` as one compiled call
        (:func:`tosscatch.control._kernels.tracking_tick`): the law at the Euler look-ahead
        under ``tau_prev`` with the plan's ``ref = [V_so; Vdot_so; tau; q; qdot]`` there,
        then ``substeps`` projected RKMK4 steps of ``dt / substeps``.

        Returns:
            ``(tau, F_o, arm terms at state, new state)``, or ``None`` where the tick needs
            the NumPy path (a reduced mass matrix not positive definite, a rank-deficient
            ``G``, a step that is not finite): the caller redoes it there, which keeps those
            cases' semantics.
        """
        args = system.tick_inputs(state, dt, substeps)
        kp, kv = (float(x) for x in joint_gains)
        law = (np.ascontiguousarray(tau_prev, dtype=np.float64), ref, self.K_d, kp, kv, dt)
        tick = cast(Any, _kernels.tracking_tick)  # mypy cannot count a variadic tuple's items
        status, tau, F_o, g_so, V_so, q, qdot = tick(*args, *law)
        if status != 0:
            return None
        t = state.t
        for _ in range(substeps):
            t = t + dt / substeps  # the clock as GraspedSystem.step advances it
        new = GraspState(g_so=g_so, V_so=V_so, q=q, qdot=qdot, t=t)
        return tau, F_o, system.terms(state).arm, new

    def tracking_ticks(
        self, system: GraspedSystem, state: GraspState, tau_prev: Array, refs: Array,
        inputs: tuple[list[float], tuple[Array, ...]], start: int, dt: float,
        joint_gains: tuple[float, float], log: dict[str, Array], residuals: bool,
    ) -> tuple[int, TicksStatus, Array, GraspState]:  # fmt: skip
        """The ticks ``start, start + 1, ...`` of :func:`tosscatch.planning.toss.track_motion`
        from ``state`` (at tick ``start``) as one compiled call
        (:func:`tosscatch.control._kernels.track_ticks`, each tick :meth:`tracking_tick`'s),
        writing their rows of ``log`` (arrays ``q, qdot, V, g_so, g_st, tau, F, res``) in
        place; ``refs`` (N, ...) the plan's ``[V_so; Vdot_so; tau; q; qdot]`` at every tick's
        midpoint, ``inputs`` the clock and the dough's inertias
        (:meth:`~tosscatch.grasp.GraspedSystem.motion_inputs`).

        Returns:
            ``(stop, status, tau, state)``: the first tick not done and why (``done``: the
            motion's last tick, which has no step; ``declined``: a tick the NumPy path must
            do, :meth:`tracking_tick`'s ``None``; ``not_finite``: the state there), the
            torques applied before it and the state there.
        """
        clock, inertias = inputs
        args = system.loop_inputs(state, inertias)
        kp, kv = (float(x) for x in joint_gains)
        law = (np.ascontiguousarray(tau_prev, dtype=np.float64), refs, self.K_d, kp, kv, dt)
        rows = tuple(log[k] for k in ("q", "qdot", "V", "g_so", "g_st", "tau", "F", "res"))
        ticks = cast(Any, _kernels.track_ticks)  # mypy cannot count a variadic tuple's items
        stop, status, g_so, V_so, q, qdot, tau, *arm = ticks(*args, *law, start, residuals, *rows)
        why = _TICKS_STATUS[status]
        if stop == start:
            return stop, why, tau_prev, state
        new = GraspState(g_so=g_so, V_so=V_so, q=q, qdot=qdot, t=clock[stop])
        system.remember_arm(new, DynamicsTerms(*arm))
        return stop, why, tau, new
