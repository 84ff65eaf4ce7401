"""The documentation table of the paddle scenario's configuration: one row per key.

Every key of :class:`~tosscatch.scenarios.paddle.config.PaddleConfig` has a row here
(meaning, unit, valid range as checked by ``PaddleConfig.validate``, source);
``tosscatch paddle --print-config`` prints the defaults with these comments, and a test fails
when a key has no row.
"""

from __future__ import annotations

from tosscatch.config import KeyDoc

__all__ = ["PADDLE_PARAMETERS"]

_T1 = "Schill Table I"
_SEARCH = "(min, max, step), min < max, 0 < step <= max - min, at most 2000 points"

#: One row per dotted key of :class:`PaddleConfig`.
PADDLE_PARAMETERS: dict[str, KeyDoc] = {
    "task.x0": KeyDoc(
        "nominal start point x0* of the part",
        "m",
        _T1,
        "two finite numbers, within reach for both q3_max",
    ),
    "task.v0": KeyDoc("initial speed of the part and the end effector", "m/s", _T1, "(0, 50]"),
    "task.heading_deg": KeyDoc("initial heading alpha0", "deg", _T1, "[-89.9, 89.9]"),
    "task.g": KeyDoc("gravitational acceleration of the part", "m/s^2", _T1, "(0, 100]"),
    "task.t_f": KeyDoc("tracking duration", "s", "Schill Sec. IV: 60 ms", "(0, 1]"),
    "task.dt": KeyDoc(
        "RK4 step and constraint sampling period",
        "s",
        "Schill Sec. IV: 1 ms",
        "[1e-5, t_f / 4], at most 10000 samples",
    ),
    "task.q3_max": KeyDoc(
        "exploitable end-effector lengths of cases a and b", "m", _T1, "each in (0, l2]"
    ),
    "task.qdot_limits": KeyDoc(
        "lower and upper joint velocity limit of both actuated joints",
        "rad/s",
        _T1,
        "finite, lower < upper",
    ),
    "task.tau_limits": KeyDoc(
        "lower and upper torque limit of both actuated joints", "N m", _T1, "finite, lower < upper"
    ),
    "task.virtual_joint_angle_deg": KeyDoc(
        "angle between link 2 and the virtual joint",
        "deg",
        "assumed: the paddle continues link 2",
        "[-180, 180]",
    ),
    "task.elbow": KeyDoc(
        "inverse-kinematics branch (-1: overarm, q2 < 0)",
        "-",
        "assumed: fits the paper's folding elbow",
        "-1 or 1",
    ),
    "task.rotor_inertia": KeyDoc(
        "motor inertia reflected to each actuated joint, added to M",
        "kg m^2",
        "assumed: 0 (Table I lists link data only)",
        "each in [0, 100]",
    ),
    "optimisation.starts": KeyDoc(
        "SLSQP runs from the best points of a coarse start grid", "-", "numerics", "1 ... 36"
    ),
    "optimisation.max_iter": KeyDoc("SLSQP iterations per run", "-", "numerics", "1 ... 10000"),
    "optimisation.tol": KeyDoc("SLSQP ftol", "-", "numerics", "(0, 0.01]"),
    "optimisation.barrier_margin": KeyDoc(
        "normalised distance to a limit below which the barrier is extended quadratically",
        "-",
        "numerics",
        "(0, 0.1]",
    ),
    "flexibility.fig5_gamma_g": KeyDoc(
        "gamma_rel values of Fig. 5, in units of g", "g", "Schill Fig. 5", "1 to 100 finite values"
    ),
    "flexibility.gamma_search_g": KeyDoc(
        "grid bracketing the feasible gamma_rel before bisection", "g", "numerics", _SEARCH
    ),
    "flexibility.gamma_tol_g": KeyDoc(
        "bisection tolerance of gamma_rel", "g", "numerics", "(0, 1]"
    ),
    "flexibility.v0_search": KeyDoc(
        "grid of the initial speed", "m/s", "numerics", _SEARCH + ", min > 0"
    ),
    "flexibility.v0_tol": KeyDoc(
        "bisection tolerance of the initial speed", "m/s", "numerics", "(0, 1]"
    ),
    "flexibility.d_search": KeyDoc(
        "grid of d, the horizontal start coordinate (Sec. IV-C)", "m", "numerics", _SEARCH
    ),
    "flexibility.d_tol": KeyDoc("bisection tolerance of d", "m", "numerics", "(0, 1]"),
    "experiment.case": KeyDoc(
        "the optimised solution tracked in the experiment",
        "",
        "Schill Sec. V: S2a",
        "S2a, S2b, S3a or S3b",
    ),
    "experiment.trials": KeyDoc("number of seeded trials", "-", "Schill Sec. V: 10", "1 ... 1000"),
    "experiment.seed": KeyDoc(
        "base seed; trial i uses default_rng([seed, i])", "-", "assumed", "an integer"
    ),
    "experiment.kp": KeyDoc("PD position gain", "N m/rad", "Schill Sec. V", "(0, 1e7]"),
    "experiment.kd": KeyDoc("PD velocity gain", "N m s/rad", "Schill Sec. V", "[0, 1e5]"),
    "experiment.control_period": KeyDoc(
        "controller period and reference sampling", "s", "Schill Sec. V: 1 kHz", "[1e-5, t_f / 4]"
    ),
    "experiment.encoder_resolution": KeyDoc(
        "load-side encoder quantum", "rad", "Schill Sec. V", "[0, 0.1]"
    ),
    "experiment.torque_noise_std": KeyDoc(
        "std of additive motor-torque noise", "N m", "assumed: the paper gives none", "[0, 100]"
    ),
    "experiment.substeps": KeyDoc(
        "RK4 substeps of the plant per control period",
        "-",
        "numerics",
        "1 ... 1000, at most 1e6 plant steps in all",
    ),
    "experiment.ramp_start": KeyDoc(
        "start of the gamma_rel ramp", "s", "Schill Sec. V: 30 ms", "[0, t_f]"
    ),
    "experiment.ramp_end_g": KeyDoc(
        "gamma_rel at t_f, in units of g", "g", "Schill Sec. V: 4 g", "[-20, 20]"
    ),
}
