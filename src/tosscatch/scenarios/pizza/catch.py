"""The catch phase of the pizza scenario: the tool at contact (t_f) and after the absorb.

At the contact ``t_f`` (the plan's catch time; with the landing, :mod:`.landing`, the
first touch after it; or a first touch before it; the plan's time then ``t_matched``) the
tool's actual pose is compared
with the true dough pose: the angle between the z-axes and the distance to the true catch
point ``p_d - l_h R_d e3`` (Satici Sec. V-B: the tool directly underneath the dough);
``status`` keeps its meaning, the geometric catch at t_f. The ``outcome`` (what the run's
headline reads) is ``"caught"`` only when the dough ends at rest on the hand: the tool within
``catch.position_tolerance`` / ``catch.angle_tolerance_deg`` at t_f (else ``"missed"``), the
hand's executed clearance below the true dough at least ``catch.approach_margin`` from the
end of the separation brake (:mod:`.separation`, the start window, where the hand only has
to stay out of the dough) until ``catch.contact_window`` before the contact (or, with the
landing, before the hand is matched) in ``matched`` mode, and a gentle touch if it comes
before the hand is matched (:class:`FirstTouch`: the first tick with a fingertip or the palm
at gap <= 0 against the true dough; the flight ends there, :mod:`.flight`): the touching
point at most ``catch.touch_speed_max`` relative to the dough's material point there, normal
and slip together, as slow as the landings' own touches that hold (else ``"collided"``, the
reason naming the speeds), the arm within its limits from the release to the contact (else
``"limits_exceeded"``), and the absorb
(:mod:`.absorb`) at rest within the friction cones and limits (else ``"not_held"``). In
``stop`` mode (Satici's) no absorb runs: the impact (:class:`Impact`) is reported and the
status is ``"impact_unresolved"`` (its outcome needs contact simulation). The result also
carries the numbers of the whole catch: manipulability and torques over the run, limit
usage, the planning counters, the cost of the paper's t_f and how far the air moved the
dough from the vacuum flight (``summary.json``'s ``"catch"``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tosscatch._validate import Array
from tosscatch.bodies import DoughState, predict
from tosscatch.control.catch import z_axis_angle
from tosscatch.grasp import Clearance, hand_clearance
from tosscatch.robots import LimitUsage, Robot, limit_usage
from tosscatch.robots.manipulability import dynamic_manipulability_along
from tosscatch.scenarios.pizza.absorb import AbsorbResult, absorb_plan_summary
from tosscatch.scenarios.pizza.config import PizzaConfig
from tosscatch.scenarios.pizza.flight import FlightResult
from tosscatch.scenarios.pizza.paper import PaperTimeCost, cost_at_paper_t_f
from tosscatch.scenarios.pizza.samples import AfterRelease, after_release, fingers_in_tool
from tosscatch.scenarios.pizza.statuses import CatchStatus
from tosscatch.scenarios.pizza.toss import TossResult

__all__ = [
    "AbsorbSummary",
    "AeroCoefficients",
    "CatchResult",
    "CatchSetup",
    "EstimateAtContact",
    "FirstTouch",
    "FlightVsVacuum",
    "HandClearance",
    "Impact",
    "LandingSummary",
    "Manipulability",
    "catch_phase",
]

_CONTACT_WINDOW = 0.02  # [s] before t_f: the approach to the intended contact, not a collision


@dataclass(frozen=True)
class CatchSetup:
    """What the catch phase reads of a validated :class:`PizzaConfig`."""

    gravity: float  # [m/s^2]
    l_h: float  # [m]
    position_tolerance: float  # [m]
    angle_tolerance_deg: float  # [deg]
    control_rate: float  # [Hz]
    mode: str = "matched"  # "matched" | "stop"
    approach_margin: float = 0.005  # [m]
    contact_window: float = _CONTACT_WINDOW  # [s]
    touch_speed_max: float = 0.0  # [m/s] a touch before matching slower than this lands

    @staticmethod
    def of(config: PizzaConfig) -> CatchSetup:
        """The catch's keys of ``config``."""
        k = config.catch
        return CatchSetup(
            config.gravity, config.l_h, k.position_tolerance, k.angle_tolerance_deg,
            k.control_rate, k.mode, k.approach_margin,
            k.contact_window if k.mode == "matched" else _CONTACT_WINDOW,  # stop: as before
            k.touch_speed_max,
        )  # fmt: skip


