"""The arm holding the dough: the combined differential-algebraic system of Satici Sec. IV-D.

Object (Satici eq. (9)): ``M_o Vdot_so + phi_o = F_o`` with ``F_o = D^T Lambda`` (see
:mod:`tosscatch.grasp.contacts`). Arm: ``M_r qddot + C_r qdot + N = tau + A_r^T Lambda``,
where ``A_r^T Lambda = -J^T sum Ad_{g_ct_i}^T B_c lambda_i`` is the reaction of the fingers
(Newton's third law, mapped to the tool and then to the joints). Stacked with
``V = [V_so; qdot]``, ``M = diag(M_o, M_r)``, ``Phi = [phi_o; C_r qdot + N]``,
``T = [0; tau]`` (Satici eq. (11)):

    [[M, -A^T], [-A, 0]] [Vdot; Lambda] + [Phi; 0] = [T; chi]

i.e. ``M Vdot + Phi = T + A^T Lambda`` and ``A Vdot + chi = 0``. Eliminating ``Vdot`` gives
Satici eq. (10): ``Lambda = (A M^-1 A^T)^-1 (A M^-1 (Phi - T) - chi)``. Only the 6
independent rows ``grasp.rows`` enter ``A`` (4k rows of rank 6 would make the KKT matrix
singular); the finger forces behind the resulting wrench are distributed afterwards by
:func:`tosscatch.grasp.forces.distribute_wrench`, which does not change the motion.

Integration: state ``(g_so, V_so, q, qdot)`` on SE(3) x R^6 x R^n x R^n, classical RK4 in
the Munthe-Kaas form (RKMK4) for ``g_so`` (``dexp^-1_{-xi}`` truncated after the ``ad^2`` term,
enough for order 4 because the Bernoulli number ``B_3`` vanishes), RK4 for the vector part,
joint torques held constant over a step (zero-order hold).

Constraint stabilisation: post-step projection of the dough onto the hand. Because the
rank-6 constraint ``A V = D (V_so - Ad_{g_ot} J qdot) = 0`` with ``D`` of full column rank
is equivalent to a rigid attachment, the projection sets ``g_so = g_st(q) g_to`` and
``V_so = Ad_{g_to}^-1 J qdot`` exactly; the arm state is not touched. The drift removed at
each step (before projection) is reported so that it can be judged.

Computation: the arm's terms come from the compiled chain (:mod:`tosscatch.robots.chain`,
one kernel for ``g_st``, ``J``, ``Jdot``, ``M``, ``C``, ``N``), and :meth:`GraspedSystem.step`
is one kernel (:func:`tosscatch.grasp._kernels.rkmk4_step`: the four stages' arm terms
(the later three with the bias ``C qdot + N`` by RNEA instead of ``C``), each stage's
accelerations from the arm's ``n`` unknowns with the constraint eliminated (``A_o = D_sel``
is invertible: :func:`~tosscatch.grasp._kernels.attached_terms`, the KKT solution of eq.
(11) by a Cholesky factorisation of ``M_r + (Ad J)^T M_o Ad J``; the full KKT solve where
that matrix is not positive definite to rounding, a diverging state), the RKMK4 update on the
dough's pose, the projection and the arm's terms at the new state, which the next control
tick reuses), so a step never returns to Python between stages. The NumPy path on
Pinocchio's terms (``_compiled = False``) is kept as the independent reference the tests
compare it with.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import pinocchio as pin

from tosscatch import _validate as v
from tosscatch._validate import Array
from tosscatch.bodies.dough import Dough
from tosscatch.errors import GraspError
from tosscatch.grasp import _kernels

# the compiled pieces other rooms' kernels call (the toss law's tracking tick and loop)
from tosscatch.grasp._kernels import arm_at as arm_at
from tosscatch.grasp._kernels import arm_slots as arm_slots
from tosscatch.grasp._kernels import attached_rates as attached_rates
from tosscatch.grasp._kernels import attached_terms as attached_terms
from tosscatch.grasp._kernels import constraint_residuals as constraint_residuals
from tosscatch.grasp._kernels import euler_pose as euler_pose
from tosscatch.grasp._kernels import project as project
from tosscatch.grasp._kernels import rkmk4_step as rkmk4_step
from tosscatch.grasp._kernels import rkmk4_step_from as rkmk4_step_from
from tosscatch.grasp._kernels import stage_rates as stage_rates
from tosscatch.grasp._kernels import system_terms_bias as system_terms_bias
from tosscatch.grasp.contacts import Grasp, constraint_matrix
from tosscatch.lie.fast import adjoint_transform, bracket, cross, inverse_se3
from tosscatch.robots.chain import dynamics_terms_unchecked
from tosscatch.robots.robot import DynamicsTerms, Robot

__all__ = ["ContactSolution", "GraspState", "GraspedSystem", "StepReport", "SystemTerms"]


@dataclass(frozen=True)
class GraspState:
    """State of the arm with the grasped dough.

    Attributes:
        g_so: dough pose in the world frame, (4, 4).
        V_so: dough body twist ``[v; w]``, (6,) [m/s, rad/s].
        q: joint angles, (n,) [rad]. qdot: joint rates, (n,) [rad/s].
        t: time on the scenario clock [s] (the dough's shape law reads it).
    """

    g_so: Array
    V_so: Array
    q: Array
    qdot: Array
    t: float = 0.0


@dataclass(frozen=True)
class SystemTerms:
    """Everything of Satici eq. (11) at one state, for the independent rows only.

    Attributes:
        arm: the arm's :class:`~tosscatch.robots.robot.DynamicsTerms`.
        M: ``diag(M_o, M_r)``, (6 + n, 6 + n). Phi: ``[phi_o; C qdot + N]``, (6 + n,).
        A: the independent constraint rows, (6, 6 + n). chi: their ``chi``, (6,).
        M_o: dough mass matrix (6, 6). phi_o: dough bias wrench (6,) [N, N m].
    """

    arm: DynamicsTerms
    M: Array
    Phi: Array
    A: Array
    chi: Array
    M_o: Array
    phi_o: Array


@dataclass(frozen=True)
class ContactSolution:
    """Solution of Satici eq. (11) for given torques.

    Attributes:
        Vdot: ``[Vdot_so; qddot]``, (6 + n,) [m/s^2, rad/s^2].
        Lambda: multipliers of the independent rows, (6,) [N, N m].
        F_o: body wrench of the fingers on the dough, ``A_o^T Lambda``, (6,) [N, N m].
    """

    Vdot: Array
    Lambda: Array
    F_o: Array


@dataclass(frozen=True)
class StepReport:
    """What one integration step removed by projection.

    Attributes:
        velocity_drift: ``|A V|`` before projection [m/s, rad/s].
        pose_drift: ``|log(g_to^-1 g_st^-1 g_so)|`` before projection [m, rad].
    """

    velocity_drift: float
    pose_drift: float


def _exp6(xi: Array) -> Array:
    # Pinocchio's exponential directly: this is the inner loop of the integrator.
    return np.asarray(pin.exp6(pin.Motion(xi)).homogeneous)


def _dexpinv(xi: Array, V: Array) -> Array:
    """xi' for ``g = g0 exp(xi)`` with body velocity ``V``: ``dexp^-1_{-xi}(V)``.

    ``d/dt exp(xi) = exp(xi) dexp_{-xi}(xi')`` for the body (left-trivialised) velocity, so
    ``xi' = V + [xi, V]/2 + [xi, [xi, V]]/12 + O(|xi|^4)`` (note the + sign of the first
    bracket, opposite to the spatial form ``y' = A y``).
    """
    b1 = bracket(xi, V)
    return V + 0.5 * b1 + bracket(xi, b1) / 12.0


def _non_finite(y1: Array, n: int, t: float) -> tuple[GraspState, StepReport]:
    """The state (``g_so`` all NaN) and report (infinite drift) of a step that diverged."""
    nan = np.full((4, 4), np.nan)
    bad = GraspState(g_so=nan, V_so=y1[:6], q=y1[6 : 6 + n], qdot=y1[6 + n :], t=t)
    return bad, StepReport(velocity_drift=math.inf, pose_drift=math.inf)


class GraspedSystem:
    """The arm and the grasped dough as one constrained mechanical system.

    Args:
        robot: the arm (its model's gravity must match ``gravity``).
        dough: the dough.
        grasp: the grasp (finger frames and the fixed offset ``g_to``).
        gravity: gamma [m/s^2] acting on the dough along ``-e3`` (world z up).

    Raises:
        GraspError: ``gravity`` negative or inconsistent with the robot's gravity vector.
    """

    #: ``True``: the arm's terms by the compiled chain (:mod:`tosscatch.robots.chain`) and
    #: :meth:`step` as the one kernel :func:`~tosscatch.grasp._kernels.rkmk4_step`;
    #: ``False``: the independent reference, Pinocchio's terms and the step in NumPy
    #: (:meth:`_step_reference`), which the tests compare the compiled path with.
    _compiled: ClassVar[bool] = True

    def __init__(self, robot: Robot, dough: Dough, grasp: Grasp, gravity: float = 9.81) -> None:
        g = v.nonnegative(gravity, "gravity", GraspError)
        robot_g = robot.gravity_vector
        if not np.allclose(robot_g, [0.0, 0.0, -g], atol=1e-9):
            raise GraspError(
                "gravity",
                f"dough gravity {g} m/s^2 along -z differs from the robot's {robot_g.tolist()}",
            )
        self.robot = robot
        self.dough = dough
        self.grasp = grasp
        self.gravity = g
        self.n = robot.n
        self._rows = list(grasp.rows)
        self._D_sel = np.ascontiguousarray(grasp.D[self._rows])
        self._D_all = np.array(grasp.D, dtype=float)  # writable: the loop kernel's signature
        self._rigid_M_o: Array | None = None
        if dough.is_rigid:
            self._rigid_M_o = dough.mass_matrix(0.0)
            self._rigid_M_o.setflags(write=False)
        self._zero_rate = np.zeros((3, 3))
        self._weight = dough.mass * g  # m gamma [N]
        self._Ad_ot = adjoint_transform(inverse_se3(grasp.g_to))
        self._chain = robot.chain.arrays()
        self._g_to = np.array(grasp.g_to, dtype=float)  # writable: the kernel's one signature
        self._rigid_stages: tuple[Array, Array] | None = None
        if self._rigid_M_o is not None:  # M_o and dI/dt at the step's three stage times
            self._rigid_stages = (np.stack([self._rigid_M_o] * 3), np.zeros((3, 3, 3)))
        self._rigid_ticks: dict[int, tuple[Array, ...]] = {}  # tick_inputs' inertias
        # Two entries each, newest first: a control tick evaluates its state and the
        # look-ahead state, then the first integrator stage returns to its state.
        self._cache: list[tuple[tuple[bytes, bytes], DynamicsTerms]] = []
        self._terms_cache: list[tuple[tuple[bytes, bytes, bytes, float], SystemTerms]] = []

    # ------------------------------------------------------------------ states

    def initial_state(self, q: Any, qdot: Any = None, t: float = 0.0) -> GraspState:
        """The dough resting in the hand: ``g_so = g_st(q) g_to``, ``V_so = Ad_{g_to}^-1 J qdot``.

        Args:
            q: joint angles (n,) [rad]. qdot: joint rates (n,) [rad/s], default zero.
            t: scenario time [s].
        """
        qv = v.vector(q, self.n, "q", GraspError)
        dq = np.zeros(self.n) if qdot is None else v.vector(qdot, self.n, "qdot", GraspError)
        tt = v.scalar(t, "t", GraspError)
        return self._attach(qv, dq, tt)

    def _attach(self, q: Array, qdot: Array, t: float) -> GraspState:
        g_st = self.robot.fk(q)
        J = self.robot.body_jacobian(q)
        g_so = g_st @ self.grasp.g_to
        V_so = self._Ad_ot @ (J @ qdot)
        return GraspState(g_so=g_so, V_so=V_so, q=q.copy(), qdot=qdot.copy(), t=t)

    # ------------------------------------------------------------------ equations

    def _dough_terms(self, g_so: Array, V_so: Array, t: float) -> tuple[Array, Array]:
        """M_o and phi_o (Satici eq. (9)); torque part ``dI/dt w + w x I w`` (see bodies)."""
        dough = self.dough
        m = dough.mass
        vel, w = V_so[:3], V_so[3:]
        if self._rigid_M_o is not None:
            M_o, I, I_dot = self._rigid_M_o, self._rigid_M_o[3:, 3:], None
        else:
            I, I_dot = dough.inertia(t), dough.inertia_rate(t)
            M_o = np.zeros((6, 6))
            M_o[0, 0] = M_o[1, 1] = M_o[2, 2] = m
            M_o[3:, 3:] = I
        phi_o = np.empty(6)
        phi_o[:3] = m * cross(w, vel) + (m * self.gravity) * g_so[2, :3]
        phi_o[3:] = cross(w, I @ w) if I_dot is None else I_dot @ w + cross(w, I @ w)
        return M_o, phi_o

    def _arm_terms(self, q: Array, qdot: Array) -> DynamicsTerms:
        """Arm terms, reusing the last evaluation when ``(q, qdot)`` is the same state."""
        key = (q.tobytes(), qdot.tobytes())
        for cached_key, cached_arm in self._cache:
            if cached_key == key:
                return cached_arm
        if self._compiled:
            arm = DynamicsTerms(*dynamics_terms_unchecked(*self._chain, q, qdot))
        else:
            arm = self.robot.dynamics_terms_unchecked(q, qdot)
        self._cache = [(key, arm), *self._cache[:1]]
        return arm

    def terms(self, state: GraspState) -> SystemTerms:
        """Assemble Satici eq. (11) at ``state`` (independent rows only)."""
        arm = self._arm_terms(state.q, state.qdot)
        return self._terms(state.g_so, state.V_so, state.qdot, state.t, arm)

    def _terms(
        self, g_so: Array, V_so: Array, qdot: Array, t: float, arm: DynamicsTerms
    ) -> SystemTerms:
        # A control tick asks for the terms of the same state several times (the law, its
        # look-ahead, the force report, the first integrator stage).
        key = (g_so.tobytes(), V_so.tobytes(), qdot.tobytes(), t)
        cached = self._cached_terms(key, arm)
        if cached is not None:
            return cached
        terms = self._assemble(g_so, V_so, qdot, t, arm)
        self._terms_cache = [(key, terms), *self._terms_cache[:1]]
        return terms

    def _cached_terms(
        self, key: tuple[bytes, bytes, bytes, float], arm: DynamicsTerms
    ) -> SystemTerms | None:
        for cached_key, terms in self._terms_cache:
            if cached_key == key and terms.arm is arm:
                return terms
        return None

    def _assemble(
        self, g_so: Array, V_so: Array, qdot: Array, t: float, arm: DynamicsTerms
    ) -> SystemTerms:
        # the compiled algebra of grasp._kernels: the independent rows of constraint_matrix
        # and constraint_bias, sharing Ad_{g_ot}
        M_o, I_dot = self._dough_inertia(t)
        M, Phi, A, chi, phi_o = _kernels.system_terms(
            self._D_sel, M_o, I_dot, self._weight, arm.M, arm.C, arm.N, arm.J_body,
            arm.Jdot_body, arm.g_st, g_so, V_so, qdot,
        )  # fmt: skip
        return SystemTerms(arm=arm, M=M, Phi=Phi, A=A, chi=chi, M_o=M_o, phi_o=phi_o)

    def _dough_inertia(self, t: float) -> tuple[Array, Array]:
        """``M_o`` (6, 6) and ``dI/dt`` (3, 3) at ``t`` (constant for a rigid dough)."""
        if self._rigid_M_o is not None:
            return self._rigid_M_o, self._zero_rate
        M_o = np.zeros((6, 6))
        M_o[0, 0] = M_o[1, 1] = M_o[2, 2] = self.dough.mass
        M_o[3:, 3:] = self.dough.inertia(t)
        M_o.setflags(write=False)  # the kernels' one signature, as the rigid dough's frozen M_o
        return M_o, self.dough.inertia_rate(t)

    def solve(self, terms: SystemTerms, tau: Array) -> ContactSolution:
        """Accelerations and multipliers from one linear solve of Satici eq. (11).

        Raises:
            numpy.linalg.LinAlgError: the KKT matrix is singular (as ``numpy.linalg.solve``).
        """
        nv = 6 + self.n
        sol, regular = _kernels.kkt_solve(terms.M, terms.A, terms.Phi, terms.chi, tau)
        if not regular:
            raise np.linalg.LinAlgError("Singular matrix")
        Lam = sol[nv:]
        return ContactSolution(Vdot=sol[:nv], Lambda=Lam, F_o=self._D_sel.T @ Lam)

    def contact_forces_eq10(self, terms: SystemTerms, tau: Array) -> Array:
        """``Lambda = (A M^-1 A^T)^-1 (A M^-1 (Phi - T) - chi)`` (Satici eq. (10)), (6,)."""
        A = terms.A
        T = np.concatenate((np.zeros(6), tau))
        MiAt = np.linalg.solve(terms.M, A.T)
        lam = np.linalg.solve(A @ MiAt, A @ np.linalg.solve(terms.M, terms.Phi - T) - terms.chi)
        return np.asarray(lam, dtype=np.float64)

    # ------------------------------------------------------------------ integration

    def _rates(self, g_so: Array, y: Array, t: float, tau: Array) -> Array:
        """``[Vdot_so; qdot; qddot]`` at one integrator stage: the cached terms when the
        stage is a state already evaluated, else the two kernels called directly (no
        :class:`SystemTerms` built for a stage that is never asked for again)."""
        n = self.n
        V_so, q, qdot = y[:6], y[6 : 6 + n], y[6 + n :]
        arm = self._arm_terms(q, qdot)
        terms = self._cached_terms((g_so.tobytes(), V_so.tobytes(), qdot.tobytes(), t), arm)
        if terms is not None:
            M, Phi, A, chi = terms.M, terms.Phi, terms.A, terms.chi
        else:
            M_o, I_dot = self._dough_inertia(t)
            M, Phi, A, chi, _ = _kernels.system_terms(
                self._D_sel, M_o, I_dot, self._weight, arm.M, arm.C, arm.N, arm.J_body,
                arm.Jdot_body, arm.g_st, g_so, V_so, qdot,
            )  # fmt: skip
        sol, regular = _kernels.kkt_solve(M, A, Phi, chi, tau)
        if not regular:
            raise np.linalg.LinAlgError("Singular matrix")
        return np.concatenate((sol[:6], qdot, sol[6 : 6 + n]))

    def step(
        self, state: GraspState, tau: Array, dt: float, *, project: bool = True,
        drift: bool = True,
    ) -> tuple[GraspState, StepReport]:  # fmt: skip
        """One RKMK4 step of length ``dt`` [s] with constant torques ``tau`` (n,) [N m].

        Args:
            state: current state.
            tau: joint torques held over the step.
            dt: step [s].
            project: apply the post-step projection (module docstring); without it the
                drift accumulates and shows what the integrator alone does.
            drift: measure the drift the projection removes (``False``: the report holds
                NaN; for loops that do not read it).

        Returns:
            The new state and the drift that the projection removed. A step that stops
            being finite returns a non-finite state (``g_so`` all NaN) and infinite drift
            instead of raising; callers stop with a failure status.
        """
        if not self._compiled:
            return self._step_reference(state, tau, dt, project, drift)
        n, h, t0 = self.n, dt, state.t
        M_o3, I_dot3 = self._stage_inertias(t0, h)
        a0 = self._arm_terms(state.q, state.qdot)  # cached by the previous step
        status, g_raw, y1, g_proj, V_proj, *arm_terms = _kernels.rkmk4_step(
            *self._chain, self._D_sel, M_o3, I_dot3, self._weight, self._g_to, self._Ad_ot,
            state.g_so, state.V_so, state.q, state.qdot, a0.g_st, a0.J_body, a0.Jdot_body,
            a0.M, a0.C, a0.N, np.ascontiguousarray(tau, float), h,
        )  # fmt: skip
        if status == 1:
            raise np.linalg.LinAlgError("Singular matrix")
        if status == 2:
            return _non_finite(y1, n, t0 + h)
        new = GraspState(g_so=g_raw, V_so=y1[:6], q=y1[6 : 6 + n], qdot=y1[6 + n :], t=t0 + h)
        arm = DynamicsTerms(*arm_terms)
        self._cache = [((new.q.tobytes(), new.qdot.tobytes()), arm), *self._cache[:1]]
        vel, pose = self._residuals(new, arm.g_st, arm.J_body) if drift else (math.nan, math.nan)
        if project:
            new = GraspState(g_so=g_proj, V_so=V_proj, q=new.q, qdot=new.qdot, t=new.t)
        return new, StepReport(velocity_drift=vel, pose_drift=pose)

    @property
    def compiled(self) -> bool:
        """Whether :meth:`step` is the compiled kernel (``_compiled``; ``False``: the
        reference, which a fused tracking tick must not bypass)."""
        return self._compiled

    def tick_inputs(self, state: GraspState, dt: float, substeps: int) -> tuple[Any, ...]:
        """The grasp's arguments of :func:`tosscatch.control._kernels.tracking_tick` for a
        control tick of ``dt`` [s] from ``state`` held over ``substeps`` RKMK4 steps: the
        chain, ``D_sel``, the dough's inertias at the state and at ``t + dt/2``, those of
        the substeps' stages, the weight, ``g_to``, ``Ad_ot`` and the state (the kernel
        computes the arm's terms there)."""
        return (
            *self._chain, self._D_sel, *self._tick_inertias(state.t, dt, substeps),
            self._weight, self._g_to, self._Ad_ot, state.g_so, state.V_so, state.q, state.qdot,
        )  # fmt: skip

    def motion_inputs(
        self, t0: float, ticks: int, dt: float, substeps: int
    ) -> tuple[list[float], tuple[Array, ...]]:
        """For ``ticks`` control ticks of ``dt`` [s] from ``t0`` [s], each held over
        ``substeps`` RKMK4 steps: the clock at each tick (as the steps advance it) and the
        dough's inertias of :meth:`tick_inputs` for every tick but the last, stacked (a
        rigid dough's once, leading axis 1), for :func:`tosscatch.control._kernels.track_ticks`."""
        h = dt / substeps
        clock = [t0]
        for _ in range(ticks - 1):
            t = clock[-1]
            for _ in range(substeps):
                t = t + h  # the clock as GraspedSystem.step advances it
            clock.append(t)
        times = clock[:1] if self._rigid_stages is not None else clock[:-1]
        per_tick = [self._tick_inertias(t, dt, substeps) for t in times]
        return clock, tuple(np.stack([x[j] for x in per_tick]) for j in range(4))

    def loop_inputs(self, state: GraspState, inertias: tuple[Array, ...]) -> tuple[Any, ...]:
        """The grasp's arguments of :func:`tosscatch.control._kernels.track_ticks` from
        ``state``: the chain, ``D_sel``, all the grasp's rows ``D``, ``inertias`` (from
        :meth:`motion_inputs`), the weight, ``g_to``, ``Ad_ot`` and the state."""
        return (
            *self._chain, self._D_sel, self._D_all, *inertias, self._weight, self._g_to,
            self._Ad_ot, state.g_so, state.V_so, state.q, state.qdot,
        )  # fmt: skip

    def _tick_inertias(self, t: float, dt: float, substeps: int) -> tuple[Array, ...]:
        """The dough's ``M_o`` and ``dI/dt`` at ``t`` and ``t + dt/2`` (2, ...) and at the
        substeps' stages (substeps, 3, ...) (a rigid dough's: built once per ``substeps``)."""
        if self._rigid_stages is not None and substeps in self._rigid_ticks:
            return self._rigid_ticks[substeps]
        h = dt / substeps
        times = [t]
        for _ in range(substeps - 1):
            times.append(times[-1] + h)  # the clock as successive steps advance it
        stages = [self._stage_inertias(s, h) for s in times]
        ticks = [self._dough_inertia(s) for s in (t, t + 0.5 * dt)]
        out = (
            np.stack([m for m, _ in ticks]), np.stack([r for _, r in ticks]),
            np.stack([m for m, _ in stages]), np.stack([r for _, r in stages]),
        )  # fmt: skip
        if self._rigid_stages is not None:
            self._rigid_ticks[substeps] = out
        return out

    def remember_arm(self, state: GraspState, arm: DynamicsTerms) -> None:
        """Cache ``arm``, the arm's terms at ``state`` computed elsewhere (a fused tick)."""
        self._cache = [((state.q.tobytes(), state.qdot.tobytes()), arm), *self._cache[:1]]

    def _stage_inertias(self, t: float, h: float) -> tuple[Array, Array]:
        """``M_o`` (3, 6, 6) and ``dI/dt`` (3, 3, 3) at ``t``, ``t + h/2`` and ``t + h``."""
        if self._rigid_stages is not None:
            return self._rigid_stages
        stages = [self._dough_inertia(s) for s in (t, t + 0.5 * h, t + h)]
        return np.stack([m for m, _ in stages]), np.stack([r for _, r in stages])

    def _step_reference(
        self, state: GraspState, tau: Array, dt: float, project: bool, drift: bool
    ) -> tuple[GraspState, StepReport]:
        """:meth:`step` in NumPy on Pinocchio's terms (the independent reference)."""
        n = self.n
        h = dt
        g0 = state.g_so
        y0 = np.concatenate((state.V_so, state.q, state.qdot))
        t0 = state.t
        F1 = self._rates(g0, y0, t0, tau)
        K1 = y0[:6]
        xi2 = 0.5 * h * K1
        y2 = y0 + 0.5 * h * F1
        F2 = self._rates(g0 @ _exp6(xi2), y2, t0 + 0.5 * h, tau)
        K2 = _dexpinv(xi2, y2[:6])
        xi3 = 0.5 * h * K2
        y3 = y0 + 0.5 * h * F2
        F3 = self._rates(g0 @ _exp6(xi3), y3, t0 + 0.5 * h, tau)
        K3 = _dexpinv(xi3, y3[:6])
        xi4 = h * K3
        y4 = y0 + h * F3
        F4 = self._rates(g0 @ _exp6(xi4), y4, t0 + h, tau)
        K4 = _dexpinv(xi4, y4[:6])
        xi = h / 6.0 * (K1 + 2.0 * K2 + 2.0 * K3 + K4)
        y1 = y0 + h / 6.0 * (F1 + 2.0 * F2 + 2.0 * F3 + F4)
        g_raw = g0 @ _exp6(xi) if np.all(np.isfinite(xi)) else np.full((4, 4), np.nan)
        if not (np.all(np.isfinite(g_raw)) and np.all(np.isfinite(y1))):
            return _non_finite(y1, n, t0 + h)
        g1 = g_raw  # exp6 is a rigid motion to rounding; the projection resets g_so anyway
        new = GraspState(g_so=g1, V_so=y1[:6], q=y1[6 : 6 + n], qdot=y1[6 + n :], t=t0 + h)
        arm = self._arm_terms(new.q, new.qdot)
        vel, pose = self._residuals(new, arm.g_st, arm.J_body) if drift else (math.nan, math.nan)
        if project:
            g_so = arm.g_st @ self.grasp.g_to
            V_so = self._Ad_ot @ (arm.J_body @ new.qdot)
            new = GraspState(g_so=g_so, V_so=V_so, q=new.q, qdot=new.qdot, t=new.t)
        return new, StepReport(velocity_drift=vel, pose_drift=pose)

    def predict_euler(self, state: GraspState, tau: Array, h: float) -> GraspState:
        """One explicit Euler step of length ``h`` [s] on SE(3) x R^20 (no projection).

        A cheap first-order look-ahead (used to evaluate a sampled controller at the middle
        of its hold interval), not an integrator.
        """
        n = self.n
        sol = self.solve(self.terms(state), tau)
        return GraspState(
            g_so=state.g_so @ _exp6(h * state.V_so),
            V_so=state.V_so + h * sol.Vdot[:6],
            q=state.q + h * state.qdot,
            qdot=state.qdot + h * sol.Vdot[6 : 6 + n],
            t=state.t + h,
        )

    def clear_cache(self) -> None:
        """Forget the cached arm and system terms (for timing a full evaluation)."""
        self._cache = []
        self._terms_cache = []

    # ------------------------------------------------------------------ diagnostics

    def residuals(self, state: GraspState, arm: DynamicsTerms | None = None) -> tuple[float, float]:
        """Constraint residuals ``(|A V| [m/s, rad/s], |log(g_to^-1 g_st^-1 g_so)| [m, rad])``.

        ``A`` holds all 4k rows here (not only the independent ones).

        Args:
            state: the state.
            arm: the arm terms at ``state`` if already computed (saves a Pinocchio pass).
        """
        if arm is not None:
            return self._residuals(state, arm.g_st, arm.J_body)
        return self._residuals(state, self.robot.fk(state.q), self.robot.body_jacobian(state.q))

    def _residuals(self, state: GraspState, g_st: Array, J: Array) -> tuple[float, float]:
        A = constraint_matrix(self.grasp, state.g_so, g_st, J)
        vel = float(np.linalg.norm(A @ np.concatenate((state.V_so, state.qdot))))
        err = inverse_se3(self.grasp.g_to) @ inverse_se3(g_st) @ state.g_so
        pose = float(np.linalg.norm(pin.log6(pin.SE3(err)).vector))
        return vel, pose

    def energy(self, state: GraspState) -> float:
        """Total mechanical energy of arm and dough [J] (dough potential ``m gamma z``)."""
        M_o, _ = self._dough_terms(state.g_so, state.V_so, state.t)
        kin_o = 0.5 * float(state.V_so @ M_o @ state.V_so)
        pot_o = self.dough.mass * self.gravity * float(state.g_so[2, 3])
        return (
            kin_o
            + pot_o
            + self.robot.kinetic_energy(state.q, state.qdot)
            + self.robot.potential_energy(state.q)
        )

    def holding_torques(self, state: GraspState) -> Array:
        """Torques that compensate the gravity of arm and dough: ``N(q) + J^T Ad_{g_ot}^T w_g``.

        ``w_g = [m gamma R_so^T e3; 0]`` is the body wrench the fingers must supply against
        gravity; the arm carries its reaction. At rest these torques keep the system at rest.
        """
        g_st = self.robot.fk(state.q)
        J = self.robot.body_jacobian(state.q)
        N = self.robot.gravity(state.q)
        w_g = np.zeros(6)
        w_g[:3] = self.dough.mass * self.gravity * state.g_so[2, :3]
        g_ot = inverse_se3(state.g_so) @ g_st
        return N + J.T @ adjoint_transform(g_ot).T @ w_g
