"""The comparison with the paper (Satici Sec. VII): its reference values and the notes.

:data:`PAPER` holds the paper's numbers a run is compared against; :func:`differences`
writes ``summary.json``'s ``"differences_from_paper"``: each note is built from the run's
own results (a note whose condition the run does not meet is left out).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from tosscatch.planning import CatchPlan
from tosscatch.robots import LimitUsage
from tosscatch.scenarios.pizza.config import PizzaConfig
from tosscatch.scenarios.pizza.toss import TossReport

if TYPE_CHECKING:
    from tosscatch.scenarios.pizza.catch import (
        AbsorbSummary,
        CatchResult,
        EstimateAtContact,
        Impact,
    )

__all__ = ["PAPER", "PaperTimeCost", "absorb_note", "cost_at_paper_t_f", "differences",
           "estimate_note", "impact_note"]  # fmt: skip

#: The issue's targets for a matched catch at contact (issue 14): relative speed [m/s], spin
#: [rad/s].
IMPACT_TARGETS = (0.05, 1.0)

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
class PaperTimeCost:
    """J of the first plan at its own t_f and at the paper's t_f, on the same problem.

    Flight times [s] after the release (the first plan starts at the release, or after the
    separation brake of a planned toss); ``paper_time_admissible``: the paper's t_f inside our
    admissible window; ``cost_paper_t_f`` NaN when the paper's t_f is not after the first
    plan's start (then it is no catch time of our toss).
    """

    flight_time_ours: float
    flight_time_paper: float
    paper_time_admissible: bool
    cost_ours: float
    cost_paper_t_f: float
    window_s: list[list[float]]  # the admissible intervals [s] after the first plan's start
    ours_on_window_edge: str  # "lower" | "upper" | "none": ours sits on an interval's end
    plan_start_after_release: float = 0.0  # [s] the first plan's t = 0 after the release


def cost_at_paper_t_f(
    plan: CatchPlan | None, t_release: float, t_plan: float | None = None
) -> PaperTimeCost | None:
    """J of the first plan at its own t_f and at the paper's t_f (same problem, same mode).

    The paper's catch time is not the minimiser of its functional on our model; this makes
    that checkable: both costs come from :func:`translation_cost` on the first plan's problem
    with its end conditions (``stop`` or ``matched``). ``t_plan``: the scenario time [s] of
    the plan's ``t = 0`` (default: the release).
    """
    from tosscatch.planning import translation_cost

    if plan is None or not plan.ok:
        return None
    t0 = t_release if t_plan is None else t_plan
    prob, T_paper = plan.problem, float(PAPER["t_f_s"]) - t0
    window = [list(w) for w in plan.translation.window]
    inside = any(lo <= T_paper <= hi for lo, hi in window)
    flight, tool, l_h = prob.flight, prob.tool, prob.l_h

    alpha, beta = prob.weights

    def cost(T: float) -> float:
        if not T > 0.0:
            return math.nan
        g = flight.p(T) - l_h * flight.normal(T)
        dg = flight.v(T) - l_h * flight.normal_rate(T)
        if prob.mode != "matched":
            return float(translation_cost(T, alpha, beta, tool.p, tool.v, tool.a, g, dg)[0])
        n2 = flight.normal_acceleration(T)
        ddg = np.array([0.0, 0.0, -flight.gravity]) - l_h * n2
        dddg = -l_h * np.cross(flight.precession, n2)  # n''' = pi/a x n'' (constant pi/a)
        J = translation_cost(
            T, alpha, beta, tool.p, tool.v, tool.a, g, dg, ddg, dddg, mode="matched"
        )
        return float(J[0])

    T_ours = float(plan.t_f)
    edge = "none"
    for lo, hi in window:
        if abs(T_ours - lo) <= 1e-9 * max(1.0, lo):
            edge = "lower"
        elif abs(T_ours - hi) <= 1e-9 * max(1.0, hi):
            edge = "upper"
    return PaperTimeCost(
        window_s=window,
        ours_on_window_edge=edge,
        flight_time_ours=t0 - t_release + T_ours,
        flight_time_paper=float(PAPER["t_f_s"]) - t_release,
        paper_time_admissible=inside,
        cost_ours=cost(T_ours),
        cost_paper_t_f=cost(T_paper),
        plan_start_after_release=t0 - t_release,
    )


def _mu_text(mu: float | None) -> str:
    """A friction requirement for a sentence (None: no coefficient suffices)."""
    return "inf (a finger would have to pull or twist beyond gamma)" if mu is None else f"{mu:.2f}"


def _assumptions(config: PizzaConfig) -> list[str]:
    dough = config.dough
    arm = config.robot.name
    robot = (
        "Robot: the RoDyMan arm's link lengths, masses and inertias are not in the paper; ours "
        "are stated assumptions (tosscatch.robots.rodyman), so torques and the manipulability "
        "index (its absolute value) are ours, not the paper's."
        if arm == "rodyman"
        else f"Robot: {arm!r} instead of the paper's RoDyMan arm: its kinematics, inertias "
        "and joint limits are its URDF's (tosscatch.robots.load_robot), so the motion, "
        "torques and the manipulability index are this arm's, not the paper's."
    )
    return [
        robot,
        f"Dough: mass {dough.mass:g} kg, radius {dough.radius:g} m, thickness "
        f"{dough.thickness:g} m, shape law {dough.shape!r} and the fingers' layout are "
        "assumptions (params.dough, params.fingers); with a growing radius the spin slows "
        "(angular momentum is conserved).",
    ]


def _target_note(config: PizzaConfig, toss: TossReport) -> list[str]:
    """The planned toss's target against the paper's (every number from this run)."""
    bound = toss.paper_target
    if toss.mode != "planned" or bound is None:
        return []
    h, n = config.toss.h_d, config.toss.n_d
    usage = float(bound["min_velocity_usage_at_release_pose"])
    if (h, n) == (bound["h_d"], bound["n_d"]):
        return [f"Toss: planned to the paper's target h_d = {h:g} m, n_d = {n:g}."]
    verdict = (
        f"needs at least {usage:.2f} times the joint speed limits at this run's release "
        "pose, whatever the toss's durations (a linear programme over the joint rates: a "
        "kinematic lower bound at that pose), so it is not feasible there"
        if usage > 1.0
        else f"needs {usage:.2f} of the joint speed limits at this run's release pose (the "
        "kinematic bound does not rule it out; the feasibility map, tosscatch toss --map, "
        "decides with friction and torques)"
    )
    dur = toss.duration or {}
    return [
        f"Toss: the paper's target (h_d = {bound['h_d']:g} m, n_d = {bound['n_d']:g}) "
        f"{verdict}; this run tosses to h_d = {h:g} m, n_d = {n:g} (params.toss), planned "
        f"(a spin-up then a launch, {dur.get('planned', math.nan):.3f} s planned, "
        f"{dur.get('executed', math.nan):.3f} s executed, against the paper's 0.080 s) and "
        f"tracked with mu_required = {_mu_text(toss.mu_required)} against mu = {toss.mu:g}."
    ]


def _toss_note(toss: TossReport) -> list[str]:
    if toss.friction_ok:
        return []
    return [
        "Toss: the paper's bilateral contact model is simulated; with mu = "
        f"{toss.mu} the fingers would slip: whatever the finger forces, this toss "
        f"needs mu >= {_mu_text(toss.mu_required)} (the exact conic requirement; our "
        "distribution of the forces uses up to "
        f"{toss.max_tangential_to_normal_ratio:.2f}), reported as "
        f"toss status {toss.status!r}."
    ]


def _limits_note(phase_name: str, limits: LimitUsage | None, arm: str) -> list[str]:
    if limits is None:
        return []
    source = (
        "assumed joint limits (tosscatch.robots.rodyman)"
        if arm == "rodyman"
        else f"joint limits ({arm}'s URDF)"
    )
    usage: dict[str, Any] = limits.to_dict()
    if usage["within_limits"]:
        return []
    worst = max(usage["peak"], key=usage["peak"].get)
    joint = int(np.argmax(usage[worst])) + 1
    return [
        f"Limits: the {phase_name} exceeds the arm's {source}: its largest use is "
        f"{usage['peak'][worst]:.2f} times "
        f"the {worst} limit of joint {joint} at t = {usage['peak_time'][worst]:.3f} s "
        f"(peaks: position {usage['peak']['position']:.2f}, velocity "
        f"{usage['peak']['velocity']:.2f}, torque {usage['peak']['torque']:.2f})."
    ]


def _clearance_note(catch: CatchResult) -> list[str]:
    """Where the hand entered the dough after the release: within the separation brake's
    start window, after it, or both (``catch.hand_clearance``)."""
    clear = catch.hand_clearance
    if clear.samples_inside_dough <= 0:
        return []
    where = []
    start = clear.min_clearance_in_start_window_m
    if start is not None and start < 0.0:
        where.append(
            f"{-1e3 * start:.2f} mm inside the dough's lower face within the separation "
            f"brake's first {1e3 * clear.start_window_s:.0f} ms"
        )
    after = clear.min_clearance_before_contact_m
    if after is not None and after < 0.0 and clear.time_s is not None:
        where.append(
            f"{clear.point} {-1e3 * after:.2f} mm inside it at t = {clear.time_s:.3f} s, "
            "after the brake"
        )
    return [
        f"Clearance: after the release the hand moves into the dough's path: "
        f"{'; '.join(where) or 'inside the dough'}; some point of the hand is inside it at "
        f"{clear.samples_inside_dough} control ticks before the contact window (a real hand "
        "would hit the dough again)."
    ]


def _air_note(catch: CatchResult) -> list[str]:
    air = catch.flight_vs_vacuum
    if not air.air:
        return []
    return [
        "Flight: ours flies in air (params.aero: drag, lift and moment of a thin disc, "
        "tosscatch.bodies.aero), the paper's in a vacuum. At t_f the true dough is "
        f"{1e3 * air.position_m:.1f} mm from the vacuum flight from the same release "
        f"({1e3 * air.height_m:+.1f} mm in height, {1e3 * air.lateral_m:.1f} mm "
        f"sideways), its velocity differs by {air.velocity_m_s:.3f} m/s and its normal by "
        f"{air.normal_deg:.3f} deg. The estimator models the same forces with uncertain "
        "coefficients (params.aero.coefficient_std)."
    ]


def _catch_time_note(catch: CatchResult) -> list[str]:
    cmp = catch.first_plan_cost_at_paper_t_f
    if cmp is None:
        return []
    if cmp.ours_on_window_edge == "none":
        ours = "J's stationary point inside the admissible window"
    else:
        edge = cmp.ours_on_window_edge
        ours = f"on the {edge} edge of the admissible window (a constraint, not J, sets it)"
    head = f"Catch time: ours (flight time {cmp.flight_time_ours:.4f} s after the release"
    if cmp.plan_start_after_release > 0.0:
        head += f"; the first plan starts {cmp.plan_start_after_release:.4f} s after it"
    head += f") is {ours}; "
    if not math.isfinite(cmp.cost_paper_t_f):
        return [
            head + f"the paper's t_f (flight time {cmp.flight_time_paper:.4f} s) is before our "
            "first plan's start, so it is no catch time of our toss and its J is not compared."
        ]
    where = "inside" if cmp.paper_time_admissible else "outside"
    cheaper = "more" if cmp.cost_paper_t_f > cmp.cost_ours else "no more"
    return [
        head + f"the paper's t_f (flight time {cmp.flight_time_paper:.4f} s, {where} our "
        f"window) costs J = {cmp.cost_paper_t_f:.4g} against our {cmp.cost_ours:.4g} on the "
        f"same problem ({cheaper} than ours)."
    ]


def _orientation_note(catch: CatchResult) -> list[str]:
    tilt = math.degrees(math.acos(min(1.0, abs(float(catch.R_dough[2][2])))))
    paper_tilt = math.degrees(math.acos(float(PAPER["R_dough"][2][2])))
    by_flight = catch.flight_vs_vacuum.normal_deg  # what the air changed of the normal
    cause = (
        "the flight changes it little, so the tilt is set at the release (by the toss)"
        if by_flight < 0.25 * tilt
        else "a large share of the tilt comes from the air during the flight"
    )
    return [
        f"Dough orientation: our dough's normal is {tilt:.2f} deg from vertical at t_f, the "
        f"paper's {paper_tilt:.1f} deg; it is {by_flight:.3f} deg from the normal of the "
        f"vacuum flight from the same release: {cause}. The paper's tilt needs an inertia or "
        "initial orientation it does not state."
    ]


def _manipulability_note(catch: CatchResult, t_min: float | None) -> list[str]:
    if t_min is None:
        return []
    w = catch.manipulability
    after = t_min - catch.t_release
    when = "during the toss" if after <= 0.0 else f"{after:.3f} s after the release"
    return [
        f"Manipulability: ours is lowest {when} and ends "
        f"{w.end / w.start:.2f} times its start (paper: dips during the toss, ends "
        "slightly above its start)."
    ]


def impact_note(mode: str, impact: Impact | None) -> list[str]:
    """The dough against the hand at contact (``catch.impact``), by catch mode."""
    if impact is None:
        return []
    numbers = (
        f"{impact.relative_velocity:.3f} m/s ({impact.relative_normal_velocity:+.3f} m/s along "
        f"its normal) and {impact.relative_spin:+.2f} rad/s about it relative to the hand, "
        f"{impact.energy:.3g} J of kinetic energy relative to the hand"
    )
    if mode == "stop":
        return [
            f"Impact: as in the paper the hand is at rest at t_f, so the dough arrives at "
            f"{numbers}, all absorbed in one impact: the rigid grasp cannot resolve it, its "
            "outcome needs contact simulation (tosscatch validate)."
        ]
    v_ok, w_ok = (
        abs(impact.relative_velocity) < IMPACT_TARGETS[0],
        abs(impact.relative_spin) < IMPACT_TARGETS[1],
    )
    verdict = {
        (True, True): "within both of the issue's targets",
        (True, False): "the speed within the issue's target, the spin not",
        (False, True): "the spin within the issue's target, the speed not",
        (False, False): "beyond both of the issue's targets",
    }[(v_ok, w_ok)]
    return [
        f"Impact: the matched catch (the palm moving with the dough, beyond the paper's rest "
        f"catch) meets the dough at {numbers}: {verdict} ({IMPACT_TARGETS[0]:g} m/s, "
        f"{IMPACT_TARGETS[1]:g} rad/s)."
    ]


def estimate_note(mode: str, estimate: EstimateAtContact | None) -> list[str]:
    """What the sensing leaves of the matched catch's error at contact (``catch.
    estimate_at_contact``): the plan aims at the estimate, so a palm turning with the dough
    about the estimated centre slides under the true one by the spin times the offset."""
    if mode == "stop" or estimate is None:
        return []
    e = estimate
    return [
        f"Estimate at contact: the last plan (made {1e3 * e.made_before_contact_s:.1f} ms "
        f"before contact) aimed {1e3 * e.lateral_error_m:.2f} mm beside the true centre in "
        f"the dough's plane and {e.velocity_error_m_s:.3f} m/s off its velocity; the "
        f"estimator's own standard deviations there are {1e3 * e.lateral_std_m:.2f} mm and "
        f"{e.velocity_std_m_s:.3f} m/s. Turning with the dough about the estimated centre, "
        f"the palm slides under the true one at {e.spin_slip_m_s:.3f} m/s (at one standard "
        f"deviation {e.spin_slip_std_m_s:.3f} m/s; the issue's target "
        f"{IMPACT_TARGETS[0]:g} m/s)."
    ]


def _limits_text(absorb: AbsorbSummary) -> str:
    peak = absorb.limit_usage.peak()
    uses = (
        f"position {peak['position']:.2f}, velocity {peak['velocity']:.2f}, torque "
        f"{peak['torque']:.2f} of the joint limits"
    )
    if absorb.limit_usage.within:
        return f"its joints stay within their limits ({uses})"
    text = f"its joints exceed their limits ({uses})"
    contact, bound = absorb.limit_usage_at_contact, (absorb.plan or {}).get("contact_speed_bound")
    if contact is not None and not contact.within:
        kind, ratio = max(contact.peak().items(), key=lambda kv: kv[1])
        text += f"; the contact state it starts from already uses {ratio:.2f} of a {kind} limit"
        if isinstance(bound, float) and bound > 1.0:
            text += (
                f", and at the contact pose any joint rates giving the contact twist use at "
                f"least {bound:.2f} of the speed limits (a linear programme): the catch's "
                "contact, not the absorb, sets it"
            )
    return text


def absorb_note(absorb: AbsorbSummary | None, config: PizzaConfig) -> list[str]:
    """The absorb (``catch.absorb``): durations, friction, limits, rest (from its numbers)."""
    if absorb is None:
        return []
    mu, plan = config.fingers.mu, absorb.plan or {}
    bound = plan.get("spin_time_bound", math.nan)
    if absorb.status == "non_finite":
        speed = plan.get("contact_speed_bound")
        why = (
            f": at the contact pose any joint rates giving the contact twist use at least "
            f"{speed:.2f} of the speed limits (a linear programme), a pose the catch chose"
            if isinstance(speed, float) and speed > 1.0
            else ""
        )
        return [
            f"Absorb: the absorb from the contact state diverged (status 'non_finite') after "
            f"{absorb.duration:.3f} s{why}; the dough is not held."
        ]
    slip = (
        f"need mu = {_mu_text(absorb.mu_required)}, more than mu = {mu:g}: the dough slips"
        if absorb.slip
        else f"need mu = {absorb.mu_required:.2f}, within mu = {mu:g}"
    )
    planned = (
        f"the spin's duration is the least whose planned wrenches need at most mu / "
        f"{config.catch.absorb_friction_safety:g} = {plan.get('mu_limit', math.nan):.2f} "
        f"(planned {plan.get('mu_planned', math.nan):.2f}; the closed form from the fingers' "
        f"friction torque at the dough's weight gives {bound:.2f} s)"
        if plan.get("status") == "ok"
        else "no spin-down up to 5 s kept the planned wrenches within the safety factor "
        "and the limits (the longest is executed)"
    )
    rest = (
        f"the dough is at rest on the hand (speed {absorb.final_speed:.1e} over the hold, by "
        "finite differences of the logged poses)"
        if absorb.at_rest
        else f"the dough is not at rest at the end (speed {absorb.final_speed:.3g} by finite "
        f"differences of the logged poses, rest below {config.catch.rest_speed:g})"
    )
    return [
        f"Absorb (beyond the paper, whose catch ends at t_f): the fingers close in "
        f"{config.catch.finger_close_time:g} s, the dough's velocity falls to rest in "
        f"{plan.get('translation_time', math.nan):.2f} s and its spin in "
        f"{plan.get('spin_time', math.nan):.2f} s ({planned}); "
        f"over the {absorb.duration:.2f} s the executed finger wrenches {slip}; "
        f"{_limits_text(absorb)}; {rest}."
    ]


def _tool_pose_note(config: PizzaConfig) -> list[str]:
    gap = float(np.linalg.norm(np.subtract(PAPER["p_tool_m"], PAPER["p_dough_m"])))
    return [
        f"Tool pose: the paper's tool position at t_f is {gap:.3f} m from its dough "
        f"position, {gap / config.l_h:.1f} times our l_h = {config.l_h:g} m, so its 'tool' "
        "point is not the catch point l_h below the dough that its Sec. V-B prescribes (or "
        "its l_h is unstated); ours is the catch point, l_h below the dough along its normal."
    ]


def differences(
    config: PizzaConfig,
    toss: TossReport,
    catch: CatchResult | None,
    t_min_manipulability: float | None,
) -> list[str]:
    """Where this run differs from Satici Sec. VII, and why (from the run's own numbers).

    Args:
        config: the run's configuration.
        toss: the toss's numbers.
        catch: the catch's (None when the run ended before t_f).
        t_min_manipulability: when the manipulability was lowest [s] (None: no samples).
    """
    arm = config.robot.name
    notes = _assumptions(config) + _target_note(config, toss) + _toss_note(toss)
    notes += _limits_note("toss", toss.limit_usage, arm)
    if catch is None:
        return notes
    notes += _limits_note("catch", catch.limit_usage, arm)
    notes += _clearance_note(catch) + impact_note(catch.mode, catch.impact)
    notes += estimate_note(catch.mode, catch.estimate_at_contact)
    notes += absorb_note(catch.absorb, config)
    notes += _air_note(catch) + _catch_time_note(catch)
    notes += _orientation_note(catch) + _manipulability_note(catch, t_min_manipulability)
    return notes + _tool_pose_note(config)