@dataclass(frozen=True)
class Manipulability:
    """The dynamic manipulability ``w = sqrt(det(J M^-1 (J M^-1)^T))`` (Satici Sec. VI) at the
    toss's start, its minimum and at t_f [kg^-6 m^-9]: the product of the singular values of
    ``J M^-1`` (joint torques [N m] to tool accelerations), whose three linear rows are in
    1/(kg m) and three angular rows in 1/(kg m^2); compare values as ratios (``end / start``).
    """

    start: float
    min: float
    end: float


@dataclass(frozen=True)
class HandClearance:
    """Fingertips and palm below the dough's lower face after the release.

    ``min_clearance_before_contact_m`` [m] from ``start_window_s`` after the release until
    ``window_before_t_f_s`` before t_f (None: never under the disc), at ``time_s`` [s] by
    ``point``; ``min_clearance_in_start_window_m`` [m]: the least within the start window (the
    separation brake, :mod:`.separation`: the fingertips leave the release on the lower face,
    so there the hand must only stay out of the dough; None without a brake, window 0);
    ``samples_inside_dough``: control ticks with some point inside, from the release until the
    contact window; ``fingertips_at_t_f_m`` [m]: about 0 by design.
    """

    min_clearance_before_contact_m: float | None
    time_s: float | None
    point: str | None
    samples_inside_dough: int
    fingertips_at_t_f_m: float | None
    window_before_t_f_s: float
    start_window_s: float = 0.0
    min_clearance_in_start_window_m: float | None = None


@dataclass(frozen=True)
class FirstTouch:
    """The first control tick at which the executed hand touches the true dough.

    Fingertips and palm against the true dough (:func:`~tosscatch.grasp.hand_clearance`), on
    every tick from the end of the separation brake (its start window, where the hand only
    has to stay out of the dough) to the end of the flight phase: the first with a gap <= 0.
    ``time`` [s] scenario clock; ``before_t_f`` [s]: how long before the hand is matched (the
    plan's catch time t_f; positive: the touch came first, judged by its speeds); ``normal_speed``
    [m/s]: the speed at which the touching point and the dough's material point there close
    along the dough's normal (positive: approaching); ``slip_speed`` [m/s]: their relative
    speed in the dough's plane; ``point``: which hand point (``"finger k"`` or ``"palm"``).
    """

    time: float
    before_t_f: float
    normal_speed: float
    slip_speed: float
    point: str

    @property
    def relative_speed(self) -> float:
        """[m/s] the touching point's speed relative to the dough's material point there."""
        return math.hypot(self.normal_speed, self.slip_speed)


@dataclass(frozen=True)
class LandingSummary:
    """The landing after t_f (:mod:`.landing`): ``gap`` [m] below the predicted lower face
    at t_f, closed at ``speed`` [m/s] after a ``ramp`` [s]; ``t_matched`` [s]: the plan's
    catch time; ``duration`` [s]: from it to the contact (the first touch);
    ``expected_duration`` [s]: the gap closed with an exact estimate; ``timeout`` [s]: the
    gap plus three standard deviations of the estimate along the normal closed; ``room``
    [s]: the catch window's hold at t_matched (the gap plus ``catch.landing_hold_sigma``
    forecast standard deviations closed; NaN without a window from the joints)."""

    gap: float
    speed: float
    ramp: float
    t_matched: float
    duration: float
    expected_duration: float
    timeout: float
    room: float


