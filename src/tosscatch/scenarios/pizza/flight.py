"""The flight phase of the pizza scenario: true flight, sensing, estimation, replanning, control.

From the release (``t_r``) to the plan's catch time ``t_f``, on the scenario clock:

1. **Flight** (true state): the dough flies from its release state with its variable
   inertia, integrated by :func:`tosscatch.bodies.simulate_flight` (RKMK4, Satici eqs.
   (6)-(7)), in air (drag, lift and moment of :mod:`tosscatch.bodies.aero`, parameters
   ``aero``) or, with ``aero.enabled = false``, in the paper's vacuum.
2. **Sensing**: a simulated camera (:class:`tosscatch.sim.camera.Camera`) measures the
   dough's pose (and radius) at ``camera.rate`` with ``camera.sigma_p`` / ``camera.sigma_deg``
   noise from a seeded generator; the flight estimator
   (:class:`tosscatch.estimation.FlightEstimator`) fuses each frame. Its track starts from
   the release state known to the arm, with the uncertainty ``release``; in air it
   estimates the drag and lift coefficients from the prior ``aero.coefficient_std``.
3. **Planning**: the first catch plan is made at the release from the release state known
   to the arm (the dough is held until then, so its state is the hand's); from the
   ``catch.min_frames``-th camera frame on, the plan is replanned (warm-started) at every
   frame from the estimator's prediction and the tool's current state, except in the last
   ``catch.replan_cutoff`` seconds before the catch, and except when the newest prediction's
   catch point at the committed catch time moved less than ``catch.replan_tolerance`` from
   the current plan's (0: replan at every frame; :class:`ReplanLog` keeps every decision;
   the landing renews its prediction at every frame regardless). A replan keeps the first plan's
   catch time, moved only to keep the approach margin (``catch.replan_t_f = "fixed"``;
   ``replan_committed`` in
   :mod:`tosscatch.planning.catch.plan` says why) or optimises it again (``"free"``). The
   planner's closed-form flight is the osculating one (:meth:`FlightPrediction.rebased`):
   ballistic and torque-free through the estimator's predicted state at the current plan's
   catch time, so that the catch point, the normal and their rates there include the
   modelled air forces. The plans are
   in ``catch.mode`` (``matched``: the palm moves with the dough at t_f, with the
   planner's approach check; ``stop``: Satici's rest catch, no check). After a planned toss
   in ``matched`` mode the first plan starts once the hand has braked
   ``DEPTH`` (1.15; without the landing ``DEPTH_NO_LANDING``, 1.6) times
   ``catch.approach_margin`` below the dough (:mod:`.separation`);
   when no admissible t_f keeps the margin, the run plans without the check
   (``FlightResult.approach_collides``) and the catch phase judges the executed clearance.
   Replans keep the margin plus ``catch.approach_margin_sigma`` standard deviations of the
   estimate along the normal at the catch time: they hold it against the estimate, and the
   catch judges the margin against the true dough (a plan that held exactly 5.00 mm left
   the UR5's executed clearance 0.02-0.14 mm short on three seeds of ten).
4. **Control**: the catching controller (:mod:`tosscatch.control.catch`) tracks the current
   plan at ``catch.control_rate`` on the full arm dynamics: one ``dynamics_terms`` call per
   period, torque held over the period, the arm integrated by RK4 with Pinocchio's ABA
   (``catch.integrator = "rk4"``) or by semi-implicit Euler (``"euler"``). The null-space
   manipulability gradient is refreshed every ``catch.gradient_period`` seconds and held in
   between (it costs seven Coriolis evaluations).
5. **End** at the plan's catch time ``t_f``: the last control period is shortened to end
   exactly there, and the true dough is integrated to ``t_f``
   (:mod:`tosscatch.scenarios.pizza.catch` judges the catch). With ``catch.landing = "on"``
   (matched mode) the plan ends matched ``catch.landing_gap`` below the predicted dough and
   the landing (:mod:`.landing`) follows: the controller tracks the predicted dough closing
   the gap, the prediction updated at every accepted camera frame, and the phase ends at the
   first control tick at which a fingertip or the palm touches the true dough; that tick is
   the contact, ``FlightResult.t_f`` (the plan's catch time, where the hand is matched, is
   ``t_matched``). No touch by the time the gap plus three standard deviations of the
   estimate along the normal are closed: status ``"no_touch"``.
6. **A touch before the hand is matched** (``matched`` mode): the touch is checked at every
   control tick from the end of the separation brake (the release without one), on the
   true dough the tick integrates anyway and the tool pose its dynamics terms carry; the
   first touch ends the flight there, as the landing's does: it is the contact
   (``FlightResult.t_f``), the plan's catch time stays ``t_matched`` (later), and the
   absorb starts from that tick; :mod:`.catch` judges by the relative motion at the touch
   whether it landed or collided. Satici's ``stop`` catch waits at rest for the dough and
   ends at t_f.

Every step checks the arm and dough states for NaN/Inf and stops with status
``"non_finite"``. Statuses (:data:`~tosscatch.scenarios.pizza.statuses.FlightStatus`):
``"reached_t_f"``, ``"no_catch"`` (no admissible catch plan), ``"unreachable"`` (the catch
point is beyond the arm's reach), ``"timeout"``, ``"non_finite"``, ``"no_touch"``.
"""

from __future__ import annotations

import dataclasses
import itertools
import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from tosscatch._validate import Array
from tosscatch.bodies import (
    DiscAerodynamics,
    Dough,
    DoughState,
    DoughTrajectory,
    ShapeLaw,
    simulate_flight,
)
from tosscatch.bodies.flight import AirWrench, flight_step_unchecked
from tosscatch.control.catch import (
    CatchGains,
    CatchReference,
    catch_torque_unchecked,
    velocity_limit_weights,
)
from tosscatch.estimation import CovarianceForecast, FlightEstimator, PosePrediction
from tosscatch.grasp import hand_clearance
from tosscatch.planning import (
    Approach,
    CatchPlan,
    CatchProblem,
    FlightPrediction,
    ToolState,
    Workspace,
    plan_catch,
)
from tosscatch.planning.catch.joint_window import JointReach, joint_windows
from tosscatch.planning.catch.problem import ReachWindow
from tosscatch.robots import (
    DynamicsTerms,
    Robot,
    dynamic_manipulability,
    dynamic_manipulability_gradient,
)
from tosscatch.scenarios.pizza.config import (
    AeroParams,
    CameraParams,
    CatchParams,
    DoughParams,
    PizzaConfig,
    ReleaseParams,
    make_dough,
)
from tosscatch.scenarios.pizza.landing import Landing, LandingProfile, normal_std
from tosscatch.scenarios.pizza.samples import fingers_in_tool
from tosscatch.scenarios.pizza.separation import DEPTH, DEPTH_NO_LANDING, SeparationBrake
from tosscatch.scenarios.pizza.statuses import FlightStatus
from tosscatch.scenarios.pizza.toss import TossResult
from tosscatch.sim.arm import step_euler, step_rk4
from tosscatch.sim.camera import Camera
from tosscatch.sim.profiling import SectionClock

