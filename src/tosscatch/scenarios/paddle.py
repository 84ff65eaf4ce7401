"""The paddle scenario: Schill and Buss, Secs. IV-V, end to end.

:func:`run_paddle` reproduces, with the parameters of :class:`PaddleConfig`:

1. S1a/S1b (non-redundant overarm inverse kinematics), S2a/S2b (weighted pseudo-inverse with
   the optimised ``c*`` of Schill eq. (10)) and S3a/S3b (gradient projection, optimised), for
   the exploitable end-effector lengths 1.5 cm (a) and 5.0 cm (b) (Schill Fig. 4);
2. the paper's own ``c*`` re-simulated on our model, for comparison;
3. the ``gamma_rel`` sweep of Schill Fig. 5 and the feasible ``gamma_rel`` intervals;
4. the initial-speed sweep and the initial-position line sweep (Schill Sec. IV-C);
5. the simulated tracking experiment of Schill Sec. V (Fig. 8);
6. a consistency check of the paper's own numbers (:func:`paper_consistency`): on the
   Table I task the paper's ``c*`` does not give its published joint-velocity minima, and
   S2a/S3a have no feasible ``c`` at all (every violated constraint, by how much and when,
   is in ``summary.json``); a scan of the initial heading shows which task they fit.

The robot (link lengths, masses, inertias) is ``tosscatch.robots.planar_2r()`` with the
values of Schill Table I (``tosscatch.robots.TABLE_I``); every other number is a field of
:class:`PaddleConfig`, with the ones the paper does not give marked as assumptions.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from tosscatch._validate import Array
from tosscatch.config import changed_key
from tosscatch.errors import ConfigError
from tosscatch.redundancy.ballistic_path import BallisticPath, plan_ballistic_path
from tosscatch.redundancy.augmented_kinematics import AugmentedPlanarArm
from tosscatch.redundancy.constraints import ArmDynamics, ConstraintLimits, ReflectedInertia
from tosscatch.redundancy.flexibility import FeasibleInterval, feasible_interval
from tosscatch.redundancy.optimisation import OptimisationResult, optimise_redundancy
from tosscatch.redundancy.resolution import (
    BatchSimulation,
    JointTrajectory,
    PaddleTask,
    RedundancyParameters,
    decoupled_workspace_error,
    resolve,
    simulate_batch,
)
from tosscatch.robots import TABLE_I, planar_2r
from tosscatch.scenarios.paddle_experiment import ExperimentResult, simulate_tracking

__all__ = [
    "PAPER",
    "ExperimentConfig",
    "FlexibilityConfig",
    "OptimisationConfig",
    "PaddleConfig",
    "PaddleRun",
    "TaskConfig",
    "fast_config",
    "paper_consistency",
    "run_paddle",
]

log = logging.getLogger(__name__)

CASES = ("S1a", "S1b", "S2a", "S2b", "S3a", "S3b")

#: Numbers reported by Schill and Buss (Secs. IV-B, IV-C, V), for the comparison table.
PAPER: dict[str, Any] = {
    "c": {
        "S2a": [0.015, 31.0, 21.6, 177.7],
        "S2b": [0.041, 81.2, 65.7, 163.5],
        "S3a": [0.015, 31.0, 21.6, 177.7, 0.0],
        "S3b": [0.041, 93.0, 73.9, 160.4, 0.085],
    },
    "min_joint_velocity": {
        "S2a": {"qdot2": -5.67},
        "S2b": {"qdot1": -5.26, "qdot2": -5.14},
        "S3b": {"qdot1": -5.22},
    },
    "gamma_rel_feasible_g": {"S2a": [-0.1, 4.9], "S2b": [-1.1, 5.0]},
    "v0_feasible": "every v0 < 4.2 m/s feasible",
    "x0_line_feasible_d": {"S2a": "much smaller than 1 cm", "S2b": [0.12, 0.21]},
    "experiment_worst_workspace_error_m": 2e-3,
    "planner_workspace_error_m": 1e-6,
}


@dataclass(frozen=True)
class TaskConfig:
    """The nominal task and the limits (Schill Sec. IV-B and Table I).

    Attributes:
        x0: nominal start point ``x0*`` [m] (Table I: [0.13, 0.56]).
        v0: initial part and end-effector speed [m/s] (Table I: 4.2).
        heading_deg: initial heading ``alpha0`` [deg] (Table I: -39). The paper's published
            S2/S3 velocity minima fit a shallower heading on our model (about -36 deg, see
            :func:`paper_consistency`); the default keeps Table I.
        g: gravitational acceleration of the part [m/s^2] (Table I: 9.81).
        t_f: tracking duration [s] (Schill: 60 ms).
        dt: RK4 step and constraint sampling period [s] (Schill: 1 ms); in [1e-5, t_f / 4],
            and at most :data:`MAX_TASK_SAMPLES` samples per trajectory (``t_f / dt``).
        q3_max: exploitable end-effector lengths of cases a and b [m] (Table I: 1.5, 5.0 cm).
        qdot_limits: lower and upper joint velocity limit of both actuated joints [rad/s]
            (Table I: +-6).
        tau_limits: lower and upper torque limit of both actuated joints [N m] (Table I: +-50).
        virtual_joint_angle_deg: ASSUMPTION, angle between link 2 and the virtual joint
            [deg]. 0: the paddle continues link 2 (the paper "adds the length of the virtual
            joint to l2" for S1, which fits this direction; it does not state it).
        elbow: ASSUMPTION, inverse-kinematics branch: -1 "overarm" = ``q2 < 0`` (elbow on the
            counter-clockwise side of the base-to-contact line, i.e. above it here). The
            paper's negative extreme ``qdot2`` (a folding elbow) fits this branch.
        rotor_inertia: motor/gear inertia reflected to each actuated joint [kg m^2], added to
            ``M`` in Schill eq. (2) and in the experiment's plant. Default 0: Table I lists
            link data only (a sensitivity knob, see the notes of ``summary.json``).
    """

    x0: tuple[float, float] = (0.13, 0.56)
    v0: float = 4.2
    heading_deg: float = -39.0
    g: float = 9.81
    t_f: float = 0.06
    dt: float = 1e-3
    q3_max: tuple[float, float] = (0.015, 0.05)
    qdot_limits: tuple[float, float] = (-6.0, 6.0)
    tau_limits: tuple[float, float] = (-50.0, 50.0)
    virtual_joint_angle_deg: float = 0.0
    elbow: int = -1
    rotor_inertia: tuple[float, float] = (0.0, 0.0)


@dataclass(frozen=True)
class OptimisationConfig:
    """Settings of Schill eq. (10) (see :mod:`tosscatch.redundancy.optimisation`).

    Attributes:
        starts: SLSQP runs from the best points of a coarse start grid.
        max_iter: SLSQP iterations per run, in [1, 10000].
        tol: SLSQP ``ftol``.
        barrier_margin: ASSUMPTION (numerics), normalised distance to a limit below which the
            barrier is replaced by its quadratic extension during the search.
    """

    starts: int = 2
    max_iter: int = 100
    tol: float = 1e-8
    barrier_margin: float = 1e-3


@dataclass(frozen=True)
class FlexibilityConfig:
    """Sweeps of Schill Sec. IV-C (``gamma_rel`` in units of ``g``).

    Attributes:
        fig5_gamma_g: the ``gamma_rel`` values of Schill Fig. 5 [g] (-g to 6g in steps of g);
            1 to 100 values, each a simulated trajectory.
        gamma_search_g: ``(min, max, step)`` of the grid that brackets the feasible
            ``gamma_rel`` interval before bisection [g].
        gamma_tol_g: bisection tolerance [g].
        v0_search: ``(min, max, step)`` of the initial-speed grid [m/s].
        v0_tol: bisection tolerance [m/s].
        d_search: ``(min, max, step)`` of ``d``, the horizontal start coordinate on the line
            ``x2 = x2*(0) + (d - x1*(0))`` [m] (Schill Sec. IV-C, Fig. 3).
        d_tol: bisection tolerance [m].
    """

    fig5_gamma_g: tuple[float, ...] = (-1.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
    gamma_search_g: tuple[float, float, float] = (-5.0, 15.0, 0.5)
    gamma_tol_g: float = 0.01
    v0_search: tuple[float, float, float] = (0.5, 8.0, 0.25)
    v0_tol: float = 0.005
    d_search: tuple[float, float, float] = (0.0, 0.3, 0.005)
    d_tol: float = 1e-4


@dataclass(frozen=True)
class ExperimentConfig:
    """The simulated experiment of Schill Sec. V.

    Attributes:
        case: which optimised solution is tracked (Schill: S2a).
        trials: number of seeded trials (Schill: 10), in [1, 1000].
        seed: base seed; trial ``i`` uses ``numpy.random.default_rng([seed, i])``.
        kp, kd: PD gains [N m/rad], [N m s/rad] (Schill: 12000, 100).
        control_period: controller period [s] (Schill: 1 kHz); also the reference sampling.
        encoder_resolution: load-side quantum [rad] (Schill: 1.5e-5 rad).
        torque_noise_std: ASSUMPTION, standard deviation of additive motor-torque noise
            [N m] (the paper gives none).
        substeps: ASSUMPTION (numerics), RK4 substeps of the plant per control period, in
            [1, 1000]; ``trials * ceil(t_f / control_period) * substeps`` at most
            :data:`MAX_EXPERIMENT_STEPS` (default 6,000).
        ramp_start: start of the ``gamma_rel`` ramp [s] (Schill: 30 ms).
        ramp_end_g: ``gamma_rel(t_f)`` [g] (Schill: 4 g).
    """

    case: str = "S2a"
    trials: int = 10
    seed: int = 2018
    kp: float = 12000.0
    kd: float = 100.0
    control_period: float = 1e-3
    encoder_resolution: float = 1.5e-5
    torque_noise_std: float = 0.5
    substeps: int = 10
    ramp_start: float = 0.03
    ramp_end_g: float = 4.0


#: Most samples of one task trajectory, ``ceil(task.t_f / task.dt)`` (default 60).
MAX_TASK_SAMPLES = 10_000
#: Most plant steps of the experiment, ``trials * ceil(t_f / control_period) * substeps``.
MAX_EXPERIMENT_STEPS = 1_000_000


def _ranged(x: float, lo: float, hi: float, name: str, *, open_lo: bool = False) -> None:
    ok = (lo < x if open_lo else lo <= x) and x <= hi and math.isfinite(x)
    if not ok:
        left = "(" if open_lo else "["
        raise ConfigError(name, f"must be in {left}{lo}, {hi}], got {x}")


def _search(vals: tuple[float, ...], name: str, positive_min: bool = False) -> None:
    lo, hi, step = vals
    if not all(math.isfinite(x) for x in vals) or not lo < hi:
        raise ConfigError(name, f"must be (min, max, step) with min < max, got {vals}")
    if not 0.0 < step <= hi - lo:
        raise ConfigError(name, f"step must be in (0, max - min = {hi - lo}], got {step}")
    if (hi - lo) / step > 2000:
        raise ConfigError(name, f"at most 2000 grid points, got {(hi - lo) / step:.0f}")
    if positive_min and lo <= 0:
        raise ConfigError(name, f"min must be > 0, got {lo}")


@dataclass(frozen=True)
class PaddleConfig:
    """Every parameter of the paddle scenario (defaults: Schill and Buss, Table I and text).

    The robot itself is ``tosscatch.robots.planar_2r()`` (Table I). Further fixed
    interpretations (documented in the modules that implement them): the planner sign
    convention ``xi_1 = -v`` of Schill eq. (14); Zghal's barrier for the garbled eq. (9);
    S3's objective ``w = -1/2 ((q3 - q3_max/2)/q3_max)^2``; ``q_m(t0)`` from the chosen
    inverse-kinematics branch at ``q3(0)``; joint accelerations by second-order finite
    differences of the sampled joint velocities; the constraints checked at the 1 ms samples.
    """

    task: TaskConfig = field(default_factory=TaskConfig)
    optimisation: OptimisationConfig = field(default_factory=OptimisationConfig)
    flexibility: FlexibilityConfig = field(default_factory=FlexibilityConfig)
    experiment: ExperimentConfig = field(default_factory=ExperimentConfig)

    def validate(self) -> None:
        """Check every field; raise :class:`ConfigError` naming it and the valid range."""
        t = self.task
        if len(t.x0) != 2 or not all(math.isfinite(x) for x in t.x0):
            raise ConfigError("task.x0", f"must be two finite numbers [m], got {t.x0}")
        _ranged(t.v0, 0.0, 50.0, "task.v0", open_lo=True)
        _ranged(t.heading_deg, -89.9, 89.9, "task.heading_deg")
        _ranged(t.g, 0.0, 100.0, "task.g", open_lo=True)
        _ranged(t.t_f, 0.0, 1.0, "task.t_f", open_lo=True)
        _ranged(t.dt, 1e-5, t.t_f / 4, "task.dt")
        if math.ceil(t.t_f / t.dt - 1e-9) > MAX_TASK_SAMPLES:
            raise ConfigError(
                "task.dt",
                f"task.t_f / task.dt = {t.t_f / t.dt:.0f} samples per trajectory, more than the "
                f"limit {MAX_TASK_SAMPLES}",
            )
        for i, q3 in enumerate(t.q3_max):
            if not (math.isfinite(q3) and q3 > 0.0):
                raise ConfigError(f"task.q3_max[{i}]", f"must be > 0 [m], got {q3}")
            _ranged(q3, 0.0, TABLE_I["l2"], f"task.q3_max[{i}]", open_lo=True)
        for name, (lo, hi) in (
            ("task.qdot_limits", t.qdot_limits),
            ("task.tau_limits", t.tau_limits),
        ):
            if not (math.isfinite(lo) and math.isfinite(hi)):
                raise ConfigError(name, f"must be finite, got {(lo, hi)}")
            if not lo < hi:
                raise ConfigError(name, f"lower limit must be below upper limit, got {(lo, hi)}")
        _ranged(t.virtual_joint_angle_deg, -180.0, 180.0, "task.virtual_joint_angle_deg")
        for i, J in enumerate(t.rotor_inertia):
            if not (math.isfinite(J) and 0.0 <= J <= 100.0):
                raise ConfigError(
                    f"task.rotor_inertia[{i}]", f"must be in [0, 100] kg m^2, got {J}"
                )
        if t.elbow not in (-1, 1):
            raise ConfigError("task.elbow", f"must be -1 (overarm) or 1, got {t.elbow}")
        arm = _arm(t)
        r0 = math.hypot(*t.x0)
        for i, q3 in enumerate(t.q3_max):
            lo, hi = arm.reach(q3)
            if not lo <= r0 <= hi:
                raise ConfigError(
                    "task.x0",
                    f"start point {t.x0} ({r0:.4f} m from the base) is out of reach for S1 with "
                    f"q3_max[{i}] = {q3} m: the reachable distance is [{lo:.4f}, {hi:.4f}] m",
                )
        o = self.optimisation
        if o.starts < 1 or o.starts > 36:
            raise ConfigError("optimisation.starts", f"must be in [1, 36], got {o.starts}")
        if not 1 <= o.max_iter <= 10_000:
            raise ConfigError("optimisation.max_iter", f"must be in [1, 10000], got {o.max_iter}")
        _ranged(o.tol, 0.0, 1e-2, "optimisation.tol", open_lo=True)
        _ranged(o.barrier_margin, 0.0, 0.1, "optimisation.barrier_margin", open_lo=True)
        f = self.flexibility
        if not f.fig5_gamma_g or not all(math.isfinite(x) for x in f.fig5_gamma_g):
            raise ConfigError("flexibility.fig5_gamma_g", "must be a non-empty list of numbers")
        if len(f.fig5_gamma_g) > 100:
            raise ConfigError(
                "flexibility.fig5_gamma_g", f"at most 100 values, got {len(f.fig5_gamma_g)}"
            )
        _search(f.gamma_search_g, "flexibility.gamma_search_g")
        _search(f.v0_search, "flexibility.v0_search", positive_min=True)
        _search(f.d_search, "flexibility.d_search")
        for name, tol in (
            ("flexibility.gamma_tol_g", f.gamma_tol_g),
            ("flexibility.v0_tol", f.v0_tol),
            ("flexibility.d_tol", f.d_tol),
        ):
            _ranged(tol, 0.0, 1.0, name, open_lo=True)
        e = self.experiment
        if e.case not in ("S2a", "S2b", "S3a", "S3b"):
            raise ConfigError("experiment.case", f"must be S2a, S2b, S3a or S3b, got {e.case!r}")
        if e.trials < 1 or e.trials > 1000:
            raise ConfigError("experiment.trials", f"must be in [1, 1000], got {e.trials}")
        _ranged(e.kp, 0.0, 1e7, "experiment.kp", open_lo=True)
        _ranged(e.kd, 0.0, 1e5, "experiment.kd")
        _ranged(e.control_period, 1e-5, t.t_f / 4, "experiment.control_period")
        _ranged(e.encoder_resolution, 0.0, 0.1, "experiment.encoder_resolution")
        _ranged(e.torque_noise_std, 0.0, 100.0, "experiment.torque_noise_std")
        if e.substeps < 1 or e.substeps > 1000:
            raise ConfigError("experiment.substeps", f"must be in [1, 1000], got {e.substeps}")
        plant_steps = e.trials * math.ceil(t.t_f / e.control_period - 1e-9) * e.substeps
        if plant_steps > MAX_EXPERIMENT_STEPS:
            keys = ("experiment.trials", "experiment.control_period", "experiment.substeps")
            raise ConfigError(
                changed_key(self, keys),
                f"experiment.trials x task.t_f / experiment.control_period x "
                f"experiment.substeps = {plant_steps} plant steps, more than the limit "
                f"{MAX_EXPERIMENT_STEPS}; lower one of them",
            )
        _ranged(e.ramp_start, 0.0, t.t_f, "experiment.ramp_start")
        _ranged(e.ramp_end_g, -20.0, 20.0, "experiment.ramp_end_g")

    def as_dict(self) -> dict[str, Any]:
        """All parameters as plain data (for ``summary.json``)."""
        return asdict(self)


def fast_config() -> PaddleConfig:
    """A reduced configuration for tests: the same optimisations, coarser sweeps, 2 trials."""
    return PaddleConfig(
        optimisation=OptimisationConfig(starts=1),
        flexibility=FlexibilityConfig(
            fig5_gamma_g=(-1.0, 0.0, 2.0, 6.0),
            gamma_search_g=(-4.0, 10.0, 1.0),
            gamma_tol_g=0.05,
            v0_search=(1.0, 8.0, 1.0),
            v0_tol=0.05,
            d_search=(0.0, 0.3, 0.02),
            d_tol=1e-3,
        ),
        experiment=ExperimentConfig(trials=2),
    )


def _arm(t: TaskConfig) -> AugmentedPlanarArm:
    return AugmentedPlanarArm(
        TABLE_I["l1"], TABLE_I["l2"], math.radians(t.virtual_joint_angle_deg), t.elbow
    )


def make_dynamics(config: PaddleConfig) -> ArmDynamics:
    """Table I rigid-body model, plus ``task.rotor_inertia`` when it is not zero."""
    robot = planar_2r()
    if any(config.task.rotor_inertia):
        return ReflectedInertia(robot, config.task.rotor_inertia)
    return robot


def make_tasks(config: PaddleConfig, robot: ArmDynamics | None = None) -> dict[str, PaddleTask]:
    """The nominal tasks of cases ``"a"`` and ``"b"`` (one per ``task.q3_max``)."""
    t = config.task
    robot = make_dynamics(config) if robot is None else robot
    path = BallisticPath(t.x0, t.v0, math.radians(t.heading_deg), t.g)
    tasks = {}
    for label, q3 in zip("ab", t.q3_max, strict=True):
        limits = ConstraintLimits(
            (-math.inf, -math.inf, 0.0),
            (math.inf, math.inf, q3),
            (t.qdot_limits[0],) * 2,
            (t.qdot_limits[1],) * 2,
            (t.tau_limits[0],) * 2,
            (t.tau_limits[1],) * 2,
        )
        tasks[label] = PaddleTask(_arm(t), robot, limits, path, t.t_f, t.dt, 0.0)
    return tasks


@dataclass(frozen=True)
class PaddleRun:
    """Everything :func:`run_paddle` computed.

    Attributes:
        config: the parameters.
        trajectories: the resolved trajectories per case (``"S1a"`` ... ``"S3b"``).
        optimisations: the optimisation results per S2/S3 case.
        paper_c: the paper's ``c*`` re-simulated on our model, per S2/S3 case.
        fig5: ``gamma_rel`` [g] -> S2a trajectory with that constant input (Schill Fig. 5).
        gamma_intervals, v0_intervals, d_intervals: feasible intervals per S2 case.
        study_limiting: study (``"gamma"``, ``"v0"``, ``"d"``) -> case -> the constraints
            violated just beyond the lower and upper end of its interval.
        consistency: the heading scan of :func:`paper_consistency`.
        experiment: the simulated experiment.
        experiment_reference: the joint reference tracked in the experiment.
        planner_error: RK4 accuracy numbers of the task planner [m].
        summary: the ``summary.json`` content.
    """

    config: PaddleConfig
    trajectories: dict[str, JointTrajectory]
    optimisations: dict[str, OptimisationResult]
    paper_c: dict[str, JointTrajectory]
    fig5: dict[float, JointTrajectory]
    gamma_intervals: dict[str, FeasibleInterval]
    v0_intervals: dict[str, FeasibleInterval]
    d_intervals: dict[str, FeasibleInterval]
    study_limiting: dict[str, dict[str, dict[str, list[str] | None]]]
    consistency: dict[str, Any]
    experiment: ExperimentResult
    experiment_reference: JointTrajectory
    planner_error: dict[str, float]
    summary: dict[str, Any]


ProgressFn = Callable[[float, str], None]


def _paper_params(case: str) -> RedundancyParameters:
    c = PAPER["c"][case]
    return RedundancyParameters(c[0], (c[1], c[2], c[3]), c[4] if len(c) > 4 else 0.0)


def _study_sim(
    task: PaddleTask, case: str, params: RedundancyParameters, kind: str, g: float
) -> Callable[[Array], BatchSimulation]:
    """Batch simulation of one flexibility study (Schill Sec. IV-C) at the given values.

    ``kind``: ``"gamma"`` (``gamma_rel`` [g]), ``"v0"`` (initial speed [m/s]) or ``"d"`` (start
    point on the line ``x2 = x2*(0) + (d - x1*(0))`` [m], Schill Fig. 3).
    """
    method = case[:2]
    t0 = task.path

    def fn(values: Array) -> BatchSimulation:
        values = np.atleast_1d(values)
        B = len(values)
        paths = None
        gammas = None
        if kind == "gamma":
            gammas = [float(x) * g for x in values]
        elif kind == "v0":
            paths = [BallisticPath(t0.x0, float(x), t0.heading, t0.g) for x in values]
        else:  # d: x0 on the line x2 = x2*(0) + (d - x1*(0))
            paths = [
                BallisticPath((float(d), t0.x0[1] + float(d) - t0.x0[0]), t0.v0, t0.heading, t0.g)
                for d in values
            ]
        return simulate_batch(
            task,
            method,
            np.full(B, params.q3_0),
            np.tile(params.weights, (B, 1)),
            np.full(B, params.k if method == "S3" else 0.0),
            paths=paths,
            gammas=gammas,
        )

    return fn


def _feasible_fn(
    task: PaddleTask, case: str, params: RedundancyParameters, kind: str, g: float
) -> Callable[[Array], Array]:
    sim_fn = _study_sim(task, case, params, kind, g)
    return lambda values: sim_fn(values).feasible(task.limits)


def _limiting(
    task: PaddleTask,
    case: str,
    params: RedundancyParameters,
    kind: str,
    g: float,
    fi: FeasibleInterval,
) -> dict[str, list[str] | None]:
    """The constraints violated just outside each end of a feasible interval.

    Schill Sec. IV-C names them (``gamma_rel``: ``T1 bar`` above, ``Q3 bar`` below), so this
    is what the comparison needs besides the numbers.
    """
    out: dict[str, list[str] | None] = {"lower": None, "upper": None}
    sim_fn = _study_sim(task, case, params, kind, g)
    for side, b in (("lower", fi.lower), ("upper", fi.upper)):
        if b is not None and b.outside is not None:
            out[side] = list(sim_fn(np.array([b.outside])).violated(task.limits)[0])
    return out


#: Half-width and step of the heading scan of :func:`paper_consistency` [deg].
_HEADING_SCAN_DEG = (8.0, 0.05)


def _reported_minima() -> list[tuple[str, int, float]]:
    """``(case, joint index, value)`` of the lowest joint velocities the paper reports."""
    return [
        (case, int(name[-1]) - 1, float(value))
        for case, joints in PAPER["min_joint_velocity"].items()
        for name, value in joints.items()
    ]


def paper_consistency(config: PaddleConfig, robot: ArmDynamics | None = None) -> dict[str, Any]:
    """Which initial heading lets the paper's own ``c*`` reproduce its velocity minima.

    Schill Sec. IV-B reports, for its ``c*``, the lowest joint velocities of S2a (``qdot2``),
    S2b (``qdot1``, ``qdot2``) and S3b (``qdot1``). These depend on kinematics only (no
    masses, no torque model) and on the task geometry. This diagnostic re-simulates the
    paper's ``c*`` on a fine scan of the initial heading ``alpha0`` around
    ``task.heading_deg`` (``x0``, ``v0`` and everything else fixed), and reports the heading
    whose minima are closest (RMS) to the published ones, with the feasibility of every
    paper ``c*`` there. It changes no default: it locates the discrepancy between Table I and
    the published results.

    Returns:
        Plain data: the reported values, ours at the configured heading and at the best
        heading of the scan (with RMS errors [rad/s]), and the paper's ``c*`` re-simulated
        at the best heading.
    """
    t = config.task
    tasks = make_tasks(config, robot)
    half, step = _HEADING_SCAN_DEG
    lo, hi = max(t.heading_deg - half, -89.0), min(t.heading_deg + half, 89.0)
    n = round((hi - lo) / step)
    headings = np.union1d(np.linspace(lo, lo + n * step, n + 1), [t.heading_deg])
    paths = [BallisticPath(t.x0, t.v0, math.radians(float(h)), t.g) for h in headings]
    reported = _reported_minima()
    B = len(headings)
    values = np.full((B, len(reported)), np.nan)
    for case in sorted({r[0] for r in reported}):
        p, method = _paper_params(case), case[:2]
        sim = simulate_batch(
            tasks[case[2]],
            method,
            np.full(B, p.q3_0),
            np.tile(p.weights, (B, 1)),
            np.full(B, p.k if method == "S3" else 0.0),
            paths=paths,
        )
        for j, (c, joint, _) in enumerate(reported):
            if c == case:
                values[:, j] = np.where(sim.finite, sim.qdot[:, :, joint].min(axis=1), np.nan)
    target = np.array([r[2] for r in reported])
    with np.errstate(invalid="ignore"):
        rms = np.sqrt(np.mean((values - target) ** 2, axis=1))
    rms = np.where(np.isfinite(rms), rms, np.inf)
    i_cfg = int(np.argmin(np.abs(headings - t.heading_deg)))
    i_best = int(np.argmin(rms))
    best_tasks = make_tasks(
        replace(config, task=replace(t, heading_deg=float(headings[i_best]))), robot
    )
    paper_c = {}
    for case in PAPER["c"]:
        tr = resolve(best_tasks[case[2]], case[:2], _paper_params(case))
        paper_c[case] = {
            "feasible": tr.feasible,
            "violated": list(tr.violated),
            "q3_range": list(tr.q3_range),
            "min_joint_velocity": tr.min_joint_velocity,
        }
    labels = [f"{c}.qdot{j + 1}" for c, j, _ in reported]

    def at(i: int) -> dict[str, Any]:
        return {
            "heading_deg": float(headings[i]),
            "min_joint_velocity": dict(zip(labels, values[i].tolist(), strict=True)),
            "rms_error": float(rms[i]),
        }

    return {
        "meaning": "diagnostic only (no default changed): the paper's c* re-simulated on a "
        "scan of the initial heading alpha0; the published lowest joint velocities [rad/s] "
        "are compared with ours",
        "reported_min_joint_velocity": dict(zip(labels, target.tolist(), strict=True)),
        "configured_heading": at(i_cfg),
        "best_heading": at(i_best),
        "paper_c_at_best_heading": paper_c,
        "scan_deg": [float(headings[0]), float(headings[-1]), step],
    }


def _grid(search: tuple[float, float, float]) -> Array:
    lo, hi, step = search
    n = round((hi - lo) / step)
    return np.linspace(lo, lo + n * step, n + 1)


def _interval_summary(fi: FeasibleInterval) -> dict[str, Any]:
    def b(x: Any) -> Any:
        return (
            None if x is None else {"inside": x.inside, "outside": x.outside, "steps": x.iterations}
        )

    return {
        "interval": None if fi.interval is None else list(fi.interval),
        "contains_nominal": fi.contains_nominal,
        "lower_bracket": b(fi.lower),
        "upper_bracket": b(fi.upper),
        "grid": fi.grid,
        "grid_feasible": fi.grid_feasible,
    }


def _case_summary(traj: JointTrajectory, limits: ConstraintLimits) -> dict[str, Any]:
    return {
        "feasible": traj.feasible,
        "status": traj.status,
        "violated": list(traj.violated),
        "min_joint_velocity": traj.min_joint_velocity,
        "max_joint_velocity": traj.qdot[:, :2].max(axis=0),
        "max_abs_torque": traj.max_abs_torque,
        "q3_range": list(traj.q3_range),
        "q0": traj.q[0],
        "barrier_integral": traj.barrier_integral,
        "workspace_error_max_m": traj.workspace_error_max,
        "violations": limits.violation_report(traj.h, traj.t),
    }


def run_paddle(config: PaddleConfig, progress: ProgressFn | None = None) -> PaddleRun:
    """Run every study of the paddle scenario (see the module docstring).

    Args:
        config: validated parameters (``config.validate()`` is called again here).
        progress: optional callback ``(fraction in [0, 1], note)``.

    Raises:
        ConfigError: invalid parameters (before any work).
    """
    config.validate()

    def report(frac: float, note: str) -> None:
        log.info("%3.0f %% %s", 100 * frac, note)
        if progress is not None:
            progress(frac, note)

    t = config.task
    g = t.g
    robot = make_dynamics(config)
    tasks = make_tasks(config, robot)

    # Planner accuracy (Schill Sec. IV-C: ~1e-6 m with RK4 at 1 ms).
    path = tasks["a"].path
    plan = plan_ballistic_path(path, t.t_f, t.dt, 0.0)
    fine = plan_ballistic_path(path, t.t_f, t.dt / 64, 0.0)
    planner_error = {
        "rk4_vs_free_flight_m": float(
            np.max(np.linalg.norm(plan.x - path.part_position(plan.t), axis=-1))
        ),
        "rk4_vs_fine_rk4_m": float(np.max(np.linalg.norm(plan.x - fine.x[::64], axis=-1))),
        "path_height_error_m": plan.path_error_max,
    }
    report(0.02, "S1")
    trajectories: dict[str, JointTrajectory] = {}
    for label in "ab":
        trajectories[f"S1{label}"] = resolve(tasks[label], "S1")

    optimisations: dict[str, OptimisationResult] = {}
    o = config.optimisation
    for i, case in enumerate(("S2a", "S2b", "S3a", "S3b")):
        report(0.05 + 0.1 * i, f"optimising {case}")
        res = optimise_redundancy(
            tasks[case[2]],
            case[:2],
            starts=o.starts,
            max_iter=o.max_iter,
            tol=o.tol,
            barrier_margin=o.barrier_margin,
        )
        optimisations[case] = res
        trajectories[case] = res.trajectory
    paper_c = {case: resolve(tasks[case[2]], case[:2], _paper_params(case)) for case in PAPER["c"]}
    for case in ("S2a", "S2b"):
        planner_error[f"{case}_coupled_rk4_workspace_error_m"] = trajectories[
            case
        ].workspace_error_max
        planner_error[f"{case}_decoupled_rk4_workspace_error_m"] = decoupled_workspace_error(
            tasks[case[2]], optimisations[case].params
        )

    # Flexibility studies (Schill Sec. IV-C) with the optimised S2 solutions.
    f = config.flexibility
    report(0.5, "gamma_rel sweep (Fig. 5)")
    fig5 = {
        float(gg): resolve(tasks["a"], "S2", optimisations["S2a"].params, gamma_rel=float(gg) * g)
        for gg in f.fig5_gamma_g
    }
    gamma_intervals: dict[str, FeasibleInterval] = {}
    v0_intervals: dict[str, FeasibleInterval] = {}
    d_intervals: dict[str, FeasibleInterval] = {}
    study_limiting: dict[str, dict[str, dict[str, list[str] | None]]] = {
        "gamma": {},
        "v0": {},
        "d": {},
    }
    for i, case in enumerate(("S2a", "S2b")):
        task, params = tasks[case[2]], optimisations[case].params
        report(0.55 + 0.1 * i, f"flexibility {case}")
        gamma_intervals[case] = feasible_interval(
            _feasible_fn(task, case, params, "gamma", g),
            _grid(f.gamma_search_g),
            0.0,
            f.gamma_tol_g,
        )
        v0_intervals[case] = feasible_interval(
            _feasible_fn(task, case, params, "v0", g), _grid(f.v0_search), t.v0, f.v0_tol
        )
        d_intervals[case] = feasible_interval(
            _feasible_fn(task, case, params, "d", g), _grid(f.d_search), t.x0[0], f.d_tol
        )
        for kind, fi in (
            ("gamma", gamma_intervals[case]),
            ("v0", v0_intervals[case]),
            ("d", d_intervals[case]),
        ):
            study_limiting[kind][case] = _limiting(task, case, params, kind, g, fi)
    report(0.75, "consistency check (heading scan)")
    consistency = paper_consistency(config, robot)

    # The experiment of Schill Sec. V.
    report(0.8, "experiment")
    e = config.experiment
    exp_case = e.case
    exp_task = tasks[exp_case[2]]
    exp_params = optimisations[exp_case].params
    ramp_start, ramp_len = e.ramp_start, t.t_f - e.ramp_start
    ramp_end = e.ramp_end_g * g

    def ramp(time: float) -> float:
        if time < ramp_start or ramp_len <= 0:
            return 0.0
        return ramp_end * (time - ramp_start) / ramp_len

    ref_task = PaddleTask(
        exp_task.arm, robot, exp_task.limits, exp_task.path, t.t_f, e.control_period, ramp
    )
    reference = resolve(ref_task, exp_case[:2], exp_params)
    planner_error["experiment_coupled_rk4_workspace_error_m"] = reference.workspace_error_max
    planner_error["experiment_decoupled_rk4_workspace_error_m"] = decoupled_workspace_error(
        ref_task, exp_params, exp_case[:2]
    )
    experiment = simulate_tracking(
        robot,
        exp_task.arm,
        reference.t,
        reference.q,
        reference.qdot,
        kp=e.kp,
        kd=e.kd,
        encoder_resolution=e.encoder_resolution,
        torque_noise_std=e.torque_noise_std,
        torque_limit=max(abs(t.tau_limits[0]), abs(t.tau_limits[1])),
        substeps=e.substeps,
        trials=e.trials,
        seed=e.seed,
    )
    report(0.95, "summary")
    run = PaddleRun(
        config=config,
        trajectories=trajectories,
        optimisations=optimisations,
        paper_c=paper_c,
        fig5=fig5,
        gamma_intervals=gamma_intervals,
        v0_intervals=v0_intervals,
        d_intervals=d_intervals,
        study_limiting=study_limiting,
        consistency=consistency,
        experiment=experiment,
        experiment_reference=reference,
        planner_error=planner_error,
        summary={},
    )
    summary = _summary(run)
    report(1.0, "done")
    return replace(run, summary=summary)


def _summary(run: PaddleRun) -> dict[str, Any]:
    cases: dict[str, Any] = {}
    tasks = make_tasks(run.config)
    for case in CASES:
        traj = run.trajectories[case]
        limits = tasks[case[2]].limits
        entry = _case_summary(traj, limits)
        if case in run.optimisations:
            res = run.optimisations[case]
            entry.update(
                c=res.c,
                weights_normalized=np.asarray(res.params.weights),
                k=res.params.k,
                q3_0=res.params.q3_0,
                min_margin=res.min_margin,
                optimiser={
                    "status": res.status,
                    "message": res.solver_message,
                    "iterations": res.iterations,
                    "evaluations": res.evaluations,
                    "starts": res.starts,
                },
            )
            pc = np.asarray(PAPER["c"][case], dtype=float)
            paper_traj = run.paper_c[case]
            entry["paper"] = {
                "c": pc,
                "weights_normalized": pc[1:4] / pc[1],
                "c_in_our_model": _case_summary(paper_traj, limits),
            }
        cases[case] = entry
    gamma = {c: fi.interval for c, fi in run.gamma_intervals.items()}
    v0_max = {
        c: (fi.upper.inside if fi.upper is not None and fi.contains_nominal else None)
        for c, fi in run.v0_intervals.items()
    }
    v0_all_below = {
        c: bool(np.all(fi.grid_feasible[fi.grid <= run.config.task.v0]))
        for c, fi in run.v0_intervals.items()
    }
    d_int = {c: fi.interval for c, fi in run.d_intervals.items()}
    ex = run.experiment
    all_feasible = all(cases[c]["feasible"] for c in ("S2a", "S2b", "S3a", "S3b"))
    status = (
        "ok" if all_feasible and ex.finite else ("partial" if ex.finite else "experiment_diverged")
    )
    notes = _differences(run, cases)
    return {
        "status": status,
        "status_meaning": "ok: every optimised case is feasible; partial: some optimised case "
        "has no feasible parameters on our model (see cases.*.violated and notes)",
        "cases": cases,
        "gamma_rel_feasible_g": gamma,
        "gamma_rel_study": {c: _interval_summary(fi) for c, fi in run.gamma_intervals.items()},
        "fig5_gamma_rel_g": {
            str(k): {
                "feasible": tr.feasible,
                "violated": list(tr.violated),
                "max_abs_torque": tr.max_abs_torque,
                "q3_range": list(tr.q3_range),
            }
            for k, tr in run.fig5.items()
        },
        "v0_feasible_max": v0_max,
        "v0_all_below_nominal_feasible": v0_all_below,
        "v0_study": {c: _interval_summary(fi) for c, fi in run.v0_intervals.items()},
        "x0_line_feasible_d": d_int,
        "x0_line_study": {c: _interval_summary(fi) for c, fi in run.d_intervals.items()},
        "study_limiting_constraints": run.study_limiting,
        "paper_consistency": run.consistency,
        "experiment": {
            "case": run.config.experiment.case,
            "trials": int(ex.error.shape[0]),
            "seed": ex.seed,
            "finite": ex.finite,
            "worst_workspace_error_m": ex.worst_workspace_error,
            "max_abs_mean_joint_error_rad": np.max(np.abs(ex.mean_error), axis=0),
            "max_two_sigma_rad": np.max(2 * ex.std_error, axis=0),
            "reference_feasible": run.experiment_reference.feasible,
            "reference_violated": list(run.experiment_reference.violated),
        },
        "planner": run.planner_error,
        "paper": PAPER,
        "notes": notes,
        "parameters": run.config.as_dict(),
        "robot": dict(TABLE_I),
    }


_UNITS = {"q3": ("cm", 100.0), "qdot1": ("rad/s", 1.0), "qdot2": ("rad/s", 1.0)}


def _violation_text(violations: dict[str, Any]) -> str:
    """One clause per violated constraint: worst value, limit, excess and when."""
    parts = []
    for name, r in violations.items():
        if r["side"] == "non-finite":
            parts.append(f"{name} not finite")
            continue
        unit, scale = _UNITS.get(name, ("N m" if name.startswith("tau") else "rad", 1.0))
        parts.append(
            f"{name} reaches {scale * r['worst']:.3g} {unit} against its {r['side']} limit "
            f"{scale * r['limit']:.3g} {unit} (by {scale * r['excess']:.2g} {unit} = "
            f"{100 * r['excess_normalized']:.1f} % of its range; outside for t in "
            f"[{1e3 * r['t_first']:.0f}, {1e3 * r['t_last']:.0f}] ms)"
        )
    return "; ".join(parts) if parts else "none"


def _differences(run: PaddleRun, cases: dict[str, Any]) -> list[str]:
    t = run.config.task
    notes = [
        "W is only defined up to scale (J_W(sW) = J_W(W)); c is reported with W11 = 1 and the "
        "paper's c is compared through its normalised weights.",
        "Interpretations: the task is the paddle contact point, a virtual prismatic joint "
        f"q3 in [0, Q3max] along link 2 (psi = {t.virtual_joint_angle_deg} deg); c[0] = "
        "q3(t0) and q_m(t0) is the overarm (q2 < 0) inverse kinematics of x0 at q3(t0); "
        "xi_1 = -v; Zghal's barrier (u-l)^2/(4(u-h)(h-l)) for the garbled eq. (9); "
        "constraints checked at every dt sample.",
    ]
    fig5_q3 = [tr.q3_range[0] for tr in run.fig5.values()]
    for case in ("S2a", "S2b", "S3a", "S3b"):
        e = cases[case]
        if e["feasible"]:
            continue
        pc = e["paper"]["c_in_our_model"]
        tau = float(np.max(e["max_abs_torque"]))
        text = (
            f"{case}: no feasible c on our model. The optimisation ({e['optimiser']['starts']} "
            "SLSQP starts, then the least-infeasible search) ends at min normalised margin "
            f"{e['min_margin']:.3g}: {_violation_text(e['violations'])}. The paper's own c* "
            f"on our model: {_violation_text(pc['violations'])}. The failure is kinematic: "
            f"the torques stay below {tau:.0f} N m, so no torque model or drive-train inertia "
            "changes it"
        )
        if case[:2] == "S2":
            text += (
                "; and S2 is rate independent (q(x1) is fixed by the path geometry), so the "
                "q3 excursion is the same for every gamma_rel"
            )
            if case == "S2a":  # the Fig. 5 sweep uses the S2a solution
                text += (
                    f" (Fig. 5 sweep: lowest q3 {100 * min(fig5_q3):.3g} to "
                    f"{100 * max(fig5_q3):.3g} cm)"
                )
            text += "."
            empty = [
                name
                for name, intervals in (
                    ("gamma_rel", run.gamma_intervals),
                    ("v0", run.v0_intervals),
                    ("d", run.d_intervals),
                )
                if case in intervals and intervals[case].interval is None
            ]
            if empty:
                text += f" The {', '.join(empty)} studies of {case} find no feasible grid point."
        else:
            text += f"; the gradient term does not help (optimised k = {e['k']:.3g})."
        notes.append(text)
    cons = run.consistency
    cfg_h, best = cons["configured_heading"], cons["best_heading"]
    s2a = cons["paper_c_at_best_heading"]["S2a"]
    notes.append(
        "Consistency with the paper (diagnostic, no default changed): with the paper's own c*, "
        f"our lowest joint velocities differ from the published ones ({cons['scan_deg'][0]:.0f}"
        f" to {cons['scan_deg'][1]:.0f} deg heading scan) by {cfg_h['rms_error']:.2f} rad/s "
        f"RMS at the Table I heading {cfg_h['heading_deg']:.1f} deg, but by only "
        f"{best['rms_error']:.3f} rad/s at {best['heading_deg']:.2f} deg, where the paper's "
        f"c*_S2a is {'feasible' if s2a['feasible'] else 'still infeasible'} (q3 in "
        f"[{100 * s2a['q3_range'][0]:.3g}, {100 * s2a['q3_range'][1]:.3g}] cm). The published "
        "S2/S3 numbers thus fit a path about "
        f"{abs(cfg_h['heading_deg'] - best['heading_deg']):.1f} deg shallower at x0 than "
        "Table I states (or another unreported difference in the task geometry) rather than "
        "the Table I task, on which S2a and S3a have no feasible c."
    )
    s1 = [
        c
        for c in ("S1a", "S1b")
        if "tau1" in cases[c]["violated"] or "tau2" in cases[c]["violated"]
    ]
    if len(s1) < 2:
        notes.append(
            "S1 violates the velocity limits as in the paper; on our Table I model its peak "
            "torques ("
            + ", ".join(
                f"{c}: {np.max(cases[c]['max_abs_torque']):.1f} N m" for c in ("S1a", "S1b")
            )
            + ") stay below the torque limit, whereas the paper's Fig. 4 shows torque violations."
        )
    gi = run.gamma_intervals.get("S2b")
    if gi is not None and gi.interval is not None:
        lim = run.study_limiting["gamma"]["S2b"]

        def by(side: str) -> str:
            names = lim[side]
            return "the search grid end" if names is None else "/".join(names) or "none"

        notes.append(
            f"S2b gamma_rel interval [{gi.interval[0]:.2f}, {gi.interval[1]:.2f}] g (paper "
            f"[-1.1, 5] g): the upper end is set by {by('upper')} (paper: tau1), the lower end "
            f"by {by('lower')} (paper: q3). The Table I torques of our model are lower than "
            "the paper's (see also S1); Table I lists link data only, and a drive-train "
            "inertia (task.rotor_inertia) raises them."
        )
    pe = run.planner_error
    notes.append(
        "Workspace error of the fixed-step RK4 (1 ms): planner and joints integrated as one "
        f"ODE {pe['experiment_coupled_rk4_workspace_error_m']:.2g} m on the experiment's ramp; "
        "as two separate loops (half-step task velocity from the mean of two planner samples) "
        f"{pe['experiment_decoupled_rk4_workspace_error_m']:.2g} m (paper: order 1e-6 m)."
    )
    return notes


def _world(p: Array) -> Array:
    """Paper plane ``(x1, x2)`` -> world ``(x, 0, z)``, shape (..., 3)."""
    p = np.asarray(p, dtype=float)
    return np.stack([p[..., 0], np.zeros(p.shape[:-1]), p[..., 1]], axis=-1)


def paddle_trajectories(run: PaddleRun) -> dict[str, Array]:
    """``trajectories.npz`` content: the animation contract plus the figure data.

    The animated motion is the first experiment trial (actual actuated joints, planned
    ``q3``) with the part in free flight; ``fig4_*``, ``fig5_*`` and ``fig8_*`` hold the
    series of Schill Figs. 4, 5 and 8.
    """
    cfg = run.config
    ex = run.experiment
    ref = run.experiment_reference
    task = make_tasks(cfg)[cfg.experiment.case[2]]
    arm, q3_max, path = task.arm, task.q3_max, task.path
    q = np.concatenate([ex.q[0], ref.q[:, 2:3]], axis=-1)
    pts = arm.points(q, q3_max)  # base, elbow, paddle base, paddle end, contact
    x1 = np.linspace(path.x0[0] - 0.15, float(ref.x_planned[-1, 0]) + 0.1, 200)
    out: dict[str, Array] = {
        "t": ex.t,
        "arm_points_world": _world(pts[:, :3]),
        "paddle_segment_world": _world(pts[:, 2:4]),
        "ball_world": _world(path.part_position(ex.t)),
        "ballistic_path_world": _world(np.stack([x1, path.height_at(x1)], axis=-1)),
        "ee_world": _world(pts[:, 4]),
        "ee_planned_world": _world(ref.x_planned),
        "q_reference": ref.q,
        "gamma_rel_reference": ref.gamma_rel,
        "limits_qdot": np.array(cfg.task.qdot_limits),
        "limits_tau": np.array(cfg.task.tau_limits),
        "q3_max_cases": np.array(cfg.task.q3_max),
        "fig4_t": run.trajectories["S1a"].t,
        "fig5_gamma_g": np.array(sorted(run.fig5)),
        "fig5_t": run.fig5[min(run.fig5)].t,
        "fig5_q3": np.array([run.fig5[k].q[:, 2] for k in sorted(run.fig5)]),
        "fig5_tau1": np.array([run.fig5[k].tau[:, 0] for k in sorted(run.fig5)]),
        "fig8_t": ex.t,
        "fig8_error": ex.error,
        "fig8_mean": ex.mean_error,
        "fig8_std": ex.std_error,
        "fig8_workspace_error": ex.workspace_error,
    }
    for case in CASES:
        tr = run.trajectories[case]
        out[f"fig4_{case}_q"] = tr.q
        out[f"fig4_{case}_qdot"] = tr.qdot[:, :2]
        out[f"fig4_{case}_tau"] = tr.tau
    return out