@dataclass(frozen=True)
class Impact:
    """The dough against the hand at contact (t_f), from the logged tool and true dough states.

    ``relative_velocity`` [m/s]: ``|v_o - (v_t + w_t x (p_o - p_t))|``, the dough's centre
    against the hand's point there (world); ``relative_normal_velocity`` [m/s]: its component
    along the dough's normal (negative: closing); ``relative_spin`` [rad/s]: the dough's spin
    about its normal minus the hand's (``w_o,z - n . w_t``); ``energy`` [J]: the kinetic
    energy of the dough relative to the hand, ``V_rel^T M_o V_rel / 2`` with ``M_o`` the
    dough's body mass matrix at t_f; ``needs_contact_simulation``: in ``stop`` mode the rigid
    grasp cannot resolve this impact (``tosscatch validate`` replays it in MuJoCo).
    """

    relative_velocity: float
    relative_normal_velocity: float
    relative_spin: float
    energy: float
    needs_contact_simulation: bool


@dataclass(frozen=True)
class EstimateAtContact:
    """How far the catch's last plan aimed from the true dough at t_f, and what the
    estimator itself expected; the plan aims at the estimator's prediction, so this part
    of the contact error is the sensing's, not the tracking's.

    ``made_before_contact_s`` [s]: t_f minus the last plan's start; ``position_error_m``
    [m]: ``|p - p_hat|``, the true centre against the prediction the plan used;
    ``lateral_error_m`` [m]: its part in the true dough's plane; ``lateral_std_m`` [m]: the
    estimator's own standard deviation of that part (``sqrt(tr(P_lat))``, its position
    covariance projected on the plane); ``velocity_error_m_s`` [m/s]: ``|v - v_hat|``, with
    ``velocity_std_m_s`` [m/s] = ``sqrt(tr(P_v))``; ``spin_slip_m_s`` [m/s]: ``|w x (p -
    p_hat)|`` with ``w`` the dough's angular velocity (world): a palm turning with the dough
    about the predicted centre slides under the true one at that speed, uniformly, and
    ``spin_slip_std_m_s`` is the same at ``lateral_std_m``, ``|w_n| sqrt(tr(P_lat))``.
    """

    made_before_contact_s: float
    position_error_m: float
    lateral_error_m: float
    lateral_std_m: float
    velocity_error_m_s: float
    velocity_std_m_s: float
    spin_slip_m_s: float
    spin_slip_std_m_s: float


@dataclass(frozen=True)
class AbsorbSummary:
    """The absorb phase's numbers (:class:`~tosscatch.scenarios.pizza.absorb.AbsorbResult`)."""

    status: str
    duration: float  # [s]
    mu_required: float  # [-]
    limit_usage: LimitUsage
    at_rest: bool
    slip: bool
    final_speed: float  # [m/s, rad/s]
    projected_residual: dict[str, float]
    plan: dict[str, float | str] | None = None  # the planned deceleration (absorb.AbsorbResult)
    limit_usage_at_contact: LimitUsage | None = None


@dataclass(frozen=True)
class FlightVsVacuum:
    """The true dough at t_f against the closed-form vacuum flight from the same release."""

    air: bool
    p_vacuum: Array  # (3,) [m]
    position_m: float
    height_m: float
    lateral_m: float
    velocity_m_s: float
    normal_deg: float
    spin_rad_s: float


@dataclass(frozen=True)
class AeroCoefficients:
    """The estimator's air coefficients at t_f beside the true ones."""

    names: list[str]
    true: list[float] | None
    estimated: list[float]
    std: list[float]