logger = logging.getLogger(__name__)

__all__ = [
    "ArmSamples",
    "EstimateLog",
    "FlightResult",
    "FlightSetup",
    "PlanCounts",
    "ReplanLog",
    "flight_phase",
    "hand_touches",
    "reach_ball",
]

ProgressFn = Callable[[float, str], None]

_BLOCK = 8  # camera periods of true flight integrated per simulate_flight call


@dataclass(frozen=True)
class FlightSetup:
    """What the flight phase reads of a validated :class:`PizzaConfig`."""

    gravity: float  # [m/s^2]
    l_h: float  # [m] the catch point is l_h below the dough along its normal
    seed: int  # of the camera noise
    dough: DoughParams
    aero: AeroParams
    release: ReleaseParams
    camera: CameraParams
    catch: CatchParams
    brake_margin: float | None = None  # [-] a planned toss's brake after the release (None: none)

    @staticmethod
    def of(config: PizzaConfig) -> FlightSetup:
        """The flight's keys of ``config``."""
        c = config
        brake = c.toss.brake_margin if c.toss.mode == "planned" else None
        return FlightSetup(
            c.gravity, c.l_h, c.seed, c.dough, c.aero, c.release, c.camera, c.catch, brake
        )


@dataclass(frozen=True)
class ArmSamples:
    """The arm at every control tick from the release to t_f (the last sample at t_f).

    Attributes:
        t: scenario time (N,) [s]. q, qdot: joints (N, n) [rad, rad/s].
        T_tool: tool poses (N, 4, 4), world. T_ref: the plan's reference poses (N, 4, 4).
        tau: joint torques held from each tick on (N, n) [N m].
        w: dynamic manipulability (N,) [-]. V_tool: tool body twists ``[v; w]`` (N, 6).
    """

    t: Array
    q: Array
    qdot: Array
    T_tool: Array
    T_ref: Array
    tau: Array
    w: Array
    V_tool: Array


@dataclass(frozen=True)
class PlanCounts:
    """How often the catch was planned and from how many camera frames."""

    plans: int = 0
    replans: int = 0
    replans_skipped: int = 0  # the catch point moved less than catch.replan_tolerance
    replan_failures: int = 0
    plan_statuses: dict[str, int] = field(default_factory=dict)
    newton: tuple[int, ...] = ()  # rotation Newton iterations of every (re)plan
    camera_frames: int = 0
    camera_frames_accepted: int = 0


@dataclass(frozen=True)
class EstimateLog:
    """The flight estimator's position after each camera frame, beside the truth.

    Attributes:
        t: frame times (F,) [s].
        p_error_world: estimated minus true dough position (F, 3) [m], world axes.
        sigma_p_world: the estimator's standard deviation of each position axis (F, 3) [m]
            (square roots of its covariance's diagonal): a consistent estimator keeps the
            error inside +-3 sigma on all but a few frames.
        accepted: whether the frame passed the estimator's gate (F,).
    """

    t: Array
    p_error_world: Array
    sigma_p_world: Array
    accepted: Array


@dataclass(frozen=True)
class ReplanLog:
    """Every replan decision: the camera frames at which the flight would replan.

    A replan is skipped when the catch point moved less than ``catch.replan_tolerance``
    from the current plan's (``_FlightLoop._catch_points`` says how far).

    Attributes:
        t: frame times (D,) [s]. t_f: the committed catch time at each (D,) [s].
        c_new, n_new: the newest prediction's catch point [m] and normal at t_f (D, 3), world.
        c_plan, n_plan: the current plan's flight's, at the same instant (D, 3), world.
        moved: how far the catch point moved, ``|dc| + r_f |dn|`` (D,) [m].
        skipped: whether the replan was skipped (D,).
        finger_radius: ``r_f``, the fingertips' radius about the tool's z-axis [m].
    """

    t: Array
    t_f: Array
    c_new: Array
    n_new: Array
    c_plan: Array
    n_plan: Array
    moved: Array
    skipped: Array
    finger_radius: float


