"""The full pizza scenario (Satici Sec. VII): toss, estimated flight with replanning, catch.

One run, on one clock that starts with the toss (``t = 0``):

1. **Toss** (:func:`tosscatch.scenarios.toss.run_toss`): the arm holds the dough with
   ``k = 3`` soft fingers and the toss controller drives it to the perturbed release twist
   of Sec. VII; the dough is released at ``t_r``.
2. **Flight** (true state): the dough flies from its release state with its variable
   inertia, integrated by :func:`tosscatch.bodies.simulate_flight` (RKMK4, Satici eqs.
   (6)-(7)), in air (drag, lift and moment of :mod:`tosscatch.bodies.aero`, parameters
   ``aero``) or, with ``aero.enabled = false``, in the paper's vacuum. The summary reports
   how far the true dough at the catch is from the vacuum flight from the same release.
3. **Sensing**: a simulated camera (:class:`tosscatch.sim.camera.Camera`) measures the
   dough's pose (and radius) at ``camera.rate`` with ``camera.sigma_p`` / ``camera.sigma_deg``
   noise from a seeded generator; the flight estimator
   (:class:`tosscatch.estimation.FlightEstimator`) fuses each frame. Its track starts from
   the release state known to the arm, with the uncertainty ``release``; in air it
   estimates the drag and lift coefficients from the prior ``aero.coefficient_std``.
4. **Planning**: the first catch plan is made at the release from the release state known
   to the arm (the dough is held until then, so its state is the hand's); from the
   ``catch.min_frames``-th camera frame on, the plan is replanned (warm-started) at every
   frame from the estimator's prediction and the tool's current state, except in the last
   ``catch.replan_cutoff`` seconds before the catch. The planner's closed-form flight is
   the osculating one (:meth:`FlightPrediction.rebased`): ballistic and torque-free through
   the estimator's predicted state at the current plan's catch time, so that the catch
   point, the normal and their rates there include the modelled air forces.
5. **Control**: the catching controller (:mod:`tosscatch.control.catch`) tracks the current
   plan at ``catch.control_rate`` on the full arm dynamics: one ``dynamics_terms`` call per
   period, torque held over the period, the arm integrated by RK4 with Pinocchio's ABA
   (``catch.integrator = "rk4"``) or by semi-implicit Euler (``"euler"``). The null-space
   manipulability gradient is refreshed every ``catch.gradient_period`` seconds and held in
   between (it costs seven Coriolis evaluations).
6. **End** at the plan's catch time ``t_f``: the last control period is shortened to end
   exactly there. The tool's actual pose is compared with the true dough pose at ``t_f``:
   the angle between the z-axes and the distance to the true catch point
   ``p_d - l_h R_d e3`` (Satici Sec. V-B: the tool directly underneath the dough).

Every step checks the arm and dough states for NaN/Inf and stops with status
``"non_finite"``. A dough that cannot be caught ends the run with a failure status and its
reason: ``"toss_failed"``, ``"no_catch"`` (no admissible catch plan), ``"unreachable"``
(the catch point is beyond the arm's reach), ``"timeout"``, ``"missed"`` (the tool ended
outside the tolerances ``catch.position_tolerance`` / ``catch.angle_tolerance_deg``).
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from tosscatch import _validate as v
from tosscatch._validate import Array
from tosscatch.bodies import DoughState, ShapeLaw, aero_wrench, predict, simulate_flight
from tosscatch.control.catch import (
    CatchGains,
    CatchReference,
    catch_torque_unchecked,
    z_axis_angle,
)
from tosscatch.errors import ConfigError
from tosscatch.estimation import FlightEstimator
from tosscatch.grasp import hand_clearance
from tosscatch.planning import CatchProblem, FlightPrediction, ToolState, Workspace, plan_catch
from tosscatch.robots import limit_usage, rodyman_right_arm
from tosscatch.robots.manipulability import (
    dynamic_manipulability,
    dynamic_manipulability_gradient,
)
from tosscatch.scenarios.pizza_params import PizzaParams, check_pizza_ranges, make_dough
from tosscatch.scenarios.toss import run_toss
from tosscatch.sim.arm import step_euler, step_rk4
from tosscatch.sim.camera import Camera
from tosscatch.sim.profiling import SectionClock

logger = logging.getLogger(__name__)

__all__ = [
    "PAPER",
    "CameraParams",
    "CatchParams",
    "PizzaConfig",
    "PizzaResult",
    "run_pizza",
]

#: The paper's reference values (Satici Sec. VII) that a run is compared against.
PAPER: dict[str, Any] = {
    "release_twist_body": [0.1, -0.1, 3.1321, 0.75, -0.5, 49.199],
    "toss_duration_s": 0.08,
    "t_f_s": 0.729,
    "p_dough_m": [0.31331, -0.26305, 1.6793],
    "R_dough": [
        [-0.3925, 0.84341, -0.36686],
        [-0.91162, -0.30383, 0.27684],
        [0.12203, 0.4431, 0.88813],
    ],
    "p_tool_m": [0.48, -0.38, 1.46],
    "R_tool": [
        [0.77963, -0.50743, -0.36686],
        [0.61235, 0.74053, 0.27684],
        [0.13116, -0.44048, 0.88813],
    ],
    "revolutions": 5.0,
    "manipulability": "dips during the toss, ends slightly above its start",
}


@dataclass(frozen=True)
class CameraParams:
    """The simulated camera (assumed: a 200 Hz tracker, 2 mm / 1 degree noise)."""

    rate: float = 200.0  # [Hz]
    sigma_p: float = 0.002  # [m] per axis
    sigma_deg: float = 1.0  # [deg] per axis
    sigma_radius: float = 0.002  # [m]
    noise: bool = True  # False: exact measurements (the estimator still runs)


@dataclass(frozen=True)
class CatchParams:
    """Catch planning and control (assumed values; the paper gives no gains)."""

    k_R: float = 15.0  # [1/s] rotational potential gain
    k_p: float = 25.0  # [1/s] translational potential gain
    k_d: float = 80.0  # [1/s] velocity-error rate
    k_n: float = 2.0  # [N m] null-space manipulability ascent (on grad log w)
    k_v: float = 2.0  # [1/s] null-space damping
    alpha: float = 0.01  # [-] jerk weight of the catch cost (beta = 1 - alpha)
    plan_yaw_rate: bool = False  # give the planner the tool's spin about its own z-axis
    control_rate: float = 1000.0  # [Hz]
    integrator: str = "rk4"  # "rk4" | "euler"
    gradient_period: float = 0.01  # [s] refresh of the manipulability gradient
    replan: bool = True
    replan_from: str = "plan"  # "plan": the plan's state now; "tool": the measured tool state
    min_frames: int = 3  # camera frames fused before the first camera-based replan
    replan_cutoff: float = 0.02  # [s] no replanning this close to the catch
    max_flight_time: float = 2.0  # [s] after the release: give up (timeout)
    reach_fraction: float = 0.9  # [-] catch point within this share of the arm's reach
    position_tolerance: float = 0.005  # [m] success: tool within this of the catch point
    angle_tolerance_deg: float = 1.0  # [deg] success: z-axes within this angle


@dataclass(frozen=True)
class PizzaConfig(PizzaParams):
    """All parameters of a pizza run: the shared pizza defaults plus camera and catch.

    TOML files override any subset by the same names, e.g. ``seed = 3``, ``[camera]``
    ``rate = 100``, ``[catch]`` ``k_p = 30``, ``[toss]`` ``h_d = 0.6``.
    """

    camera: CameraParams = field(default_factory=CameraParams)
    catch: CatchParams = field(default_factory=CatchParams)
    seed: int = 0

    def validate(self) -> PizzaConfig:
        """Check every range; returns ``self``.

        Raises:
            ConfigError: naming the dotted field and the valid range.
        """
        super().validate()
        c = self.camera
        v.positive(c.rate, "camera.rate", ConfigError)
        v.positive(c.sigma_p, "camera.sigma_p", ConfigError)
        v.positive(c.sigma_deg, "camera.sigma_deg", ConfigError)
        v.positive(c.sigma_radius, "camera.sigma_radius", ConfigError)
        k = self.catch
        for name in ("k_R", "k_p", "k_d"):
            v.positive(getattr(k, name), f"catch.{name}", ConfigError)
        v.nonnegative(k.k_n, "catch.k_n", ConfigError)
        v.nonnegative(k.k_v, "catch.k_v", ConfigError)
        alpha = v.scalar(k.alpha, "catch.alpha", ConfigError)
        if not 0.0 < alpha < 1.0:
            raise ConfigError("catch.alpha", f"must be in (0, 1), got {alpha}")
        rate = v.positive(k.control_rate, "catch.control_rate", ConfigError)
        if rate < 100.0:
            raise ConfigError("catch.control_rate", f"must be >= 100 Hz, got {rate}")
        if c.rate > rate:
            raise ConfigError(
                "camera.rate", f"must not exceed catch.control_rate ({rate} Hz), got {c.rate}"
            )
        if k.replan_from not in ("plan", "tool"):
            raise ConfigError(
                "catch.replan_from", f"must be 'plan' or 'tool', got {k.replan_from!r}"
            )
        if k.integrator not in ("rk4", "euler"):
            raise ConfigError("catch.integrator", f"must be 'rk4' or 'euler', got {k.integrator!r}")
        v.positive(k.gradient_period, "catch.gradient_period", ConfigError)
        if isinstance(k.min_frames, bool) or not isinstance(k.min_frames, int) or k.min_frames < 2:
            raise ConfigError("catch.min_frames", f"must be an integer >= 2, got {k.min_frames!r}")
        v.nonnegative(k.replan_cutoff, "catch.replan_cutoff", ConfigError)
        v.positive(k.max_flight_time, "catch.max_flight_time", ConfigError)
        reach = v.scalar(k.reach_fraction, "catch.reach_fraction", ConfigError)
        if not 0.0 < reach <= 1.0:
            raise ConfigError("catch.reach_fraction", f"must be in (0, 1], got {reach}")
        v.positive(k.position_tolerance, "catch.position_tolerance", ConfigError)
        v.positive(k.angle_tolerance_deg, "catch.angle_tolerance_deg", ConfigError)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError("seed", f"must be an integer >= 0, got {self.seed!r}")
        check_pizza_ranges(self, ("camera", "catch"))  # ranges and step budget
        return self

    def as_dict(self) -> dict[str, object]:
        """All parameters as plain data (for ``summary.json``)."""
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class PizzaResult:
    """Outcome of :func:`run_pizza`.

    Attributes:
        status: ``"caught"`` or a failure status (module docstring).
        reason: a sentence explaining the status.
        config: the resolved configuration.
        toss: the toss phase's summary dict (unchanged from the toss result).
        catch: the catch numbers (keys of ``summary.json``'s ``"catch"``), or an empty dict
            when the run ended before a catch time existed.
        trajectories: the run's time series (pizza contract of the run folder).
        series: extra time series for the figures (``t``, ``rotation_error``,
            ``position_error``, ``torque_norm``, ``manipulability``, ``phase``).
        timing: wall time, simulated time, real-time factor and shares per section.
        differences: sentences saying where and why this run's numbers differ from the
            paper's (``summary.json``'s ``"differences_from_paper"``).
    """

    status: str
    reason: str
    config: PizzaConfig
    toss: dict[str, Any]
    catch: dict[str, Any]
    trajectories: dict[str, Array]
    series: dict[str, Array]
    timing: dict[str, Any]
    differences: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """True when the dough was caught within the tolerances."""
        return self.status == "caught"

    def summary(self) -> dict[str, Any]:
        """The ``summary.json`` content (without the fields the run-folder writer adds)."""
        return {
            "status": self.status,
            "reason": self.reason,
            "toss": self.toss,
            "catch": self.catch,
            "params": self.config.as_dict(),
            "seed": self.config.seed,
            "paper": PAPER,
            "differences_from_paper": self.differences,
            "timing": self.timing,
        }


ProgressFn = Callable[[float, str], None]


# -- helpers ----------------------------------------------------------------------------


def _reach_ball(robot: Any, fraction: float) -> tuple[Array, float]:
    """Centre (3,) [m] and radius [m] of the ball the catch point must lie in.

    With the tool z-axis near vertical at the catch (it is along the dough's normal), the
    wrist centre is ``l3`` below the tool origin, and the wrist can be at most ``l1 + l2``
    from the shoulder. The ball is therefore centred ``l3`` above the shoulder, with radius
    ``fraction (l1 + l2)``: ``fraction < 1`` keeps the elbow away from its stretched-out
    singularity (at 0.9 the elbow is still bent by about 50 degrees).
    """
    p = robot.params
    centre = np.array([0.0, -p["l0y"], p["l0z"] + p["l3"]])
    return centre, float(fraction * (p["l1"] + p["l2"]))


class _Log:
    """Preallocated per-step arrays of the flight/catch phase."""

    def __init__(self, n_max: int, n_joints: int) -> None:
        self.k = 0
        self.t = np.empty(n_max)
        self.q = np.empty((n_max, n_joints))
        self.qdot = np.empty((n_max, n_joints))
        self.T_tool = np.empty((n_max, 4, 4))
        self.T_ref = np.empty((n_max, 4, 4))
        self.tau = np.empty((n_max, n_joints))
        self.w = np.empty(n_max)

    def add(
        self, t: float, q: Array, qdot: Array, T_tool: Array, T_ref: Array, tau: Array, w: float
    ) -> None:
        k = self.k
        self.t[k] = t
        self.q[k] = q
        self.qdot[k] = qdot
        self.T_tool[k] = T_tool
        self.T_ref[k] = T_ref
        self.tau[k] = tau
        self.w[k] = w
        self.k = k + 1

    def arrays(self) -> dict[str, Array]:
        k = self.k
        return {
            "t": self.t[:k],
            "q": self.q[:k],
            "qdot": self.qdot[:k],
            "T_tool": self.T_tool[:k],
            "T_ref": self.T_ref[:k],
            "tau": self.tau[:k],
            "w": self.w[:k],
        }


@dataclass
class _Outcome:
    status: str = "caught"
    reason: str = ""
    t_f: float = math.nan
    plans: int = 0
    replans: int = 0
    frames: int = 0
    accepted: int = 0
    replan_failures: int = 0
    newton: list[int] = field(default_factory=list)
    plan_statuses: dict[str, int] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)


# -- the planner boundary ---------------------------------------------------------------


def _reference(plan: Any, t_plan: float) -> CatchReference:
    """The plan's sample at plan time ``t_plan`` as a controller reference."""
    s = plan.sample(t_plan)
    return CatchReference(s.T_world_tool, s.V_body, s.dV_body)


# -- the run ----------------------------------------------------------------------------


def run_pizza(
    config: PizzaConfig | None = None, *, progress: ProgressFn | None = None
) -> PizzaResult:
    """Run the full pizza scenario (module docstring) and return its result.

    Args:
        config: all parameters (validated here); default :class:`PizzaConfig()`.
        progress: called as ``progress(fraction, note)`` with the share of the expected
            simulated time done.

    Returns:
        A :class:`PizzaResult`; a dough that cannot be caught is a status, not an exception.

    Raises:
        ConfigError: a parameter out of range (naming the dotted field).
    """
    config = (config if config is not None else PizzaConfig()).validate()
    clock = SectionClock(["toss", "flight", "sensing", "planning", "control", "dynamics"])
    report = progress if progress is not None else (lambda fraction, note: None)
    robot = rodyman_right_arm(gravity=config.gravity)
    expected = 0.08 + 2.0 * math.sqrt(2.0 * config.toss.h_d / config.gravity)  # [s]

    t0 = clock.now()
    toss = run_toss(config, robot, progress=lambda t: report(t / expected, "toss"))
    clock.add("toss", t0)
    toss_summary = toss.summary()
    out = _Outcome()
    if toss.release is None:
        out.status, out.reason = "toss_failed", f"the toss ended with status {toss.status!r}"
        return _finish(config, robot, toss, toss_summary, None, out, clock, None, None)

    phase = _CatchPhase(config, robot, toss, clock, report, expected)
    phase.run(out)
    return _finish(config, robot, toss, toss_summary, phase, out, clock, phase.log, phase.flight)


_BLOCK = 8  # camera periods of true flight integrated per simulate_flight call


class _Blowup(Exception):
    """Internal: the true flight became non-finite."""


def _between(state: DoughState, s: float, gravity: float) -> tuple[Array, Array, Array]:
    """The dough pose ``s`` seconds after ``state``, for drawing between camera instants.

    The position is ballistic (exact in a vacuum; in air off by ``|a_air| s^2 / 2``, below
    20 um for a camera period); the orientation is ``R exp(s omega)``, first order in ``s``
    (error ~1e-4 rad). Used only for the logged samples.
    """
    p = state.p + s * state.v
    p[2] -= 0.5 * gravity * s * s
    v = state.v.copy()
    v[2] -= gravity * s
    return p, v, state.R @ np.asarray(pin.exp3(s * state.omega))


class _CatchPhase:
    """State and loop of the flight/catch phase (one instance per run)."""

    def __init__(
        self,
        config: PizzaConfig,
        robot: Any,
        toss: Any,
        clock: SectionClock,
        report: ProgressFn,
        expected: float,
    ) -> None:
        cc, cam = config.catch, config.camera
        self.config, self.robot, self.toss, self.clock = config, robot, toss, clock
        self.report, self.expected = report, expected
        self.release: DoughState = toss.release
        self.t_r = float(self.release.t)
        self.dt = 1.0 / cc.control_rate
        self.steps_per_frame = max(1, round(cc.control_rate / cam.rate))
        self.gradient_steps = max(1, round(cc.gradient_period * cc.control_rate))
        self.gains = CatchGains(cc.k_R, cc.k_p, cc.k_d, cc.k_n, cc.k_v).validate()
        self.dough = make_dough(config.dough, stretch_start=self.t_r)
        shape = self.dough.shape
        assert shape is not None  # Dough.__post_init__ always resolves its shape law
        self.shape: ShapeLaw = shape
        rng = np.random.default_rng(config.seed)
        self.camera = Camera(
            cam.rate,
            cam.sigma_p if cam.noise else 0.0,
            math.radians(cam.sigma_deg) if cam.noise else 0.0,
            rng,
        )
        self.sigma_radius = cam.sigma_radius if cam.noise else 0.0
        air = config.aero
        self.aero = air.model() if air.enabled else None
        self.wrench = None if self.aero is None else aero_wrench(self.aero, self.shape)
        self.estimator = FlightEstimator(
            self.dough,
            gravity=config.gravity,
            sigma_p=cam.sigma_p,
            sigma_theta=math.radians(cam.sigma_deg),
            sigma_radius=cam.sigma_radius,
            aero=self.aero,
            aero_coefficient_std=(
                None if self.aero is None else air.coefficient_std * np.abs(self.aero.coefficients)
            ),
        )
        # the dough is held until the release: its state is the hand's, known to the arm
        self.estimator.start(self.release, config.release.covariance())
        self.reach_centre, self.reach = _reach_ball(robot, cc.reach_fraction)
        self._truth_states: list[DoughState] = [self.release]
        n_max = math.ceil(cc.max_flight_time * cc.control_rate) + 2
        self.log = _Log(n_max, robot.n)
        self.flight: dict[str, list[Any]] = {"t": [], "p": [], "v": [], "R": [], "omega": []}
        self.plan: Any = None
        self.first_plan: Any = None  # the plan made at the release (for the paper comparison)
        self.plan_t0 = self.t_r
        self.prediction: FlightPrediction | None = None
        self.rot_err: list[float] = []
        self.pos_err: list[float] = []
        self.plan_log: list[dict[str, float]] = []
        self.V_tool: list[Array] = []  # tool body twists [v; w] at the logged samples

    # -- planning ----------------------------------------------------------------------

    def _prediction(self, t_now: float, t_catch: float) -> FlightPrediction:
        """The planner's flight: osculating the estimator's prediction at ``t_catch`` [s].

        The closed form (a rigid disc, ballistic and torque-free) passes through the
        estimator's predicted state at ``t_catch`` (with the modelled air forces), with the
        inertia frozen at its value there (:meth:`FlightPrediction.rebased`); its ``t = 0``
        is ``t_now``.
        """
        pred = self.estimator.predict(t_catch)
        a, c = self.dough.principal_inertia(t_catch)
        at_catch = FlightPrediction(pred.p, pred.v, pred.R, pred.omega, self.config.gravity, a, c)
        return at_catch.rebased(t_now - t_catch)

    def _make_plan(
        self, t_now: float, tool: ToolState, out: _Outcome, from_plan: bool = False
    ) -> bool:
        """(Re)plan from the estimate at ``t_now``; False (with ``out`` set) when the run must end.

        The first plan must succeed. A replan that fails (no admissible time, unreachable,
        solver failure, e.g. from a poor early estimate) keeps the previous plan and is
        counted; the final evaluation against the true dough judges the catch.
        ``from_plan``: ``tool`` is the current plan's own state (its spin about z already
        follows the choice below, and keeping it exact makes the warm start exact).
        """
        t_start = self.clock.now()
        if not self.config.catch.plan_yaw_rate and not from_plan:
            # The catch is invariant to yaw about the tool's own z-axis (Psi and the end
            # condition ignore it): leave the tool's spin about z out of the plan's initial
            # conditions; the velocity loop brakes it at the rate k_d.
            tool = dataclasses.replace(
                tool,
                omega=np.array([tool.omega[0], tool.omega[1], 0.0]),
                omega_dot=np.array([tool.omega_dot[0], tool.omega_dot[1], 0.0]),
            )
        if self.plan is None:
            alpha = self.config.catch.alpha
            prediction = self._prediction(t_now, t_now)
            problem = CatchProblem(
                tool=tool,
                flight=prediction,
                alpha=alpha,
                beta=1.0 - alpha,
                l_h=self.config.l_h,
                workspace=Workspace(self.reach_centre, self.reach),
                t_max=self.config.catch.max_flight_time,
            )
            plan = plan_catch(problem)
            for _ in range(3):  # osculate at the plan's own catch time, until it settles
                if not plan.ok:
                    break
                t_catch = t_now + float(plan.t_f)
                prediction = self._prediction(t_now, t_catch)
                plan_c = plan_catch(dataclasses.replace(problem, flight=prediction))
                settled = plan_c.ok and abs(float(plan_c.t_f) - float(plan.t_f)) < 1e-4
                plan = plan_c
                if settled:
                    break
        else:
            prediction = self._prediction(t_now, out.t_f)
            plan = self.plan.replan(prediction, tool, elapsed=t_now - self.plan_t0)
        self.clock.add("planning", t_start)
        out.newton.append(int(plan.iterations.get("rotation_newton", 0)))
        out.plan_statuses[plan.status] = out.plan_statuses.get(plan.status, 0) + 1
        if not plan.ok:
            if self.plan is not None:
                out.replan_failures += 1
                logger.info(
                    "replan at t = %.4f s failed (%s); keeping the plan", t_now, plan.status
                )
                return True
            out.status = "unreachable" if plan.status == "unreachable" else "no_catch"
            out.reason = (
                f"no admissible catch plan at the release (t = {t_now:.4f} s): planner status "
                f"{plan.status!r}"
            )
            if plan.status == "unreachable":
                out.reason += (
                    f"; the dough never comes within {self.reach:.3f} m of the point "
                    f"{np.round(self.reach_centre, 3).tolist()} m (l3 above the shoulder), the "
                    "reachable ball of the wrist"
                )
            return False
        if self.plan is not None:
            out.replans += 1
        else:
            self.first_plan = plan
        self.plan, self.plan_t0, self.prediction = plan, t_now, prediction
        out.plans += 1
        out.t_f = t_now + float(plan.t_f)
        self.plan_log.append({"t": t_now, "t_f": out.t_f})
        return True

    def _truth(self, m: int) -> DoughState:
        """The true dough state at the ``m``-th camera instant ``t_r + m / rate``.

        Integrated by RKMK4 (:func:`tosscatch.bodies.simulate_flight`) with one step per
        camera period, in blocks of ``_BLOCK`` periods, with the air's wrench when
        ``aero.enabled``; in a vacuum, at 5 ms steps, its error against the closed-form flight
        is below 4 um and 6 urad after 0.65 s.
        """
        while m >= len(self._truth_states):
            t0 = self.clock.now()
            last = self._truth_states[-1]
            h = self.steps_per_frame * self.dt
            traj = simulate_flight(
                self.dough, last, _BLOCK * h, h, wrench=self.wrench, gravity=self.config.gravity
            )
            self.clock.add("flight", t0)
            if not traj.ok:
                raise _Blowup(f"the dough's flight blew up at t = {traj.t[-1]:.4f} s")
            self._truth_states.extend(traj.state(i) for i in range(1, len(traj.t)))
        return self._truth_states[m]

    def run(self, out: _Outcome) -> None:
        """Fly, sense, replan and control until the catch time (or a failure)."""
        try:
            self._run(out)
        except _Blowup as err:
            out.status, out.reason = "non_finite", str(err)

    def _run(self, out: _Outcome) -> None:
        cc = self.config.catch
        robot, dt, gains, clock = self.robot, self.dt, self.gains, self.clock
        spf, g = self.steps_per_frame, self.config.gravity
        rk4 = cc.integrator == "rk4"
        q = np.array(self.toss.q_release, dtype=float)
        qd = np.array(self.toss.qdot_release, dtype=float)
        # The tool's acceleration at the release: the change of its body twist over the last
        # toss period (the dough is still held, so this is the motion the toss produced).
        d = robot.dynamics_terms(q, qd)
        V = d.J_body @ qd
        tt = self.toss.t
        if len(tt) >= 2:
            V_prev = robot.body_jacobian(self.toss.q[-2]) @ self.toss.qdot[-2]
            Vdot = (V - V_prev) / float(tt[-1] - tt[-2])
        else:
            Vdot = np.zeros(6)
        tau = np.array(self.toss.tau[-1], dtype=float)
        if not self._make_plan(self.t_r, ToolState.from_body_twist(d.g_st, V, Vdot), out):
            return
        grad = np.zeros(robot.n)
        fused = 0
        t_limit = self.t_r + cc.max_flight_time
        k = 0
        while True:
            t = self.t_r + k * dt
            m, i = divmod(k, spf)
            truth = self._truth(m)
            if i == 0:  # camera frame, estimate, replan
                t0 = clock.now()
                meas = self.camera.measure_unchecked(t, truth.p, truth.R)
                radius = float(self.shape.radius(t)) + self.camera.noise(self.sigma_radius)
                result = self.estimator.update(t, meas.p, meas.R, radius)
                out.frames += 1
                out.accepted += int(result.accepted)
                clock.add("sensing", t0)
                # frames fused since the track (re)started
                if result.reason in ("initialized", "reinitialized"):
                    fused = 1
                elif result.accepted:
                    fused += 1
                if (
                    cc.replan
                    and result.accepted
                    and fused >= cc.min_frames
                    and (out.t_f - t > cc.replan_cutoff)
                ):
                    from_plan = cc.replan_from == "plan"
                    if from_plan:
                        ps = self.plan.sample(t - self.plan_t0)
                        tool = ToolState.from_body_twist(ps.T_world_tool, ps.V_body, ps.dV_body)
                    else:
                        tool = ToolState.from_body_twist(d.g_st, V, Vdot)
                    if not self._make_plan(t, tool, out, from_plan):
                        return
            if t >= out.t_f - 1e-12:
                break
            if t > t_limit:
                out.status = "timeout"
                out.reason = f"no catch within catch.max_flight_time = {cc.max_flight_time} s"
                return
            t0 = clock.now()
            ref = _reference(self.plan, t - self.plan_t0)
            t0 = clock.add("planning", t0)
            d = robot.dynamics_terms_unchecked(q, qd)
            t0 = clock.add("dynamics", t0)
            if k % self.gradient_steps == 0:
                w_now = dynamic_manipulability(robot, q)
                if w_now > 0.0:
                    grad = dynamic_manipulability_gradient(robot, q) / w_now
            cmd = catch_torque_unchecked(
                d.g_st, d.J_body, d.Jdot_body, d.M, d.C, d.N, qd, ref, gains, grad
            )
            t0 = clock.add("control", t0)
            tau = cmd.tau
            if not np.all(np.isfinite(tau)):
                out.status, out.reason = "non_finite", f"non-finite joint torque at t = {t:.4f} s"
                return
            V, Vdot = cmd.V_body, cmd.a_des_body
            self.log.add(t, q, qd, d.g_st, ref.T_world_ref, tau, cmd.manipulability)
            self.V_tool.append(cmd.V_body)
            self._log_dough(t, *_between(truth, i * dt, g), truth.omega)
            h = min(dt, out.t_f - t)
            if rk4:
                q, qd = step_rk4(robot, q, qd, tau, h)
            else:
                q, qd = step_euler(d.M, d.C, d.N, q, qd, tau, h)
            clock.add("dynamics", t0)
            if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
                out.status, out.reason = "non_finite", f"the arm state blew up at t = {t:.4f} s"
                return
            k += 1
            if h < dt:  # the shortened last period ends exactly at t_f
                t = out.t_f
                break
            if k % 50 == 0:
                self.report(t / self.expected, "catch")
        # the true dough at the final instant, one RKMK4 step from the last camera instant
        truth = self._truth(m)
        if t - truth.t > 1e-12:
            t0 = clock.now()
            span = t - truth.t
            truth = simulate_flight(
                self.dough, truth, span, span, wrench=self.wrench, gravity=g
            ).final
            clock.add("flight", t0)
        self._final(q, qd, tau, t, truth, out)

    def _log_dough(self, t: float, p: Array, v: Array, R: Array, omega: Array) -> None:
        self.flight["t"].append(t)
        self.flight["p"].append(p)
        self.flight["v"].append(v)
        self.flight["R"].append(R)
        self.flight["omega"].append(omega)

    def _final(
        self, q: Array, qd: Array, tau: Array, t: float, dough: DoughState, out: _Outcome
    ) -> None:
        """Evaluate the catch at ``t`` (= t_f) against the true dough."""
        cc = self.config.catch
        out.t_f = t
        T_tool = self.robot.fk(q)
        R_d, p_d = dough.R, dough.p
        self._log_dough(t, p_d, dough.v, R_d, dough.omega)
        ref = _reference(self.plan, t - self.plan_t0)
        d = self.robot.dynamics_terms(q, qd)
        Jt = np.linalg.solve(d.M, d.J_body.T).T
        w = float(np.sqrt(max(np.linalg.det(Jt @ Jt.T), 0.0)))
        self.log.add(t, q, qd, T_tool, ref.T_world_ref, tau, w)
        self.V_tool.append(d.J_body @ qd)
        p_catch = p_d - self.config.l_h * R_d[:, 2]  # Satici Sec. V-B: under the dough
        err = float(np.linalg.norm(T_tool[:3, 3] - p_catch))
        angle = math.degrees(z_axis_angle(T_tool[:3, :3], R_d))
        # the vacuum flight from the same release (closed form, the paper's model)
        vacuum = predict(self.dough, self.release, t - self.t_r, self.config.gravity)
        n_angle = math.degrees(z_axis_angle(R_d, vacuum.R))
        coefficients = self.estimator.aero_coefficients
        ft = np.array(self.flight["t"])
        wz = np.array(self.flight["omega"])[:, 2]
        revolutions = float(np.trapezoid(wz, ft)) / (2.0 * math.pi)
        out.extra.update(
            T_tool=T_tool,
            p_dough=p_d,
            R_dough=R_d,
            p_catch=p_catch,
            position_error=err,
            angle_deg=angle,
            revolutions=revolutions,
            qd_final=qd,
            flight_vs_vacuum={
                "air": self.aero is not None,
                "p_vacuum": vacuum.p,
                "position_m": float(np.linalg.norm(p_d - vacuum.p)),
                "height_m": float(p_d[2] - vacuum.p[2]),
                "lateral_m": float(np.linalg.norm(p_d[:2] - vacuum.p[:2])),
                "velocity_m_s": float(np.linalg.norm(dough.v - vacuum.v)),
                "normal_deg": n_angle,
                "spin_rad_s": float(dough.omega[2] - vacuum.omega[2]),
            },
            aero_coefficients=(
                None
                if coefficients is None
                else {
                    "names": ["c_d0", "c_d90", "c_l_alpha"],
                    "true": self.aero.coefficients.tolist() if self.aero is not None else None,
                    "estimated": coefficients[0].tolist(),
                    "std": np.sqrt(np.diag(coefficients[1])).tolist(),
                }
            ),
        )
        if err > cc.position_tolerance or angle > cc.angle_tolerance_deg:
            out.status = "missed"
            out.reason = (
                f"at t_f the tool is {1e3 * err:.2f} mm from the catch point and its z-axis is "
                f"{angle:.3f} deg from the dough's (tolerances {1e3 * cc.position_tolerance:g} mm, "
                f"{cc.angle_tolerance_deg:g} deg)"
            )
        else:
            out.status = "caught"
            out.reason = (
                f"tool within {1e3 * err:.2f} mm of the catch point, z-axes {angle:.3f} deg apart"
            )


# -- assembling the result --------------------------------------------------------------


def _cost_at_paper_t_f(plan: Any, t_release: float) -> dict[str, Any] | None:
    """J of the release plan at its own t_f and at the paper's t_f (same problem).

    The paper's catch time is not the minimiser of its functional on our model; this makes
    that checkable: both costs come from :func:`translation_cost` on the first plan's problem.
    """
    from tosscatch.planning import translation_cost

    if plan is None or not plan.ok:
        return None
    prob, T_paper = plan.problem, float(PAPER["t_f_s"]) - t_release
    window = [list(w) for w in plan.translation.window]
    inside = any(lo <= T_paper <= hi for lo, hi in window)
    flight, tool, l_h = prob.flight, prob.tool, prob.l_h

    def cost(T: float) -> float:
        g = flight.p(T) - l_h * flight.normal(T)
        dg = flight.v(T) - l_h * flight.normal_rate(T)
        return float(translation_cost(T, prob.alpha, prob.beta, tool.p, tool.v, tool.a, g, dg)[0])

    return {
        "flight_time_ours": float(plan.t_f),
        "flight_time_paper": T_paper,
        "paper_time_admissible": inside,
        "cost_ours": cost(float(plan.t_f)),
        "cost_paper_t_f": cost(T_paper),
    }


_CONTACT_WINDOW = 0.02  # [s] before t_f: the approach to the intended contact, not a collision


def _clearance_summary(
    t: Array, T_dough: Array, radius: Array, thickness: Array, fingers: Array, T_tool: Array,
    t_f: float,
) -> dict[str, Any]:  # fmt: skip
    """Fingertips and palm below the dough's lower face after the release
    (:func:`~tosscatch.grasp.hand_clearance`): the least clearance until ``_CONTACT_WINDOW``
    before t_f and the fingertips' at t_f (about 0 by design: they meet the lower face)."""
    points = np.concatenate([fingers, T_tool[:, None, :3, 3]], axis=1)
    early = t < t_f - _CONTACT_WINDOW
    before = hand_clearance(T_dough[early], radius[early], thickness[early], points[early])
    at_end = hand_clearance(T_dough[-1:], radius[-1:], thickness[-1:], fingers[-1:])
    finite = math.isfinite(before.minimum)
    return {
        "min_clearance_before_contact_m": before.minimum if finite else None,
        "time_s": float(t[early][before.index]) if finite else None,
        "point": ("palm" if before.point == fingers.shape[1] else f"finger {before.point + 1}")
        if finite
        else None,
        "samples_inside_dough": int(np.sum(before.per_sample < 0.0)),
        "fingertips_at_t_f_m": at_end.minimum if math.isfinite(at_end.minimum) else None,
        "window_before_t_f_s": _CONTACT_WINDOW,
    }


def _mu_text(mu: float | None) -> str:
    """A friction requirement for a sentence (None: no coefficient suffices)."""
    return "inf (a finger would have to pull or twist beyond gamma)" if mu is None else f"{mu:.2f}"


def _differences(
    config: PizzaConfig,
    toss: dict[str, Any],
    catch: dict[str, Any],
    t_min_manipulability: float | None,
) -> list[str]:
    """Where this run differs from Satici Sec. VII, and why (from the run's own numbers)."""
    dough = config.dough
    notes = [
        "Robot: the RoDyMan arm's link lengths, masses and inertias are not in the paper; ours "
        "are stated assumptions (tosscatch.robots.rodyman), so torques and the manipulability "
        "index (its absolute value) are ours, not the paper's.",
        f"Dough: mass {dough.mass:g} kg, radius {dough.radius:g} m, thickness "
        f"{dough.thickness:g} m, shape law {dough.shape!r} and the fingers' layout are "
        "assumptions (params.dough, params.fingers); with a growing radius the spin slows "
        "(angular momentum is conserved).",
    ]
    if toss.get("friction_ok") is False:
        notes.append(
            "Toss: the paper's bilateral contact model is simulated; with mu = "
            f"{toss.get('mu')} the fingers would slip: whatever the finger forces, this toss "
            f"needs mu >= {_mu_text(toss.get('mu_required'))} (the exact conic requirement; our "
            "distribution of the forces uses up to "
            f"{toss.get('max_tangential_to_normal_ratio', float('nan')):.2f}), reported as "
            "toss status 'friction_exceeded'."
        )
    for phase_name, usage in (
        ("toss", toss.get("limit_usage")),
        ("catch", catch.get("limit_usage")),
    ):
        if usage and not usage["within_limits"]:
            worst = max(usage["peak"], key=usage["peak"].get)
            joint = int(np.argmax(usage[worst])) + 1
            notes.append(
                f"Limits: the {phase_name} exceeds the arm's assumed joint limits "
                f"(tosscatch.robots.rodyman): its largest use is {usage['peak'][worst]:.2f} times "
                f"the {worst} limit of joint {joint} at t = {usage['peak_time'][worst]:.3f} s "
                f"(peaks: position {usage['peak']['position']:.2f}, velocity "
                f"{usage['peak']['velocity']:.2f}, torque {usage['peak']['torque']:.2f})."
            )
    clear = catch.get("hand_clearance")
    if clear and clear["samples_inside_dough"] > 0:
        notes.append(
            f"Clearance: after the release the hand moves into the dough's path: "
            f"{clear['point']} is {-1e3 * clear['min_clearance_before_contact_m']:.1f} mm inside "
            f"the dough's lower face at t = {clear['time_s']:.3f} s, and some point of the hand "
            f"is inside it at {clear['samples_inside_dough']} control ticks before the catch "
            "(neither the toss's release nor the catch plan keeps the hand below the dough); a "
            "real hand would hit the dough again."
        )
    air = catch.get("flight_vs_vacuum")
    if air and air["air"]:
        notes.append(
            "Flight: ours flies in air (params.aero: drag, lift and moment of a thin disc, "
            "tosscatch.bodies.aero), the paper's in a vacuum. At t_f the true dough is "
            f"{1e3 * air['position_m']:.1f} mm from the vacuum flight from the same release "
            f"({1e3 * air['height_m']:+.1f} mm in height, {1e3 * air['lateral_m']:.1f} mm "
            f"sideways), its velocity differs by {air['velocity_m_s']:.3f} m/s and its normal by "
            f"{air['normal_deg']:.3f} deg. The estimator models the same forces with uncertain "
            "coefficients (params.aero.coefficient_std)."
        )
    cmp = catch.get("first_plan_cost_at_paper_t_f")
    if cmp:
        where = "inside" if cmp["paper_time_admissible"] else "outside"
        notes.append(
            f"Catch time: ours is the minimiser of J over the admissible window (flight time "
            f"{cmp['flight_time_ours']:.4f} s after the release); the paper's t_f (flight time "
            f"{cmp['flight_time_paper']:.4f} s, {where} our window) costs "
            f"J = {cmp['cost_paper_t_f']:.4g} against our {cmp['cost_ours']:.4g} on the same "
            "problem. The paper's free-final-time condition is garbled and its printed sign is "
            "wrong (tosscatch.planning.catch.translation), so its t_f is not J's minimiser here; "
            "catching earlier also means fewer revolutions and a higher catch point."
        )
    if catch.get("R_dough") is not None:
        tilt = math.degrees(math.acos(min(1.0, abs(float(catch["R_dough"][2][2])))))
        paper_tilt = math.degrees(math.acos(float(PAPER["R_dough"][2][2])))
        notes.append(
            f"Dough orientation: our dough's normal is {tilt:.2f} deg from vertical at t_f, the "
            f"paper's {paper_tilt:.1f} deg. For a thin disc (I_z ~ 2 I_xy) spinning at 49 rad/s "
            "the perturbation [0.75, -0.5] rad/s tilts the spin axis by well under 1 deg in "
            "torque-free flight; the tilt comes from the toss itself. The paper's larger tilt "
            "needs an inertia or initial orientation it does not state."
        )
    w = catch.get("manipulability")
    if w and t_min_manipulability is not None:
        after = t_min_manipulability - catch["t_release"]
        when = "during the toss" if after <= 0.0 else f"{after:.3f} s after the release"
        notes.append(
            f"Manipulability: ours is lowest {when} and ends "
            f"{w['end'] / w['start']:.2f} times its start (paper: dips during the toss, ends "
            "slightly above its start)."
        )
    if catch.get("p_dough") is not None:
        gap = float(np.linalg.norm(np.subtract(PAPER["p_tool_m"], PAPER["p_dough_m"])))
        notes.append(
            f"Tool pose: the paper's tool position at t_f is {gap:.3f} m from its dough "
            "position, so its 'tool' point is not the catch point l_h below the dough that its "
            "Sec. V-B prescribes (or its l_h is unstated); ours is the catch point, "
            f"l_h = {config.l_h:g} m below the dough along its normal."
        )
    return notes


def _rows(R: Array) -> list[list[float]]:
    return [[float(x) for x in row] for row in np.asarray(R)]


def _replay_arrays(
    robot: Any,
    toss: Any,
    phase: _CatchPhase | None,
    flight: dict[str, list[Any]] | None,
    fingers_tool: Array,
    phases: Array,
) -> dict[str, Array]:
    """What a replay in another contact simulator needs (:mod:`tosscatch.validation`).

    ``V_tool_body`` and ``V_dough_body`` (n, 6): body twists ``[v; w]`` [m/s, rad/s] of the
    tool and the dough at every sample; ``release_index``: the sample of the release (the
    toss's last); ``contact_index``: the sample where the dough reaches the hand (the
    catch time t_f, phase 2), -1 when the run ended before; ``finger_points_tool`` (k, 3) [m]: the
    fingertips' contact points in the tool frame (contact normal the tool z-axis);
    ``palm_centre_tool`` (3,) [m]: the palm, the tool origin (its plane is the tool's
    xy-plane, ``l_h`` below the dough's centre, see ``pizza_params``).
    """
    V_tool = [
        np.array([robot.body_jacobian(q) @ qd for q, qd in zip(toss.q, toss.qdot, strict=True)])
    ]
    V_dough = [np.asarray(toss.V_so, dtype=float)]
    if phase is not None and flight is not None and len(phase.V_tool) > 1:
        V_tool.append(np.array(phase.V_tool[1:]))
        R = np.array(flight["R"])[1:]
        v_body = np.einsum("nji,nj->ni", R, np.array(flight["v"])[1:])
        V_dough.append(np.concatenate((v_body, np.array(flight["omega"])[1:]), axis=1))
    contact = np.flatnonzero(phases == 2)
    return {
        "V_tool_body": np.concatenate(V_tool),
        "V_dough_body": np.concatenate(V_dough),
        "release_index": np.array(len(toss.t) - 1),
        "contact_index": np.array(int(contact[0]) if contact.size else -1),
        "finger_points_tool": np.asarray(fingers_tool, dtype=float),
        "palm_centre_tool": np.zeros(3),
    }


def _finish(
    config: PizzaConfig,
    robot: Any,
    toss: Any,
    toss_summary: dict[str, Any],
    phase: _CatchPhase | None,
    out: _Outcome,
    clock: SectionClock,
    log: _Log | None,
    flight: dict[str, list[Any]] | None,
) -> PizzaResult:
    """Build the trajectories, figure series, the ``"catch"`` object and the timing."""
    wall = clock.total()
    # Toss phase samples (phase 0).
    n_toss = len(toss.t)
    toss_w = np.array([dynamic_manipulability(robot, q) for q in toss.q])
    toss_tau_norm = np.linalg.norm(toss.tau, axis=1)
    R_t0 = toss.g_st[-1][:3, :3]
    fingers_tool = (toss.finger_points_world[-1] - toss.g_st[-1][:3, 3]) @ R_t0  # tool frame
    r0, h0 = config.dough.radius, config.dough.thickness

    t_parts = [toss.t]
    q_parts = [toss.q]
    T_tool_parts = [toss.g_st]
    T_dough_parts = [toss.g_so]
    fingers_parts = [toss.finger_points_world]
    phase_parts = [np.zeros(n_toss, dtype=np.int8)]
    radius_parts = [np.full(n_toss, r0)]
    thick_parts = [np.full(n_toss, h0)]
    series_t = [toss.t]
    rot_err = [np.full(n_toss, np.nan)]
    pos_err = [np.full(n_toss, np.nan)]
    torque = [toss_tau_norm]
    manip = [toss_w]
    series_phase = [np.zeros(n_toss, dtype=np.int8)]
    optional: dict[str, Array] = {}
    catch: dict[str, Any] = {}
    if phase is not None and log is not None and flight is not None and log.k > 0:
        a = log.arrays()
        # the first flight sample is the release, already the toss's last sample
        sl = slice(1, None)
        t_f_arr = a["t"][sl]
        n_f = t_f_arr.size
        T_dough = np.tile(np.eye(4), (len(flight["t"]), 1, 1))
        T_dough[:, :3, :3] = np.array(flight["R"])
        T_dough[:, :3, 3] = np.array(flight["p"])
        T_dough = T_dough[sl]  # logged at the same instants as the arm samples
        T_tool = a["T_tool"][sl]
        fingers = T_tool[:, None, :3, 3] + np.einsum("nij,kj->nki", T_tool[:, :3, :3], fingers_tool)
        ph = np.ones(n_f, dtype=np.int8)
        if out.status in ("caught", "missed"):
            ph[-1] = 2
        t_parts.append(t_f_arr)
        q_parts.append(a["q"][sl])
        T_tool_parts.append(T_tool)
        T_dough_parts.append(T_dough)
        fingers_parts.append(fingers)
        phase_parts.append(ph)
        radius_parts.append(np.asarray(phase.shape.radius(t_f_arr), dtype=float))
        thick_parts.append(np.asarray(phase.shape.thickness(t_f_arr), dtype=float))
        R, R_ref = a["T_tool"][:, :3, :3], a["T_ref"][:, :3, :3]
        z_err = np.array([0.0, 0.0, 1.0]) - np.einsum("nji,nj->ni", R_ref, R[:, :, 2])
        series_t.append(a["t"])
        rot_err.append(np.linalg.norm(z_err, axis=1))  # |(I - R*^T R) e3|
        pos_err.append(np.linalg.norm(a["T_tool"][:, :3, 3] - a["T_ref"][:, :3, 3], axis=1))
        torque.append(np.linalg.norm(a["tau"], axis=1))
        manip.append(a["w"])
        sp = np.ones(a["t"].size, dtype=np.int8)
        series_phase.append(sp)
        if phase.plan is not None and phase.prediction is not None:
            T_plan = float(phase.plan.t_f)
            ts = np.linspace(0.0, T_plan, 60)
            optional["tool_path_planned"] = np.array(
                [np.asarray(phase.plan.sample(float(s)).T_world_tool)[:3, 3] for s in ts]
            )
            optional["dough_path_predicted"] = phase.prediction.p_many(ts)
            optional["T_world_tool_catch"] = np.asarray(phase.plan.tool_pose_f)
        x = out.extra
        if "T_tool" in x:
            w_all = np.concatenate(manip)
            catch = {
                "t_f": out.t_f,
                "t_release": phase.t_r,
                "flight_time": out.t_f - phase.t_r,
                "p_dough": x["p_dough"],
                "R_dough": _rows(x["R_dough"]),
                "p_tool": x["T_tool"][:3, 3],
                "R_tool": _rows(x["T_tool"][:3, :3]),
                "p_catch": x["p_catch"],
                "z_axis_angle_deg": x["angle_deg"],
                "position_error_m": x["position_error"],
                "revolutions": x["revolutions"],
                "manipulability": {
                    "start": float(w_all[0]),
                    "min": float(np.min(w_all)),
                    "end": float(w_all[-1]),
                },
                "torque_norm_max": float(np.max(np.concatenate(torque))),
                "hand_clearance": _clearance_summary(
                    t_f_arr, T_dough, radius_parts[-1], thick_parts[-1], fingers, T_tool, out.t_f
                ),
                # peak per-joint |value| / limit from the release to t_f, at the control rate
                "limit_usage": limit_usage(robot, a["t"], a["q"], a["qdot"], a["tau"]).to_dict(),
                "tool_speed_at_t_f": float(
                    np.linalg.norm(robot.body_jacobian(a["q"][-1]) @ x["qd_final"])
                ),
                "plans": out.plans,
                "replans": out.replans,
                "replan_failures": out.replan_failures,
                "plan_statuses": dict(out.plan_statuses),
                "camera_frames": out.frames,
                "camera_frames_accepted": out.accepted,
                "effective_camera_rate": config.catch.control_rate / phase.steps_per_frame,
                "first_plan_cost_at_paper_t_f": _cost_at_paper_t_f(phase.first_plan, phase.t_r),
                "flight_vs_vacuum": x["flight_vs_vacuum"],
                "aero_coefficients": x["aero_coefficients"],
            }
    t_all = np.concatenate(t_parts)
    q_all = np.concatenate(q_parts)
    trajectories = {
        "t": t_all,
        "q": q_all,
        "arm_points_world": np.array([robot.joint_origins_world(q) for q in q_all]),
        "T_world_tool": np.concatenate(T_tool_parts),
        "T_world_dough": np.concatenate(T_dough_parts),
        "dough_radius": np.concatenate(radius_parts),
        "dough_thickness": np.concatenate(thick_parts),
        "finger_points_world": np.concatenate(fingers_parts),
        "phase": np.concatenate(phase_parts),
        **optional,
    }
    trajectories.update(
        _replay_arrays(robot, toss, phase, flight, fingers_tool, trajectories["phase"])
    )
    # Satici Fig. 2a: the dough's vertical motion and yaw over the toss and the flight
    v_world_toss = np.einsum("nij,nj->ni", toss.g_so[:, :3, :3], toss.V_so[:, :3])
    fig_t, fig_vz, fig_z, fig_wz = (
        [toss.t],
        [v_world_toss[:, 2]],
        [toss.g_so[:, 2, 3]],
        [toss.V_so[:, 5]],
    )
    if flight is not None and len(flight["t"]) > 1:
        fig_t.append(np.array(flight["t"])[1:])
        fig_vz.append(np.array(flight["v"])[1:, 2])
        fig_z.append(np.array(flight["p"])[1:, 2])
        fig_wz.append(np.array(flight["omega"])[1:, 2])
    yaw_t, yaw_rate = np.concatenate(fig_t), np.concatenate(fig_wz)
    yaw = np.concatenate(([0.0], np.cumsum(0.5 * (yaw_rate[1:] + yaw_rate[:-1]) * np.diff(yaw_t))))
    series = {
        "fig2a_t": yaw_t,
        "fig2a_v_z": np.concatenate(fig_vz),
        "fig2a_z": np.concatenate(fig_z),
        "fig2a_yaw_rate": yaw_rate,
        "fig2a_yaw_angle": yaw,
        "t": np.concatenate(series_t),
        "rotation_error": np.concatenate(rot_err),
        "position_error": np.concatenate(pos_err),
        "torque_norm": np.concatenate(torque),
        "manipulability": np.concatenate(manip),
        "phase": np.concatenate(series_phase),
    }
    t_min_manipulability = None
    if series["manipulability"].size:
        t_min_manipulability = float(series["t"][int(np.argmin(series["manipulability"]))])
    sim_time = float(t_all[-1] - t_all[0])
    shares = clock.shares()
    timing = {
        "wall_s": wall,
        "simulated_s": sim_time,
        "real_time_factor": sim_time / wall if wall > 0 else math.inf,
        "seconds": dict(clock.seconds),
        "shares": shares,
        "control_rate_hz": config.catch.control_rate,
        "integrator": config.catch.integrator,
    }
    return PizzaResult(
        status=out.status,
        reason=out.reason,
        config=config,
        toss=toss_summary,
        catch=catch,
        differences=_differences(config, toss_summary, catch, t_min_manipulability),
        trajectories=trajectories,
        series=series,
        timing=timing,
    )