@dataclass(frozen=True)
class CatchResult:
    """Outcome of :func:`catch_phase`; field names are the keys of ``summary.json``'s ``catch``.

    Times on the scenario clock [s]; poses world; ``R_*`` as row lists.

    Attributes:
        status, reason: the phase's outcome and a sentence.
        t_f: catch time [s] (scenario clock, from the toss's start). t_release: release
            time [s]. flight_time: ``t_f - t_release`` [s].
        p_dough, p_tool, p_catch: dough centre, tool origin and catch point (``l_h`` below the
            dough along its normal) at t_f (3,) [m], world. R_dough, R_tool: orientations at
            t_f (rows of the 3x3 matrix), world.
        z_axis_angle_deg: angle between the tool's and the dough's z-axes at t_f [deg].
        position_error_m: tool origin to the true catch point at t_f [m].
        revolutions: dough turns about its z-axis from the release to t_f [-].
        manipulability: :class:`Manipulability` [kg^-6 m^-9].
        torque_norm_max: largest 2-norm of the joint torques over the toss and catch [N m].
        hand_clearance: :class:`HandClearance` [m]. limit_usage: joint position, velocity and
            torque use as fractions of their limits [-] (1 = at the limit).
        tool_speed_at_t_f: 2-norm of the tool's body twist at t_f [m/s, rad/s].
        plans, replans, replan_failures: counts; plan_statuses: count per plan status.
        replans_skipped: replans left out as the catch point had not moved by
            ``catch.replan_tolerance``.
        camera_frames, camera_frames_accepted: counts; effective_camera_rate: [Hz].
        first_plan_cost_at_paper_t_f: the first plan's cost at the paper's t_f (None without
            a plan). flight_vs_vacuum: the true flight against a vacuum flight [m, m/s, deg].
        aero_coefficients: the estimator's drag and lift coefficients [-, -, 1/rad].
        estimate_at_contact: the last plan's prediction against the truth at t_f
            (:class:`EstimateAtContact`).
    """

    status: CatchStatus  # the geometric catch at t_f (caught | missed), as before issue 14
    reason: str
    outcome: CatchStatus  # whether the catch holds the dough (module docstring): the headline's
    outcome_reason: str
    t_f: float
    t_release: float
    flight_time: float  # [s] t_f - t_release
    p_dough: Array  # (3,) [m]
    R_dough: list[list[float]]
    p_tool: Array  # (3,) [m]
    R_tool: list[list[float]]
    p_catch: Array  # (3,) [m] l_h under the dough
    z_axis_angle_deg: float
    position_error_m: float
    revolutions: float  # [-] about the dough's z-axis from the release to t_f
    manipulability: Manipulability
    torque_norm_max: float  # [N m] over the toss and the catch
    hand_clearance: HandClearance
    limit_usage: LimitUsage  # from the release to t_f, at the control rate
    tool_speed_at_t_f: float  # |V_tool| [m/s, rad/s]
    plans: int
    replans: int
    replans_skipped: int
    replan_failures: int
    plan_statuses: dict[str, int]
    camera_frames: int
    camera_frames_accepted: int
    effective_camera_rate: float  # [Hz]
    first_plan_cost_at_paper_t_f: PaperTimeCost | None
    flight_vs_vacuum: FlightVsVacuum
    aero_coefficients: AeroCoefficients | None
    mode: str = "stop"
    impact: Impact | None = None
    min_clearance_before_contact: float | None = None  # [m] executed, against the true flight
    approach_margin: float = 0.0  # [m] the margin it must keep
    active_bound: dict[str, object] | None = None  # the last plan's t_f bound
    absorb: AbsorbSummary | None = None
    estimate_at_contact: EstimateAtContact | None = None  # None without a plan
    first_touch: FirstTouch | None = None  # None: no touch until the flight phase ended
    landing: LandingSummary | None = None  # None: catch.landing off (or stop mode)
    # the torques left the first plan no catch time in the window from the joints: it was
    # planned in the window without the torque edge (FlightResult.torque_binds)
    reach_torque_binds: bool = False


def _rows(R: Array) -> list[list[float]]:
    return [[float(x) for x in row] for row in np.asarray(R)]


