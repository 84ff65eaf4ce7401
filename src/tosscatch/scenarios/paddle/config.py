"""Every parameter of the paddle scenario, validated once at the API boundary.

Defaults are Schill and Buss, Table I and text; the values the paper does not give are marked
ASSUMPTION in the docstrings. :func:`check_config` is the one entry check: it is called by
:func:`~tosscatch.scenarios.paddle.run_paddle` and by ``tosscatch paddle`` before any work.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

from tosscatch.config import changed_key, check_sections
from tosscatch.errors import ConfigError
from tosscatch.robots import TABLE_I
from tosscatch.scenarios.paddle.status import OPTIMISED_CASES

__all__ = [
    "MAX_EXPERIMENT_STEPS",
    "MAX_TASK_SAMPLES",
    "ExperimentConfig",
    "FlexibilityConfig",
    "OptimisationConfig",
    "PaddleConfig",
    "TaskConfig",
    "check_config",
    "fast_config",
]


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

    def validate(self) -> PaddleConfig:
        """Check every field; raise :class:`ConfigError` naming it and the valid range.

        Returns:
            ``self``, so that ``config = PaddleConfig(...).validate()`` reads as one step.
        """
        check_sections(self)
        _check_task(self.task)
        _check_reach(self.task)
        _check_optimisation(self.optimisation)
        _check_flexibility(self.flexibility)
        _check_experiment(self, self.experiment)
        return self

    def as_dict(self) -> dict[str, Any]:
        """All parameters as plain data (for ``summary.json``)."""
        return asdict(self)


def check_config(config: object) -> PaddleConfig:
    """The boundary check of the paddle scenario: ``config`` must be a valid PaddleConfig.

    Raises:
        ConfigError: ``config`` is not a :class:`PaddleConfig` (for instance one of its
            sections, or a dict: use ``tosscatch.config.apply_overrides(PaddleConfig(),
            {...})``), or one of its fields is out of range.
    """
    if not isinstance(config, PaddleConfig):
        raise ConfigError(
            "config",
            f"must be a PaddleConfig, got {type(config).__name__}; build one with "
            "apply_overrides(PaddleConfig(), {...}) to change some fields",
        )
    return config.validate()


def _check_task(t: TaskConfig) -> None:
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
            raise ConfigError(f"task.rotor_inertia[{i}]", f"must be in [0, 100] kg m^2, got {J}")
    if t.elbow not in (-1, 1):
        raise ConfigError("task.elbow", f"must be -1 (overarm) or 1, got {t.elbow}")


def _check_reach(t: TaskConfig) -> None:
    from tosscatch.scenarios.paddle.tasks import planar_arm

    arm = planar_arm(t)
    r0 = math.hypot(*t.x0)
    for i, q3 in enumerate(t.q3_max):
        lo, hi = arm.reach(q3)
        if not lo <= r0 <= hi:
            raise ConfigError(
                "task.x0",
                f"start point {t.x0} ({r0:.4f} m from the base) is out of reach for S1 with "
                f"q3_max[{i}] = {q3} m: the reachable distance is [{lo:.4f}, {hi:.4f}] m",
            )


def _check_optimisation(o: OptimisationConfig) -> None:
    if o.starts < 1 or o.starts > 36:
        raise ConfigError("optimisation.starts", f"must be in [1, 36], got {o.starts}")
    if not 1 <= o.max_iter <= 10_000:
        raise ConfigError("optimisation.max_iter", f"must be in [1, 10000], got {o.max_iter}")
    _ranged(o.tol, 0.0, 1e-2, "optimisation.tol", open_lo=True)
    _ranged(o.barrier_margin, 0.0, 0.1, "optimisation.barrier_margin", open_lo=True)


def _check_flexibility(f: FlexibilityConfig) -> None:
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


def _check_experiment(config: PaddleConfig, e: ExperimentConfig) -> None:
    t = config.task
    if e.case not in OPTIMISED_CASES:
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
            changed_key(config, keys),
            f"experiment.trials x task.t_f / experiment.control_period x "
            f"experiment.substeps = {plant_steps} plant steps, more than the limit "
            f"{MAX_EXPERIMENT_STEPS}; lower one of them",
        )
    _ranged(e.ramp_start, 0.0, t.t_f, "experiment.ramp_start")
    _ranged(e.ramp_end_g, -20.0, 20.0, "experiment.ramp_end_g")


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
