"""The catch that holds the dough (issue 14): impact at contact, clearance, absorb, statuses.

Contracts: the summary's impact is the one recomputed from the run folder's logged tool and
dough states at the contact sample (relative velocity, spin, and the energy from the dough's
mass and principal inertia, not its mass matrix); the absorb from a moving grasp ends at rest
(by finite differences of the logged dough poses, not the DAE's twist) with the logged
finger wrenches inside the friction cones bracketed by two independent linear programs
(an inscribed and a circumscribed polygonal cone); its limit usage is the logged joints'
plain ratios; its spin-down is the shortest within the planning coefficient (a shorter one
needs more, by the exact requirement of its wrenches) and the closed form is exact for a
level pure spin; ``caught`` is refused by each of the checks that can fail.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import linprog

from absorb_support import home_contact
from tosscatch.bodies import DoughState
from tosscatch.grasp import Grasp, GraspedSystem, min_friction_along
from tosscatch.robots import rodyman_right_arm
from tosscatch.scenarios.pizza import PizzaConfig, PizzaResult, make_dough, run_pizza
from tosscatch.scenarios.pizza.absorb import AbsorbResult, AbsorbSetup, absorb_phase
from tosscatch.scenarios.pizza.absorb_plan import (
    AbsorbProfile,
    motion_of,
    spin_duration_bound,
    trapezoid_step,
)
from tosscatch.scenarios.pizza.config import DEFAULT_Q0
from tosscatch.scenarios.pizza.toss import make_toss_grasp


@pytest.fixture(scope="module")
def matched_run() -> PizzaResult:
    return run_pizza(PizzaConfig())


def test_the_impact_is_the_one_of_the_logged_states(matched_run: PizzaResult) -> None:
    c = matched_run.catch
    assert c is not None and c.impact is not None and c.mode == "matched"
    tr = matched_run.trajectories
    k = int(tr["contact_index"])
    T_t, T_o = tr["T_world_tool"][k], tr["T_world_dough"][k]
    V_t, V_o = tr["V_tool_body"][k], tr["V_dough_body"][k]
    R_t, R_o = T_t[:3, :3], T_o[:3, :3]
    w_t = R_t @ V_t[3:]
    v_hand = R_t @ V_t[:3] + np.cross(w_t, T_o[:3, 3] - T_t[:3, 3])
    dv = R_o @ V_o[:3] - v_hand
    assert float(np.linalg.norm(dv)) == pytest.approx(c.impact.relative_velocity, abs=1e-9)
    spin = float(V_o[5] - R_o[:, 2] @ w_t)
    assert spin == pytest.approx(c.impact.relative_spin, abs=1e-9)
    # energy: translational m |dv|^2 / 2 plus rotational from the principal inertia
    flight = matched_run.flight
    assert flight is not None
    a, cz = flight.dough.principal_inertia(c.t_f)
    dw = V_o[3:] - R_o.T @ w_t
    energy = 0.5 * flight.dough.mass * float(dv @ dv)
    energy += 0.5 * (a * (dw[0] ** 2 + dw[1] ** 2) + cz * dw[2] ** 2)
    assert energy == pytest.approx(c.impact.energy, rel=1e-9, abs=1e-12)
    assert not c.impact.needs_contact_simulation


def test_the_summary_reports_the_new_catch_keys(matched_run: PizzaResult) -> None:
    s = matched_run.summary()["catch"]
    for key in ("mode", "impact", "min_clearance_before_contact", "active_bound", "absorb"):
        assert key in s
    assert set(s["impact"]) >= {"relative_velocity", "relative_spin", "energy"}
    assert set(s["absorb"]) >= {"duration", "mu_required", "limit_usage", "at_rest", "slip"}
    c = matched_run.catch
    assert c is not None and c.active_bound is not None
    assert c.active_bound["side"] in ("none", "lower", "upper")
    # caught only when every holding check passed; otherwise the status says which failed
    gap = c.min_clearance_before_contact
    if c.outcome == "caught":
        assert gap is None or gap >= c.approach_margin
        assert c.limit_usage.within and c.absorb is not None and c.absorb.at_rest
    if gap is not None and gap < c.approach_margin and c.status != "missed":
        assert c.outcome == "collided" and "lower face" in c.outcome_reason
    assert matched_run.status == c.outcome  # the planned toss is ok: the headline is the catch's


#: The synthetic contact: the dough falling 0.6 m/s along the palm's normal and spinning
#: 49 rad/s about it with the hand matched to it (the planned toss's spin at contact).
CONTACT_TWIST_TOOL = np.array([0.0, 0.0, -0.6, 0.0, 0.0, 49.0])


def test_the_run_folder_carries_the_absorb(matched_run: PizzaResult) -> None:
    """The absorb's ticks start at the contact sample, follow the logged tool, and reach the
    animation and Fig. 2b's series (errors against the absorb's plan, phase 2)."""
    from tosscatch.viz.scene import pizza_scene

    a, tr = matched_run.absorb, matched_run.trajectories
    assert a is not None
    k = int(tr["contact_index"])
    assert tr["absorb_t"][0] == pytest.approx(tr["t"][k], abs=1e-12)
    np.testing.assert_allclose(tr["absorb_T_world_tool"][0], tr["T_world_tool"][k], atol=1e-9)
    fingers = tr["finger_points_tool"]
    T = tr["absorb_T_world_tool"]
    expected = T[:, None, :3, 3] + np.einsum("nij,kj->nki", T[:, :3, :3], fingers)
    np.testing.assert_allclose(tr["absorb_finger_points_world"], expected, atol=1e-12)
    s = matched_run.series
    absorb = s["phase"] == 2
    assert absorb.sum() == len(a.t) - 1
    gap = np.linalg.norm(T[1:, :3, 3] - tr["absorb_T_world_tool_planned"][1:, :3, 3], axis=1)
    np.testing.assert_allclose(s["position_error"][absorb], gap, atol=1e-12)
    if len(a.t) > 1:
        scene = pizza_scene(tr)
        assert scene.times[-1] == pytest.approx(float(a.t[-1]))


def _absorb_from_motion() -> tuple[AbsorbResult, Grasp, AbsorbSetup]:
    """A matched contact at the home pose with :data:`CONTACT_TWIST_TOOL` (joint rates
    weighted by the speed limits: the wrist roll carries the spin)."""
    c = home_contact(CONTACT_TWIST_TOOL)
    R = c.g_so[:3, :3]
    truth = DoughState(p=c.g_so[:3, 3], v=R @ c.V_so[:3], R=R, omega=c.V_so[3:], t=0.0)
    setup = AbsorbSetup.of(c.cfg)
    result = absorb_phase(setup, c.robot, c.dough, c.grasp, c.q, c.qd, 0.0, truth)
    return result, c.grasp, setup


@pytest.fixture(scope="module")
def absorbed() -> tuple[AbsorbResult, Grasp, AbsorbSetup]:
    return _absorb_from_motion()


def _angles(R: np.ndarray) -> np.ndarray:
    """Rotation angle between consecutive orientations (N, 3, 3), from the trace [rad]."""
    c = (np.einsum("nij,nij->n", R[:-1], R[1:]) - 1.0) / 2.0
    return np.arccos(np.clip(c, -1.0, 1.0))


def test_the_absorb_brings_the_dough_to_rest(
    absorbed: tuple[AbsorbResult, Grasp, AbsorbSetup],
) -> None:
    a, _, setup = absorbed
    assert a.status == "at_rest" and a.at_rest and not a.slip and a.limit_usage.within
    rest = max(a.translation_time, a.spin_time)
    expected = setup.finger_close_time + rest + setup.hold_time
    assert a.duration == pytest.approx(expected, abs=1.5 / setup.control_rate)
    assert a.spin_time > a.translation_time == setup.absorb_duration  # the spin sets it
    # at rest by finite differences of the logged dough poses over the hold
    dt = float(a.t[1] - a.t[0])
    hold = a.t >= a.t[-1] - setup.hold_time
    v = np.diff(a.g_so[hold, :3, 3], axis=0) / dt
    assert float(np.max(np.linalg.norm(v, axis=1))) < setup.rest_speed
    assert float(np.max(_angles(a.g_so[hold, :3, :3]))) / dt < setup.rest_speed
    # it was moving and spinning at the start: not a dough at rest throughout
    assert np.linalg.norm(a.g_so[1, :3, 3] - a.g_so[0, :3, 3]) / dt > 0.5
    assert _angles(a.g_so[:2, :3, :3])[0] / dt > 45.0
    # the limit usage is the plain ratio of the logged joint speeds; the spin is the wrist's
    vmax = rodyman_right_arm().velocity_limits
    ratio = np.max(np.abs(a.qdot) / vmax, axis=0)
    assert np.allclose(ratio, a.limit_usage.velocity, atol=1e-12)
    assert np.all(ratio <= 1.0) and int(np.argmax(np.abs(a.qdot[0]))) == 6


def test_the_spin_down_is_the_shortest_within_the_planning_coefficient(
    absorbed: tuple[AbsorbResult, Grasp, AbsorbSetup],
) -> None:
    a, grasp, setup = absorbed
    cfg = PizzaConfig()
    robot = rodyman_right_arm(gravity=cfg.gravity)
    dough = make_dough(cfg.dough)
    st = GraspedSystem(robot, dough, grasp, cfg.gravity).initial_state(a.q[0], a.qdot[0])
    R_c = st.g_so[:3, :3]
    assert a.mu_limit == pytest.approx(setup.mu / setup.friction_safety)

    def need(T_w: float) -> float:
        p = AbsorbProfile(R_c @ st.V_so[:3], st.V_so[3:], 0.0, setup.finger_close_time,
                          a.translation_time, T_w)  # fmt: skip
        t = np.linspace(0.0, p.rest_time, 400)
        m = motion_of(robot, a.q[0], grasp, dough, p, t, cfg.gravity)
        return min_friction_along(grasp, m.F_o, setup.torsional_friction).mu

    assert need(a.spin_time) <= a.mu_limit * 1.01
    assert need(a.spin_time / 1.12) > a.mu_limit  # the search's tolerance is 5 %
    assert a.mu_required < setup.mu  # executed, against the fingers' own mu


def test_the_closed_form_spin_down_is_exact_for_a_level_pure_spin() -> None:
    """Level palm, no translation: every finger's normal force is m g / 3 and the torque is
    all friction, so at the closed-form duration the exact requirement is the coefficient."""
    cfg = PizzaConfig()
    robot = rodyman_right_arm(gravity=cfg.gravity)
    dough = make_dough(cfg.dough)
    grasp = make_toss_grasp(cfg, dough)
    q = np.array(DEFAULT_Q0)
    R_c = (robot.fk(q) @ grasp.g_to)[:3, :3]
    p = AbsorbProfile(np.zeros(3), np.array([0.0, 0.0, 30.0]), 0.0, 0.0, 0.3, 1.0)
    mu = 0.5
    T_w = spin_duration_bound(dough, grasp, p, R_c, cfg.gravity, mu, 0.005)
    level = AbsorbProfile(p.v_c_world, p.w_c_body, 0.0, 0.0, 0.3, T_w)
    m = motion_of(robot, q, grasp, dough, level, np.linspace(0.0, T_w, 200), cfg.gravity)
    req = min_friction_along(grasp, m.F_o, 0.005).mu
    tilt = math.degrees(math.acos(min(1.0, R_c[2, 2])))
    assert req == pytest.approx(mu, rel=0.02 + 0.02 * tilt), tilt


def test_the_trapezoid_is_a_smooth_unit_step() -> None:
    x = np.linspace(0.0, 1.0, 2001)
    P = np.array([trapezoid_step(float(u))[0] for u in x])
    dP = np.array([trapezoid_step(float(u))[1] for u in x])
    assert P[0] == 0.0 and P[-1] == pytest.approx(1.0, abs=1e-12)
    fd = np.gradient(P, x)
    assert np.max(np.abs(fd[1:-1] - dP[1:-1])) < 1e-3  # P' is the derivative of P
    assert np.max(dP) == pytest.approx(4.0 / 3.0)  # 1 / (1 - r) at r = 1/4
    assert np.max(np.abs(np.diff(dP))) < 1e-2  # continuous (no jump of the torque)


def _polygon_feasible(grasp: Grasp, F_o: np.ndarray, mu: float, gamma: float, inner: bool) -> bool:
    """Finger forces within a polygonal friction cone with 16 edges (LP, HiGHS).

    ``inner``: the polygon inscribed in the circle of radius ``mu f_z`` (feasible here means
    feasible in the cone); else circumscribed (infeasible here means infeasible in the cone).
    """
    k = grasp.D.shape[0] // 4
    edges = 16
    phi = 2.0 * math.pi * np.arange(edges) / edges
    scale = math.cos(math.pi / edges) if inner else 1.0
    rows = []
    for i in range(k):
        for p in phi:  # cos p f_x + sin p f_y <= scale mu f_z
            r = np.zeros(4 * k)
            r[4 * i : 4 * i + 3] = [math.cos(p), math.sin(p), -scale * mu]
            rows.append(r)
        for sign in (1.0, -1.0):  # |m_z| <= gamma f_z
            r = np.zeros(4 * k)
            r[4 * i + 2], r[4 * i + 3] = -gamma, sign
            rows.append(r)
    res = linprog(
        np.zeros(4 * k), A_ub=np.array(rows), b_ub=np.zeros(len(rows)), A_eq=grasp.D.T,
        b_eq=F_o, bounds=[(None, None)] * (4 * k), method="highs",
    )  # fmt: skip
    return bool(res.status == 0)


def test_the_absorb_friction_is_bracketed_by_two_polygonal_cones(
    absorbed: tuple[AbsorbResult, Grasp, AbsorbSetup],
) -> None:
    a, grasp, setup = absorbed
    mu = a.mu_required
    assert 0.0 < mu < setup.mu
    gamma = setup.torsional_friction
    # every logged wrench fits the inscribed polygon at mu / cos(pi / 16) (a bit above mu)
    above = mu * 1.001 / math.cos(math.pi / 16)
    assert all(_polygon_feasible(grasp, F, above, gamma, inner=True) for F in a.F_o)
    # and some logged wrench does not fit the circumscribed polygon just below mu
    below = mu * 0.99
    assert not all(_polygon_feasible(grasp, F, below, gamma, inner=False) for F in a.F_o)


def test_the_catch_time_note_compares_costs_of_the_plans_own_mode(matched_run: PizzaResult) -> None:
    """The paper-t_f comparison uses the first plan's end conditions (matched): at our t_f its
    J equals the plan's own translation cost (two code paths: the planner's and the closed
    form fed with the catch point's derivatives), and it is measured from the release, not
    from the first plan's start after the separation brake."""
    c = matched_run.catch
    assert c is not None and c.first_plan_cost_at_paper_t_f is not None
    cmp = c.first_plan_cost_at_paper_t_f
    first = matched_run.flight.first_plan
    assert first is not None and first.problem.mode == "matched"
    assert cmp.cost_ours == pytest.approx(first.cost_translation, rel=1e-9)
    brake = matched_run.flight.first_plan_time - c.t_release
    assert brake > 0.0 and cmp.plan_start_after_release == pytest.approx(brake, abs=1e-12)
    assert cmp.flight_time_ours == pytest.approx(brake + float(first.t_f), abs=1e-12)
    # the paper's t_f (0.729 s) is before the planned toss's 1.6 s release: not compared
    assert cmp.flight_time_paper < 0.0 and math.isnan(cmp.cost_paper_t_f)
    note = next(n for n in matched_run.summary()["differences_from_paper"] if "Catch time" in n)
    assert "no catch time of our toss" in note and f"{brake:.4f} s after it" in note