def _clearance(
    s: AfterRelease, t_r: float, t_f: float, window: float, start: float
) -> HandClearance:
    """:func:`~tosscatch.grasp.hand_clearance` from ``start`` [s] after the release ``t_r``
    until ``window`` before t_f, within the start window, and at t_f."""
    points = _hand_points(s)

    def within(mask: np.ndarray) -> Clearance:
        return hand_clearance(s.T_dough[mask], s.radius[mask], s.thickness[mask], points[mask])

    early = s.t < t_f - window
    later = early & (s.t > t_r + start)
    before, first = within(later), within(early & ~later)
    at_end = hand_clearance(s.T_dough[-1:], s.radius[-1:], s.thickness[-1:], s.fingers[-1:])
    finite = math.isfinite(before.minimum)
    point = "palm" if before.point == s.fingers.shape[1] else f"finger {before.point + 1}"
    return HandClearance(
        min_clearance_before_contact_m=before.minimum if finite else None,
        time_s=float(s.t[later][before.index]) if finite else None,
        point=point if finite else None,
        samples_inside_dough=int(np.sum(within(early).per_sample < 0.0)),
        fingertips_at_t_f_m=at_end.minimum if math.isfinite(at_end.minimum) else None,
        window_before_t_f_s=window,
        start_window_s=start,
        min_clearance_in_start_window_m=(
            first.minimum if start > 0.0 and math.isfinite(first.minimum) else None
        ),
    )


def _hand_points(s: AfterRelease) -> Array:
    """Fingertips then the palm centre (N, k + 1, 3) [m], world."""
    return np.concatenate([s.fingers, s.T_tool[:, None, :3, 3]], axis=1)


def first_touch(
    s: AfterRelease, flight: FlightResult, start: float, t_matched: float
) -> FirstTouch | None:
    """The :class:`FirstTouch` on the samples ``s`` after the release (None: no touch), from
    ``start`` [s] after the release; the hand is matched at ``t_matched`` [s]."""
    points = _hand_points(s)
    after = s.t > flight.t_release + start
    gap = hand_clearance(s.T_dough, s.radius, s.thickness, points).per_sample
    touching = np.flatnonzero(after & (gap <= 0.0))
    if touching.size == 0:
        return None
    i = int(touching[0])
    at = hand_clearance(s.T_dough[i : i + 1], s.radius[i : i + 1], s.thickness[i : i + 1],
                        points[i : i + 1])  # fmt: skip
    p = points[i, at.point]
    d, k = flight.dough_true, i + 1  # the samples after the release start at the second
    R_o, p_o = d.R[k], d.p[k]
    v_dough = d.v[k] + np.cross(R_o @ d.omega[k], p - p_o)  # the dough's material point at p
    T_t, V_t = s.T_tool[i], flight.arm.V_tool[k]
    R_t = T_t[:3, :3]
    v_hand = R_t @ V_t[:3] + np.cross(R_t @ V_t[3:], p - T_t[:3, 3])
    dv, n = v_dough - v_hand, R_o[:, 2]
    closing = float(n @ dv)  # negative: the dough moves down onto the hand
    return FirstTouch(
        time=float(s.t[i]),
        before_t_f=float(t_matched - s.t[i]),
        normal_speed=-closing,
        slip_speed=float(np.linalg.norm(dv - closing * n)),
        point="palm" if at.point == s.fingers.shape[1] else f"finger {at.point + 1}",
    )


def impact_at(
    T_tool: Array, V_tool_body: Array, truth: DoughState, M_o: Array, stop: bool
) -> Impact:
    """The :class:`Impact` of the true dough on the hand at pose ``T_tool`` with body twist
    ``V_tool_body`` (6,) (its docstring)."""
    R_t, p_t = T_tool[:3, :3], T_tool[:3, 3]
    v_t, w_t = R_t @ V_tool_body[:3], R_t @ V_tool_body[3:]
    v_hand = v_t + np.cross(w_t, truth.p - p_t)  # the hand's velocity at the dough's centre
    dv = truth.v - v_hand
    n = truth.R[:, 2]
    V_rel = np.concatenate((truth.R.T @ dv, truth.omega - truth.R.T @ w_t))  # dough body
    return Impact(
        relative_velocity=float(np.linalg.norm(dv)),
        relative_normal_velocity=float(n @ dv),
        relative_spin=float(truth.omega[2] - n @ w_t),
        energy=float(0.5 * V_rel @ M_o @ V_rel),
        needs_contact_simulation=stop,
    )