@dataclass(frozen=True)
class FlightResult:
    """Outcome of :func:`flight_phase`.

    Attributes:
        status: ``"reached_t_f"`` or why the flight ended earlier (module docstring).
        reason: a sentence (empty when t_f was reached).
        t_release: the release time [s]. t_f: the contact [s]: the plan's catch time, or the
            first touch: before it (matched mode), or with the landing after it (NaN without
            a plan).
        arm: the arm's samples (empty before the first tick).
        dough_true: the true dough at the arm's sample instants (one type for every dough
            trajectory, :class:`~tosscatch.bodies.DoughTrajectory`).
        truth_at_t_f: the true dough at t_f (None when t_f was not reached).
        counts: planning and sensing counters.
        first_plan: the plan made at the release (None when none was admissible).
        first_plan_time: the scenario time [s] of its ``t = 0`` (the release, or the end of
            the separation brake; NaN without a plan).
        plan, prediction: the last plan and the flight prediction it was made on.
        dough: the flying dough (its shape law starts at the release).
        aero: the true air model (None in a vacuum).
        aero_estimate: the estimator's ``(mean (3,), covariance (3, 3))`` of
            ``c_d0, c_d90, c_l_alpha`` (None in a vacuum).
        steps_per_frame: control periods per camera frame.
        estimates: the estimator's position error and its standard deviation at every
            camera frame (None when there was no frame).
        separation: the hand's brake before the first plan (:mod:`.separation`; None in
            ``stop`` mode or after the paper's toss).
        approach_collides: the first plan when its approach check failed at every admissible
            t_f (the run then planned without it; None when the check held or was off).
        pose_at_t_f: the estimator's prediction of the dough at the last plan's catch time,
            made when that plan was, with its covariances (None without a plan).
        t_matched: the last plan's catch time [s], where the hand is matched (``t_f``
            without a landing or an earlier touch; NaN without a plan). plan_time: the last
            plan's ``t = 0`` [s].
        landing: the landing as it ended (None when off or not reached).
        replans: every replan decision (:class:`ReplanLog`; None when there was none).
        torque_binds: the first plan's window from the joints had no catch time within
            ``catch.reach_torque_usage`` of the torque limits, so it was planned in the
            window without the torque edge (the executed limits judge).
    """

    status: FlightStatus
    reason: str
    t_release: float
    t_f: float
    arm: ArmSamples
    dough_true: DoughTrajectory
    truth_at_t_f: DoughState | None
    counts: PlanCounts
    first_plan: CatchPlan | None
    first_plan_time: float
    plan: CatchPlan | None
    prediction: FlightPrediction | None
    dough: Dough
    aero: DiscAerodynamics | None
    aero_estimate: tuple[Array, Array] | None
    steps_per_frame: int
    estimates: EstimateLog | None = None
    separation: SeparationBrake | None = None
    approach_collides: CatchPlan | None = None
    pose_at_t_f: PosePrediction | None = None
    t_matched: float = math.nan
    plan_time: float = math.nan
    landing: Landing | None = None
    replans: ReplanLog | None = None
    torque_binds: bool = False

    @property
    def shape(self) -> ShapeLaw:
        """The flying dough's shape law."""
        shape = self.dough.shape
        assert shape is not None  # Dough.__post_init__ always resolves its shape law
        return shape


def hand_touches(
    T_tool: Array, fingers_tool: Array, dough: DoughState, radius: float, thickness: float
) -> bool:
    """Whether the hand touches the dough: a fingertip (``fingers_tool`` (k, 3) [m], tool
    frame) or the palm (the tool origin) at the tool pose ``T_tool`` (4, 4), world, at a gap
    <= 0 against the disc of ``radius`` and ``thickness`` [m] at the dough's pose
    (:func:`~tosscatch.grasp.hand_clearance`)."""
    T = T_tool
    points = np.vstack((T[:3, 3] + fingers_tool @ T[:3, :3].T, T[:3, 3]))
    T_dough = np.eye(4)
    T_dough[:3, :3], T_dough[:3, 3] = dough.R, dough.p
    gap = hand_clearance(
        T_dough[None], np.array([radius]), np.array([thickness]), points[None]
    ).minimum
    return bool(gap <= 0.0)


def reach_ball(robot: Robot, fraction: float) -> tuple[Array, float]:
    """Centre (3,) [m] and radius [m] of the ball the catch point must lie in.

    With the tool z-axis near vertical at the catch (it is along the dough's normal), the
    wrist centre is ``l3`` below the tool origin, and the wrist can be at most ``l1 + l2``
    from the shoulder. The ball is therefore centred ``l3`` above the shoulder, with radius
    ``fraction (l1 + l2)``: ``fraction < 1`` keeps the elbow away from its stretched-out
    singularity (at 0.9 the elbow is still bent by about 50 degrees).
    """
    p = robot.params
    if all(key in p for key in ("l0y", "l0z", "l1", "l2", "l3")):  # RoDyMan's screws
        centre = np.array([0.0, -p["l0y"], p["l0z"] + p["l3"]])
        return centre, float(fraction * (p["l1"] + p["l2"]))
    return _reach_ball_of_chain(robot, fraction)


def _reach_ball_of_chain(robot: Robot, fraction: float) -> tuple[Array, float]:
    """The same ball for any serial arm, from its joint origins at the home configuration.

    The shoulder is the second joint's origin (where the first two axes meet or nearly, as
    on the Panda, the UR5 and Talos' arm), the wrist the last joint's; ``l1 + l2`` is read
    as the length of the chain of joint origins from shoulder to wrist (an upper bound of
    the shoulder-wrist distance), ``l3`` as the wrist-to-tool distance.
    """
    q = robot.home_configuration
    origins = robot.joint_origins_world(q)  # (n + 2, 3): base, joints 1..n, tool
    first = min(2, robot.n)
    shoulder, wrist, tool = origins[first], origins[robot.n], origins[-1]
    chain = origins[first : robot.n + 1]
    l12 = float(np.sum(np.linalg.norm(np.diff(chain, axis=0), axis=1)))
    l3 = float(np.linalg.norm(tool - wrist))
    return shoulder + np.array([0.0, 0.0, l3]), fraction * l12


def flight_phase(
    setup: FlightSetup,
    robot: Robot,
    toss: TossResult,
    clock: SectionClock,
    progress: ProgressFn,
    expected: float,
) -> FlightResult:
    """Fly, sense, replan and control from the release to t_f (module docstring).

    Args:
        setup: the flight's keys of a validated configuration.
        robot: the arm.
        toss: a toss that released the dough (``toss.release`` is not None).
        clock: wall-clock accounting by section.
        progress: called as ``progress(fraction, note)``.
        expected: the expected simulated time of the whole run [s] (for ``progress``).
    """
    loop = _FlightLoop(setup, robot, toss, clock, progress, expected)
    try:
        loop.run()
    except _Blowup as err:
        loop.status, loop.reason = "non_finite", str(err)
    return loop.result()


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


def _reference(plan: CatchPlan, t_plan: float) -> CatchReference:
    """The plan's sample at plan time ``t_plan`` as a controller reference."""
    s = plan.sample(t_plan)
    return CatchReference(s.T_world_tool, s.V_body, s.dV_body)


class _Blowup(Exception):
    """Internal: the true flight became non-finite."""


