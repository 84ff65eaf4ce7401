"""The catch phase of the pizza scenario: the tool at t_f against the true dough.

At the plan's catch time ``t_f`` the tool's actual pose is compared with the true dough
pose: the angle between the z-axes and the distance to the true catch point
``p_d - l_h R_d e3`` (Satici Sec. V-B: the tool directly underneath the dough). Status
``"caught"`` within ``catch.position_tolerance`` / ``catch.angle_tolerance_deg``, else
``"missed"``. The result also carries the numbers of the whole catch: manipulability and
torques over the run, the hand's clearance below the dough, limit usage, the planning
counters, the cost of the paper's t_f and how far the air moved the dough from the vacuum
flight (``summary.json``'s ``"catch"``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tosscatch._validate import Array
from tosscatch.bodies import DoughState, predict
from tosscatch.control.catch import z_axis_angle
from tosscatch.grasp import hand_clearance
from tosscatch.robots import LimitUsage, Robot, dynamic_manipulability, limit_usage
from tosscatch.scenarios.pizza.config import PizzaConfig
from tosscatch.scenarios.pizza.flight import FlightResult
from tosscatch.scenarios.pizza.paper import PaperTimeCost, cost_at_paper_t_f
from tosscatch.scenarios.pizza.samples import AfterRelease, after_release, fingers_in_tool
from tosscatch.scenarios.pizza.statuses import CatchStatus
from tosscatch.scenarios.pizza.toss import TossResult

__all__ = [
    "AeroCoefficients",
    "CatchResult",
    "CatchSetup",
    "FlightVsVacuum",
    "HandClearance",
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

    @staticmethod
    def of(config: PizzaConfig) -> CatchSetup:
        """The catch's keys of ``config``."""
        k = config.catch
        return CatchSetup(
            config.gravity, config.l_h, k.position_tolerance, k.angle_tolerance_deg, k.control_rate
        )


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

    ``min_clearance_before_contact_m`` [m] until ``window_before_t_f_s`` before t_f (None:
    never under the disc), at ``time_s`` [s] by ``point``; ``samples_inside_dough``: control
    ticks with some point inside; ``fingertips_at_t_f_m`` [m]: about 0 by design.
    """

    min_clearance_before_contact_m: float | None
    time_s: float | None
    point: str | None
    samples_inside_dough: int
    fingertips_at_t_f_m: float | None
    window_before_t_f_s: float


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
        camera_frames, camera_frames_accepted: counts; effective_camera_rate: [Hz].
        first_plan_cost_at_paper_t_f: the first plan's cost at the paper's t_f (None without
            a plan). flight_vs_vacuum: the true flight against a vacuum flight [m, m/s, deg].
        aero_coefficients: the estimator's drag and lift coefficients [-, -, 1/rad].
    """

    status: CatchStatus
    reason: str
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
    replan_failures: int
    plan_statuses: dict[str, int]
    camera_frames: int
    camera_frames_accepted: int
    effective_camera_rate: float  # [Hz]
    first_plan_cost_at_paper_t_f: PaperTimeCost | None
    flight_vs_vacuum: FlightVsVacuum
    aero_coefficients: AeroCoefficients | None


def _rows(R: Array) -> list[list[float]]:
    return [[float(x) for x in row] for row in np.asarray(R)]


def _clearance(s: AfterRelease, t_f: float) -> HandClearance:
    """:func:`~tosscatch.grasp.hand_clearance` until ``_CONTACT_WINDOW`` before t_f, and at t_f."""
    points = np.concatenate([s.fingers, s.T_tool[:, None, :3, 3]], axis=1)
    early = s.t < t_f - _CONTACT_WINDOW
    before = hand_clearance(s.T_dough[early], s.radius[early], s.thickness[early], points[early])
    at_end = hand_clearance(s.T_dough[-1:], s.radius[-1:], s.thickness[-1:], s.fingers[-1:])
    finite = math.isfinite(before.minimum)
    point = "palm" if before.point == s.fingers.shape[1] else f"finger {before.point + 1}"
    return HandClearance(
        min_clearance_before_contact_m=before.minimum if finite else None,
        time_s=float(s.t[early][before.index]) if finite else None,
        point=point if finite else None,
        samples_inside_dough=int(np.sum(before.per_sample < 0.0)),
        fingertips_at_t_f_m=at_end.minimum if math.isfinite(at_end.minimum) else None,
        window_before_t_f_s=_CONTACT_WINDOW,
    )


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


def _verdict(setup: CatchSetup, err: float, angle: float) -> tuple[CatchStatus, str]:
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


def catch_phase(
    setup: CatchSetup, robot: Robot, toss: TossResult, flight: FlightResult
) -> CatchResult:
    """Judge the catch at t_f (module docstring); ``flight`` must have reached t_f."""
    truth = flight.truth_at_t_f
    assert truth is not None and toss.release is not None  # the pipeline's precondition
    arm = flight.arm
    T_tool = arm.T_tool[-1]
    p_catch = truth.p - setup.l_h * truth.R[:, 2]  # Satici Sec. V-B: under the dough
    err = float(np.linalg.norm(T_tool[:3, 3] - p_catch))
    angle = math.degrees(z_axis_angle(T_tool[:3, :3], truth.R))
    status, reason = _verdict(setup, err, angle)
    d = flight.dough_true
    revolutions = float(np.trapezoid(d.omega[:, 2], d.t)) / (2.0 * math.pi)
    w_toss = np.array([dynamic_manipulability(robot, q) for q in toss.q])
    w_all = np.concatenate((w_toss, arm.w))
    torque = np.concatenate((np.linalg.norm(toss.tau, axis=1), np.linalg.norm(arm.tau, axis=1)))
    c = flight.counts
    return CatchResult(
        status=status, reason=reason, t_f=flight.t_f, t_release=flight.t_release,
        flight_time=flight.t_f - flight.t_release,
        p_dough=truth.p, R_dough=_rows(truth.R), p_tool=T_tool[:3, 3], R_tool=_rows(T_tool[:3, :3]),
        p_catch=p_catch, z_axis_angle_deg=angle, position_error_m=err, revolutions=revolutions,
        manipulability=Manipulability(float(w_all[0]), float(np.min(w_all)), float(w_all[-1])),
        torque_norm_max=float(np.max(torque)),
        hand_clearance=_clearance(after_release(flight, fingers_in_tool(toss)), flight.t_f),
        limit_usage=limit_usage(robot, arm.t, arm.q, arm.qdot, arm.tau),
        tool_speed_at_t_f=float(np.linalg.norm(robot.body_jacobian(arm.q[-1]) @ arm.qdot[-1])),
        plans=c.plans, replans=c.replans, replan_failures=c.replan_failures,
        plan_statuses=dict(c.plan_statuses), camera_frames=c.camera_frames,
        camera_frames_accepted=c.camera_frames_accepted,
        effective_camera_rate=setup.control_rate / flight.steps_per_frame,
        first_plan_cost_at_paper_t_f=cost_at_paper_t_f(flight.first_plan, flight.t_release),
        flight_vs_vacuum=_vacuum(flight, toss.release, truth, setup.gravity),
        aero_coefficients=_aero(flight),
    )  # fmt: skip