def estimate_at_contact(flight: FlightResult, truth: DoughState) -> EstimateAtContact | None:
    """The :class:`EstimateAtContact` of the flight's last plan against the true dough."""
    plan, pred, pose = flight.plan, flight.prediction, flight.pose_at_t_f
    if plan is None or pred is None or pose is None:
        return None
    # the prediction's clock starts at the plan's start; with a landing, contact is later,
    # after an earlier touch sooner
    horizon = flight.t_f - flight.plan_time if _contact_off_plan(flight) else float(plan.t_f)
    dp = truth.p - pred.p(horizon)
    n = truth.R[:, 2]
    lateral = np.eye(3) - np.outer(n, n)
    w_world = truth.R @ truth.omega
    lateral_std = math.sqrt(max(float(np.trace(lateral @ pose.cov_p @ lateral)), 0.0))
    return EstimateAtContact(
        made_before_contact_s=horizon,
        position_error_m=float(np.linalg.norm(dp)),
        lateral_error_m=float(np.linalg.norm(lateral @ dp)),
        lateral_std_m=lateral_std,
        velocity_error_m_s=float(np.linalg.norm(truth.v - pred.v(horizon))),
        velocity_std_m_s=math.sqrt(max(float(np.trace(pose.cov_v)), 0.0)),
        spin_slip_m_s=float(np.linalg.norm(np.cross(w_world, dp))),
        spin_slip_std_m_s=abs(float(n @ w_world)) * lateral_std,
    )


def _contact_off_plan(flight: FlightResult) -> bool:
    """Whether the contact is not the plan's catch time: the landing's touch after it, or a
    touch before it."""
    return flight.landing is not None or flight.t_f < flight.t_matched


def _vacuum(
    flight: FlightResult, release: DoughState, truth: DoughState, g: float
) -> FlightVsVacuum:
    vacuum = predict(flight.dough, release, flight.t_f - flight.t_release, g)
    return FlightVsVacuum(
        air=flight.aero is not None,
        p_vacuum=vacuum.p,
        position_m=float(np.linalg.norm(truth.p - vacuum.p)),
        height_m=float(truth.p[2] - vacuum.p[2]),
        lateral_m=float(np.linalg.norm(truth.p[:2] - vacuum.p[:2])),
        velocity_m_s=float(np.linalg.norm(truth.v - vacuum.v)),
        normal_deg=math.degrees(z_axis_angle(truth.R, vacuum.R)),
        spin_rad_s=float(truth.omega[2] - vacuum.omega[2]),
    )


def _aero(flight: FlightResult) -> AeroCoefficients | None:
    if flight.aero_estimate is None:
        return None
    mean, cov = flight.aero_estimate
    return AeroCoefficients(
        names=["c_d0", "c_d90", "c_l_alpha"],
        true=flight.aero.coefficients.tolist() if flight.aero is not None else None,
        estimated=mean.tolist(),
        std=np.sqrt(np.diag(cov)).tolist(),
    )


def _geometric(setup: CatchSetup, err: float, angle: float) -> tuple[CatchStatus, str]:
    if err > setup.position_tolerance or angle > setup.angle_tolerance_deg:
        return "missed", (
            f"at t_f the tool is {1e3 * err:.2f} mm from the catch point and its z-axis is "
            f"{angle:.3f} deg from the dough's (tolerances {1e3 * setup.position_tolerance:g} "
            f"mm, {setup.angle_tolerance_deg:g} deg)"
        )
    return (
        "caught",
        f"tool within {1e3 * err:.2f} mm of the catch point, z-axes {angle:.3f} deg apart",
    )