class _FlightLoop:
    """State and loop of the flight phase (one instance per run)."""

    def __init__(
        self,
        setup: FlightSetup,
        robot: Robot,
        toss: TossResult,
        clock: SectionClock,
        report: ProgressFn,
        expected: float,
    ) -> None:
        cc, cam = setup.catch, setup.camera
        self.config, self.robot, self.toss, self.clock = setup, robot, toss, clock
        self.report, self.expected = report, expected
        assert toss.release is not None  # the pipeline runs this phase after a release only
        self.release: DoughState = toss.release
        self.status: FlightStatus = "reached_t_f"
        self.reason = ""
        self.t_f = math.nan
        self.counts: dict[str, int] = dict.fromkeys(
            ("plans", "replans", "replans_skipped", "replan_failures", "frames", "accepted"), 0
        )
        self.newton: list[int] = []
        self.plan_statuses: dict[str, int] = {}
        self.truth_at_t_f: DoughState | None = None
        self.t_r = float(self.release.t)
        self.dt = 1.0 / cc.control_rate
        self.steps_per_frame = max(1, round(cc.control_rate / cam.rate))
        self.gradient_steps = max(1, round(cc.gradient_period * cc.control_rate))
        self.gains = CatchGains(cc.k_R, cc.k_p, cc.k_d, cc.k_n, cc.k_v).validate()
        # the self-motion's target: at rest (the paper's), or the limit-weighted velocity
        self.joint_weights = (
            velocity_limit_weights(robot.velocity_limits)
            if cc.self_motion == "limit_weighted"
            else None
        )
        self.dough = make_dough(setup.dough, stretch_start=self.t_r)
        shape = self.dough.shape
        assert shape is not None  # Dough.__post_init__ always resolves its shape law
        self.shape: ShapeLaw = shape
        rng = np.random.default_rng(setup.seed)
        self.camera = Camera(
            cam.rate,
            cam.sigma_p if cam.noise else 0.0,
            math.radians(cam.sigma_deg) if cam.noise else 0.0,
            rng,
        )
        self.sigma_radius = cam.sigma_radius if cam.noise else 0.0
        air = setup.aero
        self.aero = air.model() if air.enabled else None
        # the air's wrench as data, for the compiled flight (callable as aero_wrench's closure)
        self.wrench = None if self.aero is None else AirWrench(self.aero, self.shape)
        self.estimator = FlightEstimator(
            self.dough,
            gravity=setup.gravity,
            sigma_p=cam.sigma_p,
            sigma_theta=math.radians(cam.sigma_deg),
            sigma_radius=cam.sigma_radius,
            aero=self.aero,
            aero_coefficient_std=(
                None if self.aero is None else air.coefficient_std * np.abs(self.aero.coefficients)
            ),
        )
        # the dough is held until the release: its state is the hand's, known to the arm
        self.estimator.start(self.release, setup.release.covariance())
        self.reach_centre, self.reach = reach_ball(robot, cc.reach_fraction)
        self._truth_states: list[DoughState] = [self.release]
        self._estimates: list[tuple[float, ...]] = []  # t, error (3), sigma (3), accepted
        n_max = math.ceil(cc.max_flight_time * cc.control_rate) + 2
        self.log = _Log(n_max, robot.n)
        self.flight: dict[str, list[Array | float]] = {k: [] for k in ("t", "p", "v", "R", "omega")}
        self.plan: CatchPlan | None = None
        self.first_plan: CatchPlan | None = None  # the plan made at the release
        self.first_plan_time = math.nan  # [s] its t = 0 on the scenario clock
        self.plan_t0 = self.t_r
        self.prediction: FlightPrediction | None = None
        self._pose: PosePrediction | None = None  # the estimator's, behind the last prediction
        self.pose_at_t_f: PosePrediction | None = None
        self.V_tool: list[Array] = []  # tool body twists [v; w] at the logged samples
        self.brake: SeparationBrake | None = None  # the hand's separation before the first plan
        self.approach_collides: CatchPlan | None = None  # the first plan's failed approach check
        speed, ramp = cc.landing_speed, cc.landing_ramp
        assert speed is not None and ramp is not None  # PizzaConfig.validate: the arm's
        self.profile = (
            LandingProfile(cc.landing_gap, speed, ramp)
            if cc.mode == "matched" and cc.landing == "on"
            else None
        )
        self.landing: Landing | None = None
        self.t_matched = math.nan
        self.landing_room = math.nan  # [s] the catch window's hold at the first plan's t_f
        self._joints: JointReach | None = None  # the window's reach, when from the joints
        self.torque_binds = False  # the torques left no catch time (the pose window was used)
        self.fingers_tool = fingers_in_tool(toss)
        # [m] the fingertips' radius about the tool's z-axis (the replan tolerance's lever arm)
        self.finger_radius = float(np.max(np.linalg.norm(self.fingers_tool[:, :2], axis=1)))
        self._replan_rows: list[tuple[float, ...]] = []  # ReplanLog's, one per replan decision
        # the first touch ends the flight from the separation brake's end (set in run)
        self.watch_touch = cc.mode == "matched"
        self.touch_from = self.t_r

    # -- planning ----------------------------------------------------------------------

    def _prediction(self, t_now: float, t_catch: float) -> FlightPrediction:
        """The planner's flight: osculating the estimator's prediction at ``t_catch`` [s].

        The closed form (a rigid disc, ballistic and torque-free) passes through the
        estimator's predicted state at ``t_catch`` (with the modelled air forces), with the
        inertia frozen at its value there (:meth:`FlightPrediction.rebased`); its ``t = 0``
        is ``t_now``.
        """
        pred = self.estimator.predict(t_catch)
        self._pose = pred
        a, c = self.dough.principal_inertia(t_catch)
        at_catch = FlightPrediction(pred.p, pred.v, pred.R, pred.omega, self.config.gravity, a, c)
        return at_catch.rebased(t_now - t_catch)

    def _first_plan(self, t_now: float, tool: ToolState) -> tuple[CatchPlan, FlightPrediction]:
        """The plan at the release, osculating the flight at its own catch time.

        When no admissible t_f keeps the approach margin, the hand is kept below the lower
        face (margin 0), else the plan is made without the check; the executed clearance
        against the true flight judges the approach (catch phase).
        """
        cc = self.config.catch
        prediction = self._prediction(t_now, t_now)
        ball = cc.reach == "ball"
        gap = 0.0 if self.profile is None else self.profile.gap  # the landing's, below
        problem = CatchProblem(
            tool=tool, flight=prediction, alpha=cc.alpha, beta=1.0 - cc.alpha,
            l_h=self.config.l_h + gap, workspace=Workspace(self.reach_centre, self.reach) if ball
            else None, t_max=cc.max_flight_time, mode="stop" if cc.mode == "stop" else "matched",
            approach=None if cc.mode == "stop" else self._approach(),
        )  # fmt: skip
        if not ball:  # the window from the joints, on this prediction (kept while osculating)
            t0 = self.clock.now()
            problem = self._joint_window(t_now, prediction, problem)
            self.clock.add("planning", t0)
        plan, problem = self._plan_relaxing(problem)
        osculated_at = 0.0  # [s] after t_now: where the plan's prediction osculates
        for _ in range(3):  # osculate at the plan's own catch time, until it settles
            if not plan.ok:
                break
            osculated_at = float(plan.t_f)
            prediction = self._prediction(t_now, t_now + osculated_at)
            plan_c, problem = self._plan_relaxing(dataclasses.replace(problem, flight=prediction))
            settled = plan_c.ok and abs(float(plan_c.t_f) - osculated_at) < 1e-4
            plan = plan_c
            if settled:
                break
        if plan.ok and abs(float(plan.t_f) - osculated_at) >= 1e-4:
            # Not settled (the catch time hops between two ripples of J(T)): the last plan's
            # prediction osculates at the other ripple's time, mm off at its own catch time.
            # Keep its catch time, on the prediction osculated there (the replans' target).
            prediction = self._prediction(t_now, t_now + float(plan.t_f))
            fixed = plan.replan(prediction, tool, elapsed=0.0, t_f_mode="fixed")
            if fixed.ok:
                plan = fixed
        if plan.ok and self._joints is not None:
            self.landing_room = self._joints.hold_at(float(plan.t_f))
        return plan, prediction

    def _joint_window(
        self, t_now: float, prediction: FlightPrediction, problem: CatchProblem
    ) -> CatchProblem:
        """``problem`` with the catch window from the joints: the first of the landing's holds
        (:meth:`_landing_holds`) whose window is not empty; when the torque edge empties every
        hold's window, the first window without it (``torque_binds``: the executed limits
        judge); with no pose window either, the reach ball (as a colliding approach)."""
        cc = self.config.catch
        joints = JointReach(
            cc.reach_sigma_min, cc.reach_velocity_usage, torque_usage_max=cc.reach_torque_usage
        )
        pose: tuple[JointReach, ReachWindow] | None = None
        for hold in self._landing_holds(t_now, prediction):  # the first with a window
            held = dataclasses.replace(joints, hold=hold)
            w = joint_windows(self.robot, problem, self.toss.q_release, held)
            if w.window.intervals:
                self._joints = held
                return dataclasses.replace(problem, reach=w.window)
            if pose is None and w.pose.intervals:
                pose = (held, w.pose)
        if pose is not None:
            logger.info("the torque limits leave no catch time; planning in the pose window")
            self.torque_binds = True
            self._joints = pose[0]
            return dataclasses.replace(problem, reach=pose[1])
        logger.info("no catch time is reachable from the joints; planning in the ball")
        return dataclasses.replace(problem, workspace=Workspace(self.reach_centre, self.reach))

    def _landing_holds(
        self, t_now: float, prediction: FlightPrediction
    ) -> list[float | Callable[[float], float]]:
        """The joint window's holds (``JointReach.hold``) to try in turn: none without a
        landing; else the landing closing its gap plus ``catch.landing_hold_sigma`` standard
        deviations of the estimate along the normal at the catch time ``T`` (plan clock,
        ``t_now + T``; the covariance forecast over the camera frames fused by then and
        propagated to ``T``), then its expected duration (the estimate exact)."""
        profile, k = self.profile, self.config.catch.landing_hold_sigma
        if profile is None:
            return [0.0]
        expected = profile.expected_duration()
        if k <= 0.0:
            return [expected]
        period, t0 = self.steps_per_frame * self.dt, self.estimator.t
        frames = (self.t_r + period * m for m in itertools.count())  # the camera's instants
        forecast = CovarianceForecast(self.estimator, (t for t in frames if t >= t0))

        def hold(T: float) -> float:
            t = t_now + T
            last = forecast.through(t)  # the frames fused by t (the first comes at t_r)
            assert last is not None
            h, P = t - last[0], last[1]  # [s] from the last frame fused by t
            Pp = P[:3, :3] + h * (P[:3, 3:] + P[3:, :3]) + h * h * P[3:, 3:]
            return profile.time_to(profile.gap + k * normal_std(Pp, prediction.normal(T)))

        return [hold, expected]

    def _plan_relaxing(self, problem: CatchProblem) -> tuple[CatchPlan, CatchProblem]:
        """:func:`plan_catch`, relaxing a colliding approach to margin 0, then to no check."""
        plan = plan_catch(problem)
        while plan.status == "approach_collides" and problem.approach is not None:
            if self.approach_collides is None:
                self.approach_collides = plan
            a = problem.approach
            relaxed = dataclasses.replace(a, margin=0.0) if a.margin > 0.0 else None
            problem = dataclasses.replace(problem, approach=relaxed)
            plan = plan_catch(problem)
        return plan, problem

    def _make_plan(
        self,
        t_now: float,
        tool: ToolState,
        from_plan: bool = False,
        prediction: FlightPrediction | None = None,
    ) -> bool:
        """(Re)plan from the estimate at ``t_now``; False (status set) when the flight must end.

        The first plan must succeed. A replan that fails (no admissible time, unreachable,
        solver failure, e.g. from a poor early estimate) keeps the previous plan and is
        counted; the final evaluation against the true dough judges the catch.
        ``from_plan``: ``tool`` is the current plan's own state (its spin about z already
        follows the choice below, and keeping it exact makes the warm start exact).
        ``prediction``: a replan's flight, made at ``t_now`` for the committed catch time.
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
            plan, prediction = self._first_plan(t_now, tool)
        else:
            assert prediction is not None  # made by _frame for the replan decision
            plan = self._with_sigma_margin(prediction, t_now).replan(
                prediction, tool, elapsed=t_now - self.plan_t0,
                t_f_mode=self.config.catch.replan_t_f,
            )  # fmt: skip
        self.clock.add("planning", t_start)
        self.newton.append(int(plan.iterations.get("rotation_newton", 0)))
        self.plan_statuses[plan.status] = self.plan_statuses.get(plan.status, 0) + 1
        if not plan.ok:
            if self.plan is not None:
                self.counts["replan_failures"] += 1
                logger.info(
                    "replan at t = %.4f s failed (%s); keeping the plan", t_now, plan.status
                )
                return True
            self.status = "unreachable" if plan.status == "unreachable" else "no_catch"
            self.reason = (
                f"no admissible catch plan at the release (t = {t_now:.4f} s): planner status "
                f"{plan.status!r}"
            )
            if plan.status == "unreachable" and self.config.catch.reach == "ball":
                self.reason += (
                    f"; the dough never comes within {self.reach:.3f} m of the point "
                    f"{np.round(self.reach_centre, 3).tolist()} m (l3 above the shoulder), the "
                    "reachable ball of the wrist"
                )
            return False
        if self.plan is not None:
            self.counts["replans"] += 1
        else:
            self.first_plan, self.first_plan_time = plan, t_now
        self.plan, self.plan_t0, self.prediction = plan, t_now, prediction
        self.pose_at_t_f = self._pose
        self.counts["plans"] += 1
        self.t_f = t_now + float(plan.t_f)
        return True

    def _with_sigma_margin(self, prediction: FlightPrediction, t_now: float) -> CatchPlan:
        """The current plan to replan from, its approach margin ``catch.approach_margin`` plus
        ``catch.approach_margin_sigma`` standard deviations of the estimate along the normal
        at the catch time (the prediction just made): the plan keeps its margin against the
        estimate, the catch is judged against the true dough. Unchanged without a check, with
        a check relaxed to margin 0 (:meth:`_plan_relaxing`) or at 0 standard deviations."""
        cc, plan, pose = self.config.catch, self.plan, self._pose
        assert plan is not None
        a = plan.problem.approach
        if cc.approach_margin_sigma <= 0.0 or a is None or a.margin <= 0.0 or pose is None:
            return plan
        sigma = normal_std(pose.cov_p, prediction.normal(self.t_f - t_now))
        a = dataclasses.replace(a, margin=cc.approach_margin + cc.approach_margin_sigma * sigma)
        return dataclasses.replace(plan, problem=dataclasses.replace(plan.problem, approach=a))

    def _approach(self) -> Approach:
        """The hand and the disc of the planner's approach check (matched mode; the paper's
        ``stop`` mode has none), :mod:`tosscatch.planning.catch.approach`.

        The disc is the largest it becomes over ``catch.max_flight_time`` (the shape law
        stretches it in flight), so the check on the plan is not weaker than the one on the
        executed trajectory against the true disc.
        """
        cc = self.config.catch
        times = self.t_r + np.linspace(0.0, cc.max_flight_time, 41)
        return Approach(
            fingertips_tool=fingers_in_tool(self.toss),
            palm_radius=cc.palm_radius,
            dough_radius=float(np.max(self.shape.radius(times))),
            dough_thickness=float(np.max(self.shape.thickness(times))),
            margin=cc.approach_margin,
            contact_window=cc.contact_window,
        )

    def _truth(self, m: int) -> DoughState:
        """The true dough state at the ``m``-th camera instant ``t_r + m / rate``.

        Integrated by RKMK4 (:func:`tosscatch.bodies.simulate_flight`, its compiled loop) with
        one step per camera period, in blocks of ``_BLOCK`` periods, with the air's wrench
        (``self.wrench``, an :class:`~tosscatch.bodies.flight.AirWrench`) when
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

    def _release_tool(self) -> ToolState:
        """The tool's state at the release, as the first plan's initial condition.

        The acceleration is the change of the tool's body twist over the last toss period
        (the dough is still held, so this is the motion the toss produced).
        """
        robot, toss = self.robot, self.toss
        q, qd = toss.q_release, toss.qdot_release
        d = robot.dynamics_terms(q, qd)
        V = d.J_body @ qd
        if len(toss.t) >= 2:
            V_prev = robot.body_jacobian(toss.q[-2]) @ toss.qdot[-2]
            Vdot = (V - V_prev) / float(toss.t[-1] - toss.t[-2])
        else:
            Vdot = np.zeros(6)
        self._tool_now = (d.g_st, V, Vdot)
        return ToolState.from_body_twist(d.g_st, V, Vdot)

    def _frame(self, t: float, truth: DoughState, fused: int) -> tuple[int, bool]:
        """One camera frame: measure, estimate, maybe replan; ``(fused, go on)``."""
        cc, clock = self.config.catch, self.clock
        t0 = clock.now()
        meas = self.camera.measure_unchecked(t, truth.p, truth.R)
        radius = float(self.shape.radius(t)) + self.camera.noise(self.sigma_radius)
        result = self.estimator.update(t, meas.p, meas.R, radius)
        self.counts["frames"] += 1
        self.counts["accepted"] += int(result.accepted)
        if self.estimator.initialized:
            sigma = np.sqrt(np.diag(self.estimator.covariance)[:3])
            self._estimates.append(
                (t, *(self.estimator.state.p - truth.p), *sigma, result.accepted)
            )
        clock.add("sensing", t0)
        # frames fused since the track (re)started
        if result.reason in ("initialized", "reinitialized"):
            fused = 1
        elif result.accepted:
            fused += 1
        if self.landing is not None and result.accepted:  # follow the newest estimate
            self.landing = dataclasses.replace(
                self.landing, prediction=self._prediction(t, t), t_prediction=t
            )
        replan = cc.replan and result.accepted and fused >= cc.min_frames and t >= self.plan_t0
        if not replan or self.t_f - t <= cc.replan_cutoff:
            return fused, True
        t0 = clock.now()
        prediction = self._prediction(t, self.t_f)
        row = self._catch_points(t, prediction)
        skip = row[-1] < cc.replan_tolerance
        self._replan_rows.append((*row, skip))
        clock.add("planning", t0)
        if skip:  # the plan's catch point is still within the tolerance of the newest one
            self.counts["replans_skipped"] += 1
            return fused, True
        from_plan = cc.replan_from == "plan"
        if from_plan:
            assert self.plan is not None  # the first plan exists before the first frame
            ps = self.plan.sample(t - self.plan_t0)
            tool = ToolState.from_body_twist(ps.T_world_tool, ps.V_body, ps.dV_body)
        else:
            tool = ToolState.from_body_twist(*self._tool_now)
        return fused, self._make_plan(t, tool, from_plan, prediction)

    def _catch_points(self, t: float, prediction: FlightPrediction) -> tuple[float, ...]:
        """A row of :class:`ReplanLog` at the frame ``t``: the committed catch time, the catch
        point and normal of ``prediction`` and of the current plan's flight there, and how far
        [m] the catch point moved between them (the last entry).

        The catch point is the planner's target, ``l_h`` (plus the landing's gap) below the
        dough along its normal ``n``; the distance is ``|dc| + r_f |dn|`` with ``r_f`` the
        fingertips' radius about the tool's z-axis: a bound on how far a point of the disc at
        the fingertips' radius moved (the spin about the normal is left to the controller).
        """
        assert self.plan is not None and self.prediction is not None
        depth = self.config.l_h + (0.0 if self.profile is None else self.profile.gap)
        now, ref = self.t_f - t, self.t_f - self.plan_t0  # the same instant on both clocks
        n_new, n_ref = prediction.normal(now), self.prediction.normal(ref)
        c_new = prediction.p(now) - depth * n_new
        c_ref = self.prediction.p(ref) - depth * n_ref
        moved = float(
            np.linalg.norm(c_new - c_ref) + self.finger_radius * np.linalg.norm(n_new - n_ref)
        )
        return (t, self.t_f, *c_new, *n_new, *c_ref, *n_ref, moved)

    def _dynamics_at(self, q: Array, qd: Array) -> DynamicsTerms:
        """The arm's dynamics terms at ``(q, qd)`` (the tick's control and touch read them)."""
        t0 = self.clock.now()
        d = self.robot.dynamics_terms_unchecked(q, qd)
        self.clock.add("dynamics", t0)
        return d

    def _control(
        self, k: int, t: float, q: Array, qd: Array, grad: Array, d: DynamicsTerms
    ) -> tuple[Array, Array]:
        """One control period's torque ``(tau, grad)`` from the dynamics ``d`` at ``(q, qd)``,
        logged with the state at ``t``."""
        robot, clock = self.robot, self.clock
        assert self.plan is not None
        t0 = clock.now()
        ref = self._reference(t)
        t0 = clock.add("planning", t0)
        if k % self.gradient_steps == 0:
            w_now = dynamic_manipulability(robot, q)
            if w_now > 0.0:
                grad = dynamic_manipulability_gradient(robot, q) / w_now
        cmd = catch_torque_unchecked(d, qd, ref, self.gains, grad, self.joint_weights)
        clock.add("control", t0)
        if not np.all(np.isfinite(cmd.tau)):
            return cmd.tau, grad
        self._tool_now = (d.g_st, cmd.V_body, cmd.a_des_body)
        self._dynamics = d
        self.log.add(t, q, qd, d.g_st, ref.T_world_ref, cmd.tau, cmd.manipulability)
        self.V_tool.append(cmd.V_body)
        return cmd.tau, grad

    def _reference(self, t: float) -> CatchReference:
        """The controller's reference at ``t``: the brake, the plan or the landing."""
        assert self.plan is not None
        if self.brake is not None and t < self.plan_t0:
            return self.brake.reference(t)
        if self.landing is not None:
            return self.landing.reference(t)
        return _reference(self.plan, t - self.plan_t0)

    def _start_landing(self) -> None:
        """The landing from the plan's end (:mod:`.landing`), at the plan's catch time."""
        assert self.plan is not None and self.prediction is not None and self.profile
        end = self.plan.sample(self.t_f - self.plan_t0)
        pose = self.pose_at_t_f
        n = self.prediction.normal(self.t_f - self.plan_t0)
        sigma = 0.0 if pose is None else normal_std(pose.cov_p, n)
        self.t_matched = self.t_f
        self.landing = Landing.start(
            self.prediction,
            self.plan_t0,
            end.T_world_tool,
            self.t_f,
            self.profile,
            sigma,
            self.landing_room,
        )

    def _ended_by_touch(
        self, t: float, q: Array, qd: Array, tau: Array, T_tool: Array, dough: DoughState
    ) -> bool:
        """Whether the flight ends at ``t``: the first touch after the separation brake (the
        contact, logged; before the plan's catch time it keeps that as ``t_matched``), or the
        landing's timeout (status ``"no_touch"``). ``matched`` mode only: Satici's ``stop``
        catch waits at rest for the dough and ends at t_f."""
        if self.landing is None and not (self.watch_touch and t > self.touch_from):
            return False
        size = float(self.shape.radius(t)), float(self.shape.thickness(t))
        if hand_touches(T_tool, self.fingers_tool, dough, *size):
            if self.landing is None:  # before the hand is matched
                self.t_matched = self.t_f
            self._finish_at(q, qd, tau, t, dough)
            return True
        a = self.landing
        if a is None:
            return False
        if t - self.t_matched <= a.timeout:
            return False
        self.status, self.reason = (
            "no_touch",
            (
                f"the landing closed {1e3 * a.profile.gap:.2f} mm plus three standard deviations "
                f"of the estimate in {a.timeout:.3f} s without touching the dough"
            ),
        )
        return True

    def _step(self, q: Array, qd: Array, tau: Array, h: float) -> tuple[Array, Array]:
        """The arm over ``h`` seconds under the held torque ``tau``."""
        t0 = self.clock.now()
        if self.config.catch.integrator == "rk4":
            q, qd = step_rk4(self.robot, q, qd, tau, h)
        else:
            d = self._dynamics
            q, qd = step_euler(d.M, d.C, d.N, q, qd, tau, h)
        self.clock.add("dynamics", t0)
        return q, qd

    def run(self) -> None:
        """Fly, sense, replan and control until the catch time (or a failure)."""
        cc, dt, spf, g = self.config.catch, self.dt, self.steps_per_frame, self.config.gravity
        q = np.array(self.toss.q_release, dtype=float)
        qd = np.array(self.toss.qdot_release, dtype=float)
        tau = np.array(self.toss.tau[-1], dtype=float)
        tool, t_plan = self._release_tool(), self.t_r
        margin = self.config.brake_margin
        if margin is not None and cc.mode != "stop":  # keep the toss's brake until clear
            depth = DEPTH if cc.landing == "on" else DEPTH_NO_LANDING
            self.brake = SeparationBrake.of(
                tool, self._prediction(self.t_r, self.t_r), self.t_r, g, margin,
                cc.approach_margin, depth,
            )  # fmt: skip
            tool, t_plan = self.brake.end_state(), self.t_r + self.brake.duration
            self.touch_from = self.t_r + self.brake.duration  # as the catch's first touch
        if not self._make_plan(t_plan, tool):
            return
        grad = np.zeros(self.robot.n)
        fused, k = 0, 0
        t_limit = self.t_r + cc.max_flight_time
        while True:
            t = self.t_r + k * dt
            m, i = divmod(k, spf)
            truth = self._truth(m)
            if i == 0:  # camera frame, estimate, replan
                fused, go_on = self._frame(t, truth, fused)
                if not go_on:
                    return
            if t >= self.t_f - 1e-12 and self.landing is None:
                if self.profile is None:
                    break
                self._start_landing()
            # the true dough at this tick, integrated from the camera instant (a ballistic,
            # first-order pose between instants was 0.2 mm off at the rim): the touch is judged
            # on it and it is the sample the catch judges collisions on
            dough = self._truth_at(t, truth)
            dyn = self._dynamics_at(q, qd)
            if self._ended_by_touch(t, q, qd, tau, dyn.g_st, dough):
                return
            if t > t_limit:
                self.status = "timeout"
                self.reason = f"no catch within catch.max_flight_time = {cc.max_flight_time} s"
                return
            tau, grad = self._control(k, t, q, qd, grad, dyn)
            if not np.all(np.isfinite(tau)):
                self.status, self.reason = "non_finite", f"non-finite joint torque at t = {t:.4f} s"
                return
            self._log_dough(t, dough.p, dough.v, dough.R, dough.omega)
            h = dt if self.profile is not None else min(dt, self.t_f - t)
            q, qd = self._step(q, qd, tau, h)
            if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
                self.status, self.reason = "non_finite", f"the arm state blew up at t = {t:.4f} s"
                return
            k += 1
            if h < dt:  # the shortened last period ends exactly at t_f
                t = self.t_f
                break
            if k % 50 == 0:
                self.report(t / self.expected, "catch")
        self._finish_at(q, qd, tau, t, self._truth_at(t, self._truth(m)))

    def _truth_at(self, t: float, truth: DoughState) -> DoughState:
        """The true dough at ``t``, one RKMK4 step from the last camera instant."""
        if t - truth.t <= 1e-12:
            return truth
        t0 = self.clock.now()
        span = t - truth.t
        g = self.config.gravity
        final = flight_step_unchecked(self.dough, truth, span, self.wrench, g)
        if final is None:  # not finite: the checked call, which reports it
            final = simulate_flight(
                self.dough, truth, span, span, wrench=self.wrench, gravity=g
            ).final
        self.clock.add("flight", t0)
        return final

    def _finish_at(self, q: Array, qd: Array, tau: Array, t: float, dough: DoughState) -> None:
        """Log the final sample at ``t`` (= t_f): the arm and the true dough."""
        assert self.plan is not None
        self.t_f = t
        self.truth_at_t_f = dough
        if math.isnan(self.t_matched):
            self.t_matched = t
        T_tool = self.robot.fk(q)
        self._log_dough(t, dough.p, dough.v, dough.R, dough.omega)
        ref = self._reference(t)
        d = self.robot.dynamics_terms(q, qd)
        w = dynamic_manipulability(self.robot, q)
        self.log.add(t, q, qd, T_tool, ref.T_world_ref, tau, w)
        self.V_tool.append(d.J_body @ qd)

    def result(self) -> FlightResult:
        """The frozen result of the loop as it ended."""
        a = self.log.arrays()
        n = self.robot.n
        V_tool = np.array(self.V_tool) if self.V_tool else np.zeros((0, 6))
        f = self.flight
        dough_true = DoughTrajectory(
            t=np.array(f["t"], dtype=float),
            p=np.array(f["p"], dtype=float).reshape(-1, 3),
            v=np.array(f["v"], dtype=float).reshape(-1, 3),
            R=np.array(f["R"], dtype=float).reshape(-1, 3, 3),
            omega=np.array(f["omega"], dtype=float).reshape(-1, 3),
        )
        c = self.counts
        coefficients = self.estimator.aero_coefficients
        return FlightResult(
            status=self.status,
            reason=self.reason,
            t_release=self.t_r,
            t_f=self.t_f,
            arm=ArmSamples(
                a["t"],
                a["q"].reshape(-1, n),
                a["qdot"].reshape(-1, n),
                a["T_tool"],
                a["T_ref"],
                a["tau"].reshape(-1, n),
                a["w"],
                V_tool,
            ),
            dough_true=dough_true,
            truth_at_t_f=self.truth_at_t_f,
            counts=PlanCounts(
                plans=c["plans"],
                replans=c["replans"],
                replans_skipped=c["replans_skipped"],
                replan_failures=c["replan_failures"],
                plan_statuses=dict(self.plan_statuses),
                newton=tuple(self.newton),
                camera_frames=c["frames"],
                camera_frames_accepted=c["accepted"],
            ),
            first_plan=self.first_plan,
            first_plan_time=self.first_plan_time,
            plan=self.plan,
            prediction=self.prediction,
            dough=self.dough,
            aero=self.aero,
            aero_estimate=None if coefficients is None else (coefficients[0], coefficients[1]),
            steps_per_frame=self.steps_per_frame,
            estimates=self._estimate_log(),
            separation=self.brake,
            approach_collides=self.approach_collides,
            pose_at_t_f=self.pose_at_t_f,
            t_matched=self.t_matched,
            plan_time=self.plan_t0 if self.plan is not None else math.nan,
            landing=self.landing,
            replans=self._replan_log(),
            torque_binds=self.torque_binds,
        )

    def _replan_log(self) -> ReplanLog | None:
        if not self._replan_rows:
            return None
        rows = np.array(self._replan_rows, dtype=float)
        return ReplanLog(
            rows[:, 0], rows[:, 1], rows[:, 2:5], rows[:, 5:8], rows[:, 8:11], rows[:, 11:14],
            rows[:, 14], rows[:, 15].astype(bool), self.finger_radius,
        )  # fmt: skip

    def _estimate_log(self) -> EstimateLog | None:
        if not self._estimates:
            return None
        rows = np.array(self._estimates, dtype=float)
        return EstimateLog(rows[:, 0], rows[:, 1:4], rows[:, 4:7], rows[:, 7].astype(bool))

    def _log_dough(self, t: float, p: Array, v: Array, R: Array, omega: Array) -> None:
        self.flight["t"].append(t)
        self.flight["p"].append(p)
        self.flight["v"].append(v)
        self.flight["R"].append(R)
        self.flight["omega"].append(omega)
