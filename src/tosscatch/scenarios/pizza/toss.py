"""The toss phase of the pizza scenario (Satici Secs. VI-A, VII), reusable by the full scenario.

:func:`toss_phase` (unchecked, for the pipeline) and :func:`run_toss` (the toss scenario's
entry point: it validates its parameters first) simulate the arm holding the dough (the DAE of
:class:`~tosscatch.grasp.GraspedSystem`) under the toss law of
:class:`~tosscatch.control.toss.TossController` at ``toss.control_rate`` (torques held
between ticks), and releases the dough at the first tick where
``|V_so - V_so,d| < toss.release_tolerance``. From then on the dough flies freely
(:mod:`tosscatch.bodies`); the returned :class:`TossResult` carries the release state.

Beyond the paper, every tick records how the three fingers share the wrench
(:func:`~tosscatch.grasp.distribute_wrench`) and checks it against the soft-finger friction
model. A controller-independent bound explains the outcome: the yaw angular momentum
``I_zz w_z`` at release must come from finger forces, each giving at most
``(rho_i mu + gamma) f_n,i`` of yaw torque (``rho_i`` its distance from the axis), while the
normal forces carry the vertical impulse ``int sum f_n dt ~ m (v_z + gamma_g T)`` over a toss
of duration ``T``. Hence ``mu >= (I_zz w_z / (m (v_z + g T)) - gamma) / max rho_i``
(``friction_mu_lower_bound``); for a 30 cm dough, fingers at 0.6 r and the paper's 5 turns in
0.08 s it is about 1.5, so no controller can do this toss with mu = 0.8. The result says so
(status ``friction_exceeded``) instead of hiding it.

Statuses: ``"ok"`` (released, some finger forces realise every tick's wrench inside the
friction cones, :func:`~tosscatch.grasp.min_friction_along`, and the executed ticks stay
within the arm's joint limits, :func:`~tosscatch.robots.limit_usage`), ``"friction_exceeded"``
(``mu_required > mu``), ``"pulling_finger"`` (no finger forces exist: some finger would have
to pull), ``"below_min_normal_force"`` (likewise with ``fingers.min_normal_force`` > 0: no
finger forces keep every normal force at that preload), ``"limits_exceeded"`` (friction
holds, a joint limit does not), ``"not_released"`` (tolerance not reached within
``toss.max_duration``), ``"arm_singular"`` (the smallest singular value of the body
Jacobian fell below 0.01 before the release: a slow toss runs the hand out of reach),
``"non_finite"`` (the simulation blew up).

Control is sampled: the torques of eq. (16) are computed at each tick of
``toss.control_rate`` and held (zero-order hold) while the DAE is integrated. The law is
exact in continuous time; a plain hold adds an error of order ``dt`` times the rate of change
of the state-dependent terms, which is large here (the hand spins at ~49 rad/s): at 1 kHz
with ``K_d = 80 I`` the twist error stops following ``exp(-80 t)`` after 0.08 s and the
release comes only at 0.16 s. With ``toss.hold_compensation`` (default) the law is evaluated
at the state predicted half a period ahead (one explicit Euler step with the torques of the
current state), which makes the hold error second order: the twist error then stays within
1.5 % of ``exp(-K_d t) |e_0|`` for gains 70-95 I at 1 kHz.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from tosscatch._validate import Array
from tosscatch.bodies.dough import Dough, DoughState
from tosscatch.bodies.flight import FlightTrajectory, simulate_flight
from tosscatch.bodies.projectile import desired_release_twist
from tosscatch.control.toss import TossCommand, TossController
from tosscatch.errors import ConfigError
from tosscatch.grasp import (
    FrictionRequirement,
    Grasp,
    GraspedSystem,
    GraspState,
    contact_frames_under_disc,
    distribute_wrench,
    make_grasp,
    min_friction_along,
)
from tosscatch.robots import LimitUsage, Robot, limit_usage
from tosscatch.scenarios.pizza.arm import fingertips_of, grasp_on_fingertips
from tosscatch.scenarios.pizza.brake import ExecutedBrake
from tosscatch.scenarios.pizza.config import PizzaConfig, PizzaParams, TossSetup, make_dough
from tosscatch.scenarios.pizza.plain import plain
from tosscatch.scenarios.pizza.statuses import TossStatus

__all__ = [
    "FlightSegment",
    "TossReport",
    "TossResult",
    "check_toss_config",
    "commanded_twist",
    "fly_after_release",
    "friction_bound",
    "make_toss_grasp",
    "run_toss",
    "toss_phase",
    "toss_trajectories",
]

log = logging.getLogger(__name__)

_SINGULAR_SIGMA = 0.01  # [m/s or rad/s per rad/s] smallest singular value of J_body accepted

#: Anything that carries the toss's keys (a validated configuration or its toss setup).
TossKeys = TossSetup | PizzaParams | PizzaConfig


@dataclass(frozen=True)
class TossReport:
    """The toss's numbers: ``summary.json``'s ``"toss"`` object, one field per key.

    Twists are body twists ``[v; w]`` [m/s, rad/s]; times on the toss's clock [s from its
    start]; ``None`` where the toss ended before the quantity existed.
    """

    status: TossStatus
    desired_twist_unperturbed: Array  # (6,) Satici Table I
    commanded_twist: Array  # (6,) desired plus the perturbation
    release_time: float | None  # [s]
    release_twist: Array | None  # (6,)
    release_position: Array | None  # (3,) [m] centre of mass, world
    release_velocity_world: Array | None  # (3,) [m/s]
    release_twist_error_norm: float  # |V_end - V_cmd|
    release_twist_error_relative: float  # largest entry error / largest commanded entry [-]
    max_constraint_residual: float
    max_constraint_drift_per_step: float
    constraint_stabilisation: str
    integrator: str
    hold_compensation: bool
    min_normal_force: float | None  # [N] of the distributed forces
    friction_ok: bool  # the exact requirement is met
    mu: float  # [-] the fingers' Coulomb coefficient
    torsional_friction: float  # [m]
    max_tangential_to_normal_ratio: float  # of the distributed forces [-]
    max_torsion_to_normal_ratio: float  # [m]
    friction_mu_lower_bound: float  # controller-independent bound (module docstring)
    mu_required: float | None  # the least mu any finger forces need (None: none suffice)
    mu_required_time: float | None  # [s] where it is needed
    min_normal_force_allowed: float  # [N]
    limit_usage: LimitUsage  # peak per-joint |value| / limit along the executed ticks
    peak_joint_torque: float  # [N m]
    peak_joint_torques: Array  # (n,) [N m]
    max_torque_residual: float
    max_wrench_distribution_residual: float
    K_d: Array  # (6, 6) [1/s]
    release_tolerance: float  # [m/s, rad/s]
    control_rate: float  # [Hz]
    substeps: int
    ticks: int
    l_h: float  # [m]
    finger_positions_dough: Array  # (k, 3) [m]
    constraint_rows: list[int] = field(default_factory=list)
    # the planned toss (toss.mode = "planned"; None in the paper's mode)
    mode: str = "paper"
    peak_dough_acceleration: float | None = None  # [m/s^2] executed, world
    duration: dict[str, float] | None = None  # [s] "planned", "executed" (rest to release)
    release: dict[str, Any] | None = None  # the separation, executed (planned_toss)
    plan: dict[str, Any] | None = None  # the plan's own numbers (TossPlan.summary)
    paper_target: dict[str, Any] | None = None  # the paper's target against the limits


@dataclass(frozen=True)
class TossResult:
    """Outcome of :func:`toss_phase`; arrays are sampled at the control ticks, release last.

    Attributes:
        status: see the module docstring.
        t: scenario time (N,) [s].
        q, qdot: joint angles and rates (N, n) [rad, rad/s].
        tau: joint torques applied from each tick on (N, n) [N m] (the last row, at the
            release, repeats the previous command).
        g_so: dough poses in the world ``s`` frame (N, 4, 4) [m]. g_st: tool poses in the
            world frame (N, 4, 4) [m] (``T_world_tool`` in the run folder).
        V_so: dough body twists ``[v; w]`` (N, 6) [m/s, rad/s].
        twist_error: ``|V_so - V_so,d|`` (N,) [m/s, rad/s] (2-norm of the stacked twist).
        finger_forces: per finger ``[f_x, f_y, f_z, m_z]`` in its contact frame (N, k, 4)
            [N, N m], sharing the wrench that the applied torques produce at each tick
            (zeros at the release, when the fingers open; NaN when the toss failed).
        finger_points_world: contact points (N, k, 3) [m].
        constraint_residual: ``max(|A V|, pose error)`` after each step's projection (N,)
            [m/s, rad/s and m, rad, mixed as in the projection].
        constraint_drift: the same before projection, i.e. what one step drifts (N,).
        release: the dough's free-flight state at the release (``t`` on the scenario clock);
            ``None`` only when ``status`` is ``not_released``, ``arm_singular`` or
            ``non_finite``.
        q_release, qdot_release: arm state at the release (n,) [rad, rad/s] (the last
            sample otherwise).
        report: the toss's numbers (:class:`TossReport`).
        brake: the planned toss's brake executed on the bare arm after the release
            (:mod:`~tosscatch.scenarios.pizza.brake`; None for the paper's toss).
    """

    status: TossStatus
    t: Array
    q: Array
    qdot: Array
    tau: Array
    g_so: Array
    g_st: Array
    V_so: Array
    twist_error: Array
    finger_forces: Array
    finger_points_world: Array
    constraint_residual: Array
    constraint_drift: Array
    release: DoughState | None
    q_release: Array
    qdot_release: Array
    report: TossReport
    brake: ExecutedBrake | None = None  # the planned toss's executed brake (release first)

    @property
    def released(self) -> bool:
        """True when the dough left the hand with the commanded twist."""
        return self.release is not None

    def summary(self) -> dict[str, Any]:
        """The ``"toss"`` object of ``summary.json`` (plain data, a fresh copy)."""
        out: dict[str, Any] = plain(self.report)
        return out


def make_toss_grasp(config: TossKeys, dough: Dough) -> Grasp:
    """The grasp of ``config``: fingers under the dough, the dough ``l_h`` above the tool
    (``[robot] fingertips``, when given, are the contacts: :mod:`.arm`).

    Raises:
        GraspError: fingers outside the dough or a layout that does not fix it.
    """
    tips = fingertips_of(config)
    if tips is not None:
        g_oc, g_to = grasp_on_fingertips(tips, dough.thickness)  # type: ignore[arg-type]
        return make_grasp(g_oc, g_to, dough_radius=dough.radius)
    f = config.fingers
    g_oc = contact_frames_under_disc(
        dough.radius,  # type: ignore[arg-type]
        dough.thickness,  # type: ignore[arg-type]
        count=f.count,
        radius_fraction=f.radius_fraction,
        phase=math.radians(f.phase_deg),
    )
    g_to = np.eye(4)
    g_to[2, 3] = config.l_h
    return make_grasp(g_oc, g_to, dough_radius=dough.radius)


def _midpoint_command(
    system: GraspedSystem,
    controller: TossController,
    state: GraspState,
    tau: Array,
    dt: float,
) -> TossCommand:
    """Evaluate the toss law at the state predicted half a control period ahead.

    The torques are held for ``dt``; evaluating the law at ``t + dt/2`` (predicted by one
    explicit Euler step with the torques ``tau`` of the current state) makes the hold error
    of the closed loop second order in ``dt`` instead of first order.
    """
    mid = system.predict_euler(state, tau, 0.5 * dt)
    return controller.command(system.terms(mid), mid.V_so)


def check_toss_config(config: PizzaParams | PizzaConfig) -> None:
    """Every check :func:`run_toss` makes before simulating, without simulating.

    Raises:
        ConfigError: a parameter out of range (naming the dotted field).
        GraspError: a finger layout that does not fix the dough, or fingers outside it.
    """
    config.validate()
    make_toss_grasp(config, make_dough(config.dough))
    commanded_twist(config.toss_setup())


def friction_bound(setup: TossSetup, dough: Dough, grasp: Grasp, V: Array, T: float) -> float:
    """Controller-independent lower bound on mu (module docstring)."""
    I_zz = float(dough.inertia(0.0)[2, 2])
    impulse = dough.mass * (abs(float(V[2])) + setup.gravity * T)
    rho = float(np.max(np.linalg.norm(grasp.g_oc[:, :2, 3], axis=1)))
    needed = I_zz * abs(float(V[5])) / max(impulse, 1e-12)
    return max(0.0, (needed - setup.fingers.torsional_friction) / rho)


def commanded_twist(setup: TossSetup) -> tuple[Array, Array]:
    """``(V_d0, V_cmd)``: the desired release twist of Table I and it plus the perturbation.

    Raises:
        ConfigError: ``toss.h_d`` / ``toss.n_d`` give no release twist.
    """
    tp = setup.toss
    try:
        V_d0 = desired_release_twist(tp.h_d, tp.n_d, setup.gravity)
    except ValueError as err:  # BodyError naming h_d / n_d
        raise ConfigError(f"toss.{getattr(err, 'field', 'h_d')}", str(err)) from err
    return V_d0, V_d0 + np.asarray(tp.twist_perturbation, dtype=float)


def run_toss(
    config: PizzaParams | PizzaConfig,
    robot: Robot | None = None,
    dough: Dough | None = None,
    *,
    t0: float = 0.0,
    progress: Callable[[float], None] | None = None,
) -> TossResult:
    """Simulate the toss phase from rest in the hand to the release (the toss scenario).

    Args:
        config: scenario parameters (validated here, the API boundary).
        robot: the arm (default the config's ``robot``, with its gravity).
        dough: the dough in the hand (default: ``config.dough`` with its shape held).
        t0: scenario time at the start of the toss [s].
        progress: called with the elapsed toss time [s] after each tick.

    Returns:
        A :class:`TossResult` (expected failures are statuses, not exceptions).

    Raises:
        ConfigError: a parameter out of range (naming the dotted field), or ``config`` of
            the wrong type.
        GraspError: a finger layout that does not fix the dough, or fingers outside it.
    """
    if not isinstance(config, (PizzaParams, PizzaConfig)):
        raise ConfigError(
            "config", f"must be a PizzaParams or a PizzaConfig, got {type(config).__name__}"
        )
    config = config.validate()
    setup = config.toss_setup()
    if robot is None:
        robot = config.arm()
    if dough is None:
        dough = make_dough(setup.dough)
    return toss_phase(setup, robot, dough, t0=t0, progress=progress)


class _TossLog:
    """Per-tick rows and running extremes of the toss loop."""

    KEYS = ("t", "q", "qdot", "tau", "g_so", "g_st", "V_so", "err", "lam", "fingers", "res")

    def __init__(self) -> None:
        self.rows: dict[str, list[Any]] = {k: [] for k in (*self.KEYS, "drift")}
        self.tangential_max = self.torsion_max = 0.0
        self.min_normal = math.inf
        self.torque_residual = self.wrench_residual = 0.0
        self.wrenches: list[Array] = []  # the fingers' body wrench on the dough, per tick

    def state(self, state: GraspState, g_st: Array, err: float, res: float, drift: float,
              fingers: Array) -> None:  # fmt: skip
        r = self.rows
        r["t"].append(state.t)
        r["q"].append(state.q)
        r["qdot"].append(state.qdot)
        r["g_so"].append(state.g_so)
        r["g_st"].append(g_st.copy())
        r["V_so"].append(state.V_so)
        r["err"].append(err)
        r["res"].append(res)
        r["drift"].append(drift)
        r["fingers"].append(fingers)

    def end(self, tau: Array, lam: Array) -> None:
        self.rows["tau"].append(tau)
        self.rows["lam"].append(lam)

    def arrays(self) -> dict[str, Array]:
        return {k: np.array(v_, dtype=float) for k, v_ in self.rows.items()}


def _stop_status(state: GraspState, J_body: Array, err: float, tolerance: float) -> str | None:
    """Why the toss stops at this tick before commanding (None: it goes on)."""
    if not (np.all(np.isfinite(state.V_so)) and np.all(np.isfinite(state.qdot))):
        return "non_finite"
    if float(np.linalg.svd(J_body, compute_uv=False)[-1]) < _SINGULAR_SIGMA:
        return "arm_singular"
    if err < tolerance:
        return "released"
    return None


def _simulate(
    setup: TossSetup,
    system: GraspedSystem,
    V_cmd: Array,
    t0: float,
    progress: Callable[[float], None] | None,
) -> tuple[str, GraspState, _TossLog]:
    """The toss loop: ``(loop status, final state, log)``; status ``released`` or a failure."""
    tp, grasp = setup.toss, system.grasp
    controller = TossController(tp.K_d_matrix, V_cmd)
    dt = 1.0 / tp.control_rate
    h = dt / tp.substeps
    max_ticks = math.ceil(tp.max_duration / dt - 1e-9)
    mu, gamma = setup.fingers.mu, setup.fingers.torsional_friction
    state: GraspState = system.initial_state(np.asarray(setup.q0, dtype=float), t=t0)
    book = _TossLog()
    tau = np.zeros(system.robot.n)
    drift = 0.0
    g_oc_points = grasp.g_oc[:, :, 3]  # homogeneous contact points in the dough frame
    for tick in range(max_ticks + 1):
        terms = system.terms(state)
        err_norm = float(np.linalg.norm(state.V_so - V_cmd))
        vel_res, pose_res = system.residuals(state, terms.arm)
        fingers = (state.g_so @ g_oc_points.T).T[:, :3]
        book.state(state, terms.arm.g_st, err_norm, max(vel_res, pose_res), drift, fingers)
        stop = _stop_status(state, terms.arm.J_body, err_norm, tp.release_tolerance)
        if stop is not None or tick == max_ticks:
            opened = stop == "released"  # the fingers open
            book.end(tau, np.zeros((grasp.k, 4)) if opened else np.full((grasp.k, 4), np.nan))
            return stop or "not_released", state, book
        with np.errstate(all="ignore"):
            cmd = controller.command(terms, state.V_so)
            if tp.hold_compensation:
                cmd = _midpoint_command(system, controller, state, cmd.tau, dt)
        tau = cmd.tau
        book.torque_residual = max(book.torque_residual, cmd.torque_residual)
        # the wrench the fingers actually apply at this tick under the applied torques
        F_o = system.solve(terms, tau).F_o
        book.wrenches.append(F_o)
        forces = distribute_wrench(grasp, F_o, mu, gamma)
        book.wrench_residual = max(book.wrench_residual, forces.wrench_residual)
        book.min_normal = min(book.min_normal, float(np.min(forces.normal)))
        book.tangential_max = max(book.tangential_max, float(np.max(forces.tangential_ratio)))
        book.torsion_max = max(book.torsion_max, float(np.max(forces.torsion_ratio)))
        book.end(tau, forces.lam)
        drift = 0.0
        for _ in range(tp.substeps):
            with np.errstate(all="ignore"):
                state, report = system.step(state, tau, h)
            drift = max(drift, report.velocity_drift, report.pose_drift)
            if not math.isfinite(drift):
                break
        if not math.isfinite(drift) or not np.all(np.isfinite(tau)):
            return "non_finite", state, book
        if progress is not None:
            progress(state.t - t0)
    raise AssertionError("unreachable: the last tick returns")  # pragma: no cover


def _release_state(state: GraspState) -> DoughState:
    R = state.g_so[:3, :3]
    return DoughState(
        p=state.g_so[:3, 3].copy(), v=R @ state.V_so[:3], R=R.copy(),
        omega=state.V_so[3:].copy(), t=state.t,
    )  # fmt: skip


def _toss_status(
    loop: str, setup: TossSetup, mu_status: str, mu: float, within: bool
) -> TossStatus:
    """The toss's status once released: the exact friction requirement decides first."""
    if loop == "non_finite":
        return "non_finite"
    if loop == "arm_singular":
        return "arm_singular"
    if loop != "released":
        return "not_released"
    if mu_status == "infeasible":  # no finger forces, whatever mu
        return (
            "below_min_normal_force" if setup.fingers.min_normal_force > 0.0 else "pulling_finger"
        )
    if mu > setup.fingers.mu:
        return "friction_exceeded"
    return "ok" if within else "limits_exceeded"


def toss_phase(
    setup: TossSetup,
    robot: Robot,
    dough: Dough,
    *,
    t0: float = 0.0,
    progress: Callable[[float], None] | None = None,
) -> TossResult:
    """The toss phase of the pipeline (unchecked: ``setup`` comes from a validated config).

    Args:
        setup: the toss's keys (:meth:`PizzaConfig.toss_setup`).
        robot: the arm.
        dough: the dough in the hand (its shape held).
        t0: scenario time at the start of the toss [s].
        progress: called with the elapsed toss time [s] after each tick.

    Raises:
        ConfigError: ``toss.h_d`` / ``toss.n_d`` give no release twist.
        GraspError: a finger layout that does not fix the dough, or fingers outside it.
    """
    V_d0, V_cmd = commanded_twist(setup)
    grasp = make_toss_grasp(setup, dough)
    system = GraspedSystem(robot, dough, grasp, setup.gravity)
    loop, state, book = _simulate(setup, system, V_cmd, t0, progress)
    arr = book.arrays()
    gamma = setup.fingers.torsional_friction
    usage = limit_usage(robot, arr["t"], arr["q"], arr["qdot"], arr["tau"])
    wrenches = np.array(book.wrenches) if book.wrenches else np.zeros((0, 6))
    requirement = min_friction_along(grasp, wrenches, gamma, setup.fingers.min_normal_force)
    release = _release_state(state) if loop == "released" else None
    status = _toss_status(loop, setup, requirement.status, requirement.mu, usage.within)
    duration = float(state.t - t0)
    log.info("toss %s after %.4f s", status, duration)
    ended = _Ended(status, state, release, arr, book, usage, requirement)
    report = _report(setup, ended, (V_d0, V_cmd), dough, grasp, t0)
    return TossResult(
        status=status, t=arr["t"], q=arr["q"], qdot=arr["qdot"], tau=arr["tau"],
        g_so=arr["g_so"], g_st=arr["g_st"], V_so=arr["V_so"], twist_error=arr["err"],
        finger_forces=arr["lam"], finger_points_world=arr["fingers"],
        constraint_residual=arr["res"], constraint_drift=arr["drift"], release=release,
        q_release=state.q.copy(), qdot_release=state.qdot.copy(), report=report,
    )  # fmt: skip


@dataclass(frozen=True)
class _Ended:
    """How the toss loop ended and what it logged."""

    status: TossStatus
    state: GraspState
    release: DoughState | None
    arr: dict[str, Array]
    book: _TossLog
    usage: LimitUsage
    requirement: FrictionRequirement


def _report(
    setup: TossSetup,
    ended: _Ended,
    twists: tuple[Array, Array],
    dough: Dough,
    grasp: Grasp,
    t0: float,
) -> TossReport:
    """The toss's numbers from the loop's log (see :class:`TossReport`)."""
    tp, fingers = setup.toss, setup.fingers
    status, state, release, arr = ended.status, ended.state, ended.release, ended.arr
    book, usage, requirement = ended.book, ended.usage, ended.requirement
    V_d0, V_cmd = twists
    duration = float(state.t - t0)
    tau = arr["tau"]
    peak = np.max(np.abs(tau), axis=0) if len(tau) else np.zeros(arr["q"].shape[-1])
    V_end = state.V_so
    released = release is not None
    return TossReport(
        status=status,
        desired_twist_unperturbed=V_d0,
        commanded_twist=V_cmd,
        release_time=duration if released else None,
        release_twist=V_end if released else None,
        release_position=release.p if release is not None else None,
        release_velocity_world=release.v if release is not None else None,
        release_twist_error_norm=float(np.linalg.norm(V_end - V_cmd)),
        release_twist_error_relative=float(np.max(np.abs(V_end - V_cmd)) / np.max(np.abs(V_cmd))),
        max_constraint_residual=float(np.max(arr["res"])),
        max_constraint_drift_per_step=float(np.max(arr["drift"])),
        constraint_stabilisation="post-step projection of the dough onto the hand",
        integrator="RKMK4 on SE(3) x R^20, torques held over each control period",
        hold_compensation=tp.hold_compensation,
        min_normal_force=book.min_normal if math.isfinite(book.min_normal) else None,
        friction_ok=bool(requirement.status == "ok" and requirement.mu <= fingers.mu),
        mu=fingers.mu,
        torsional_friction=fingers.torsional_friction,
        max_tangential_to_normal_ratio=book.tangential_max,
        max_torsion_to_normal_ratio=book.torsion_max,
        friction_mu_lower_bound=friction_bound(setup, dough, grasp, V_cmd, duration),
        mu_required=requirement.mu if math.isfinite(requirement.mu) else None,
        mu_required_time=(float(arr["t"][requirement.index]) - t0 if len(book.wrenches) else None),
        min_normal_force_allowed=fingers.min_normal_force,
        limit_usage=usage,
        peak_joint_torque=float(np.max(peak)),
        peak_joint_torques=peak,
        max_torque_residual=book.torque_residual,
        max_wrench_distribution_residual=book.wrench_residual,
        K_d=tp.K_d_matrix,
        release_tolerance=tp.release_tolerance,
        control_rate=tp.control_rate,
        substeps=tp.substeps,
        ticks=len(arr["t"]) - 1,
        l_h=setup.l_h,
        finger_positions_dough=grasp.g_oc[:, :3, 3],
        constraint_rows=list(grasp.rows),
    )


@dataclass(frozen=True)
class FlightSegment:
    """The free flight after the release, back to the release height (Satici Table I).

    Attributes:
        trajectory: the simulated flight (:func:`tosscatch.bodies.flight.simulate_flight`).
        dough: the dough in flight (its shape law starts at the release).
        summary: ``duration`` [s], ``apex_height_above_release`` [m], ``revolutions`` [-]
            (rotation about the dough normal during the flight), ``end_position`` [m].
    """

    trajectory: FlightTrajectory
    dough: Dough
    summary: dict[str, Any]


def fly_after_release(
    config: TossKeys, result: TossResult, *, dt: float | None = None
) -> FlightSegment | None:
    """Let the released dough fly until it is back at its release height.

    The duration is Table I's ``t_f = 2 v_z / gamma`` for the release velocity. Returns
    ``None`` when the toss did not release the dough or the dough does not rise.

    Args:
        config: scenario parameters.
        result: the toss.
        dt: flight step [s] (default: the control period).
    """
    release = result.release
    if release is None or release.v[2] <= 0.0:
        return None
    step = dt if dt is not None else 1.0 / config.toss.control_rate
    duration = 2.0 * float(release.v[2]) / config.gravity
    dough = make_dough(config.dough, stretch_start=release.t)
    traj = simulate_flight(dough, release, duration, step, gravity=config.gravity)
    yaw = float(np.sum(0.5 * (traj.omega[1:, 2] + traj.omega[:-1, 2]) * np.diff(traj.t)))
    summary = {
        "status": traj.status,
        "duration": float(traj.t[-1] - traj.t[0]),
        "apex_height_above_release": float(np.max(traj.p[:, 2]) - release.p[2]),
        "revolutions": yaw / (2.0 * math.pi),
        "end_position": traj.p[-1],
        "dough_shape": config.dough.shape,
    }
    return FlightSegment(trajectory=traj, dough=dough, summary=summary)


def _flight_parts(
    result: TossResult, flight: FlightSegment, grasp: Grasp
) -> dict[str, npt.NDArray[np.generic]]:
    """The flight samples after the release, the arm frozen at its release configuration."""
    tr = flight.trajectory
    m = tr.t.size - 1  # the first flight sample is the release, already stored
    g = np.tile(np.eye(4), (m, 1, 1))
    g[:, :3, :3] = tr.R[1:]
    g[:, :3, 3] = tr.p[1:]
    tips = (result.g_st[-1] @ np.einsum("ab,kb->ka", grasp.g_to, grasp.g_oc[:, :, 3]).T).T
    v_b = np.einsum("nji,nj->ni", tr.R[1:], tr.v[1:])
    shape = flight.dough.shape
    assert shape is not None  # Dough.__post_init__ always resolves its shape law
    return {
        "t": tr.t[1:],
        "q": np.tile(result.q_release, (m, 1)),
        "T_tool": np.tile(result.g_st[-1], (m, 1, 1)),
        "T_dough": g,
        "fingers": np.tile(tips[:, :3], (m, 1, 1)),
        "V_body": np.concatenate((v_b, tr.omega[1:]), axis=1),
        "radius": np.asarray(shape.radius(tr.t[1:]), dtype=float),
        "thickness": np.asarray(shape.thickness(tr.t[1:]), dtype=float),
        "phase": np.ones(m, dtype=np.int8),
    }


def toss_trajectories(
    config: TossKeys,
    result: TossResult,
    flight: FlightSegment | None,
    robot: Robot | None = None,
) -> tuple[dict[str, Array], dict[str, Array]]:
    """The run-folder arrays (pizza/toss contract) and the series of Satici Fig. 2a.

    During the flight the arm is drawn frozen at its release configuration.

    Returns:
        ``(trajectories, series)``: ``trajectories`` holds ``t``, ``q``, ``arm_points_world``,
        ``T_world_tool``, ``T_world_dough``, ``dough_radius``, ``dough_thickness``,
        ``finger_points_world``, ``phase`` (0 toss, 1 flight), plus ``V_so_body``, ``tau``,
        ``finger_forces`` (toss samples only, NaN in flight) and ``dough_path_predicted``
        when there is a flight; ``series`` holds ``t`` (from the start of the toss),
        ``v_z``, ``z``, ``yaw_rate``, ``yaw_angle``.
    """
    if robot is None:
        if isinstance(config, TossSetup):  # a setup does not say which arm it is for
            raise ConfigError("robot", "toss_trajectories of a TossSetup needs the robot")
        robot = config.arm()
    hand_dough = make_dough(config.dough)
    grasp = make_toss_grasp(config, hand_dough)
    n_t = result.t.size
    parts: dict[str, list[npt.NDArray[np.generic]]] = {
        "t": [result.t],
        "q": [result.q],
        "T_tool": [result.g_st],
        "T_dough": [result.g_so],
        "fingers": [result.finger_points_world],
        "V_body": [result.V_so],
        "radius": [np.full(n_t, hand_dough.radius)],
        "thickness": [np.full(n_t, hand_dough.thickness)],
        "phase": [np.zeros(n_t, dtype=np.int8)],
    }
    extra: dict[str, Array] = {}
    if flight is not None:
        for key, value in _flight_parts(result, flight, grasp).items():
            parts[key].append(value)
        extra["dough_path_predicted"] = flight.trajectory.p
    t, q, T_tool, T_dough = parts["t"], parts["q"], parts["T_tool"], parts["T_dough"]
    fingers, V_body, radius = parts["fingers"], parts["V_body"], parts["radius"]
    thickness, phase = parts["thickness"], parts["phase"]
    q_all = np.concatenate(q)
    n = q_all.shape[0]
    arm = np.array([robot.joint_origins_world(q_all[i]) for i in range(n)])
    tau = np.full((n, robot.n), np.nan)
    tau[:n_t] = result.tau
    forces = np.full((n, grasp.k, 4), np.nan)
    forces[:n_t] = result.finger_forces
    T_dough_all = np.concatenate(T_dough)
    V_all = np.concatenate(V_body)
    t_all = np.concatenate(t)
    trajectories = {
        "t": t_all,
        "q": q_all,
        "arm_points_world": arm,
        "T_world_tool": np.concatenate(T_tool),
        "T_world_dough": T_dough_all,
        "dough_radius": np.concatenate(radius),
        "dough_thickness": np.concatenate(thickness),
        "finger_points_world": np.concatenate(fingers),
        "phase": np.concatenate(phase).astype(np.int8),
        "V_so_body": V_all,
        "tau": tau,
        "finger_forces": forces,
        **extra,
    }
    v_world = np.einsum("nij,nj->ni", T_dough_all[:, :3, :3], V_all[:, :3])
    yaw_rate = V_all[:, 5]
    yaw = np.concatenate(([0.0], np.cumsum(0.5 * (yaw_rate[1:] + yaw_rate[:-1]) * np.diff(t_all))))
    series = {
        "t": t_all - t_all[0],
        "v_z": v_world[:, 2],
        "z": T_dough_all[:, 2, 3],
        "yaw_rate": yaw_rate,
        "yaw_angle": yaw,
    }
    return trajectories, series