def _verdict(
    setup: CatchSetup,
    geometric: tuple[CatchStatus, str],
    clearance: HandClearance,
    usage: LimitUsage,
    impact: Impact,
    absorb: AbsorbResult | None,
    touch: FirstTouch | None = None,
) -> tuple[CatchStatus, str]:
    """``caught`` only when the dough ends at rest on the hand with no collision, the limits
    and the friction cones held (the first check that fails names the status); a first touch
    before the hand is matched is a collision when the touching point moves faster than
    ``setup.touch_speed_max`` relative to the dough, else a landing, judged on as any."""
    status, reason = geometric
    if status != "caught":
        return status, reason
    gap = clearance.min_clearance_before_contact_m
    first = clearance.min_clearance_in_start_window_m
    if setup.mode == "matched" and first is not None and first < 0.0:
        return "collided", (
            f"{reason}, but the hand entered the dough ({1e3 * first:.2f} mm) within "
            f"{1e3 * clearance.start_window_s:.0f} ms of the release, during the separation brake"
        )
    early = setup.mode == "matched" and touch is not None and touch.before_t_f > 0.0
    if early and touch is not None:
        touched = (
            f"{touch.point} touched the dough {1e3 * touch.before_t_f:.1f} ms before t_f, "
            f"before the hand was matched, approaching at {touch.normal_speed:.3f} m/s and "
            f"slipping at {touch.slip_speed:.3f} m/s ({touch.relative_speed:.3f} m/s relative"
        )
        if touch.relative_speed > setup.touch_speed_max:
            return "collided", (
                f"{reason}, but {touched}, above catch.touch_speed_max = "
                f"{setup.touch_speed_max:g} m/s)"
            )
        reason = f"{reason}; {touched}, a landing within {setup.touch_speed_max:g} m/s)"
    if setup.mode == "matched" and gap is not None and gap < setup.approach_margin:
        return "collided", (
            f"{reason}, but before contact {clearance.point} came within {1e3 * gap:.2f} mm "
            f"of the dough's lower face at t = {clearance.time_s:.3f} s (margin "
            f"{1e3 * setup.approach_margin:g} mm)"
        )
    if not usage.within:
        kind, ratio = max(usage.peak().items(), key=lambda kv: kv[1])
        return "limits_exceeded", (
            f"{reason}, but from the release to t_f the arm used {ratio:.2f} of a {kind} limit"
        )
    if absorb is None:
        return "impact_unresolved", (
            f"{reason}; the dough arrives at {impact.relative_velocity:.3f} m/s and "
            f"{impact.relative_spin:.2f} rad/s relative to the hand ({impact.energy:.3g} J): "
            "its outcome needs contact simulation (tosscatch validate)"
        )
    if absorb.status != "at_rest":
        return "not_held", f"{reason}, but the absorb ended {absorb.status}"
    return "caught", f"{reason}; the dough rests on the hand after {absorb.duration:.3f} s"


def _absorb_summary(a: AbsorbResult) -> AbsorbSummary:
    return AbsorbSummary(
        a.status, a.duration, a.mu_required, a.limit_usage, a.at_rest, a.slip, a.final_speed,
        dict(a.projected_residual), absorb_plan_summary(a), a.limit_usage_at_contact,
    )  # fmt: skip


def catch_phase(
    setup: CatchSetup,
    robot: Robot,
    toss: TossResult,
    flight: FlightResult,
    absorb: AbsorbResult | None = None,
) -> CatchResult:
    """Judge the catch at contact, t_f, and after the absorb (module docstring); ``flight``
    must have reached t_f; ``absorb`` None: not run (``stop`` mode)."""
    truth = flight.truth_at_t_f
    assert truth is not None and toss.release is not None  # the pipeline's precondition
    arm = flight.arm
    T_tool = arm.T_tool[-1]
    p_catch = truth.p - setup.l_h * truth.R[:, 2]  # Satici Sec. V-B: under the dough
    err = float(np.linalg.norm(T_tool[:3, 3] - p_catch))
    angle = math.degrees(z_axis_angle(T_tool[:3, :3], truth.R))
    d = flight.dough_true
    revolutions = float(np.trapezoid(d.omega[:, 2], d.t)) / (2.0 * math.pi)
    w_toss = dynamic_manipulability_along(robot, toss.q)
    w_all = np.concatenate((w_toss, arm.w))
    torque = np.concatenate((np.linalg.norm(toss.tau, axis=1), np.linalg.norm(arm.tau, axis=1)))
    c = flight.counts
    start = 0.0 if flight.separation is None else flight.separation.duration
    samples = after_release(flight, fingers_in_tool(toss))
    t_matched = flight.t_matched if _contact_off_plan(flight) else flight.t_f
    # the contact window ends at the contact or, with the landing, where the hand is matched
    clearance = _clearance(
        samples, flight.t_release, min(t_matched, flight.t_f), setup.contact_window, start
    )
    touch = first_touch(samples, flight, start, t_matched)
    usage = limit_usage(robot, arm.t, arm.q, arm.qdot, arm.tau)
    V_tool_f = robot.body_jacobian(arm.q[-1]) @ arm.qdot[-1]
    impact = impact_at(
        T_tool, V_tool_f, truth, flight.dough.mass_matrix(flight.t_f), setup.mode == "stop"
    )
    status, reason = _geometric(setup, err, angle)
    outcome, outcome_reason = _verdict(
        setup, (status, reason), clearance, usage, impact, absorb, touch
    )
    plan = flight.plan
    return CatchResult(
        status=status, reason=reason, outcome=outcome, outcome_reason=outcome_reason,
        t_f=flight.t_f, t_release=flight.t_release,
        flight_time=flight.t_f - flight.t_release,
        p_dough=truth.p, R_dough=_rows(truth.R), p_tool=T_tool[:3, 3], R_tool=_rows(T_tool[:3, :3]),
        p_catch=p_catch, z_axis_angle_deg=angle, position_error_m=err, revolutions=revolutions,
        manipulability=Manipulability(float(w_all[0]), float(np.min(w_all)), float(w_all[-1])),
        torque_norm_max=float(np.max(torque)),
        hand_clearance=clearance,
        limit_usage=usage,
        tool_speed_at_t_f=float(np.linalg.norm(V_tool_f)),
        plans=c.plans, replans=c.replans, replans_skipped=c.replans_skipped,
        replan_failures=c.replan_failures,
        plan_statuses=dict(c.plan_statuses), camera_frames=c.camera_frames,
        camera_frames_accepted=c.camera_frames_accepted,
        effective_camera_rate=setup.control_rate / flight.steps_per_frame,
        first_plan_cost_at_paper_t_f=cost_at_paper_t_f(
            flight.first_plan, flight.t_release, flight.first_plan_time
        ),
        flight_vs_vacuum=_vacuum(flight, toss.release, truth, setup.gravity),
        aero_coefficients=_aero(flight),
        mode=setup.mode, impact=impact,
        min_clearance_before_contact=clearance.min_clearance_before_contact_m,
        approach_margin=setup.approach_margin,
        active_bound=None if plan is None else plan.t_f_bound.to_dict(),
        absorb=None if absorb is None else _absorb_summary(absorb),
        estimate_at_contact=estimate_at_contact(flight, truth),
        first_touch=touch,
        landing=_landing_summary(flight),
        reach_torque_binds=flight.torque_binds,
    )  # fmt: skip


def _landing_summary(flight: FlightResult) -> LandingSummary | None:
    a = flight.landing
    if a is None:
        return None
    f = a.profile
    return LandingSummary(
        f.gap, f.speed, f.ramp, a.t_matched, flight.t_f - a.t_matched, a.expected_duration(),
        a.timeout, a.room,
    )  # fmt: skip
