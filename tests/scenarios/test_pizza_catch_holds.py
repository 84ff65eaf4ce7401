"""The catch that holds the dough (issue 14): impact at contact, clearance, absorb, statuses.

Contracts: the summary's impact is the one recomputed from the run folder's logged tool and
dough states at the contact sample (relative velocity, spin, and the energy from the dough's
mass and principal inertia, not its mass matrix); the absorb from a moving grasp ends at rest
(by finite differences of the logged dough poses, not the DAE's twist) with the logged
finger wrenches inside the friction cones bracketed by two independent linear programs
(an inscribed and a circumscribed polygonal cone); its limit usage is the logged joints'
plain ratios; ``caught`` is refused by each of the checks that can fail.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import linprog

from tosscatch.bodies import DoughState
from tosscatch.grasp import Grasp, GraspedSystem
from tosscatch.robots import rodyman_right_arm
from tosscatch.scenarios.pizza import PizzaConfig, PizzaResult, make_dough, run_pizza
from tosscatch.scenarios.pizza.absorb import AbsorbResult, AbsorbSetup, absorb_phase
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


def _absorb_from_motion() -> tuple[AbsorbResult, Grasp, AbsorbSetup]:
    """A matched contact at the home pose: the dough falling 0.4 m/s, spinning 3 rad/s."""
    cfg = PizzaConfig()
    robot = rodyman_right_arm(gravity=cfg.gravity)
    dough = make_dough(cfg.dough)
    grasp = make_toss_grasp(cfg, dough)
    q = np.array(DEFAULT_Q0)
    qd = np.linalg.pinv(robot.body_jacobian(q)) @ np.array([0.0, 0.0, -0.4, 0.0, 0.0, 3.0])
    st = GraspedSystem(robot, dough, grasp, cfg.gravity).initial_state(q, qd, t=0.0)
    R = st.g_so[:3, :3]
    truth = DoughState(p=st.g_so[:3, 3], v=R @ st.V_so[:3], R=R, omega=st.V_so[3:], t=0.0)
    setup = AbsorbSetup.of(cfg)
    return absorb_phase(setup, robot, dough, grasp, q, qd, 0.0, truth), grasp, setup


@pytest.fixture(scope="module")
def absorbed() -> tuple[AbsorbResult, Grasp, AbsorbSetup]:
    return _absorb_from_motion()


def test_the_absorb_brings_the_dough_to_rest(
    absorbed: tuple[AbsorbResult, Grasp, AbsorbSetup],
) -> None:
    a, _, setup = absorbed
    assert a.status == "at_rest" and a.at_rest and not a.slip
    expected = setup.finger_close_time + setup.absorb_duration + setup.hold_time
    assert a.duration == pytest.approx(expected, abs=1.5 / setup.control_rate)
    # at rest by finite differences of the logged dough positions over the hold
    dt = float(a.t[1] - a.t[0])
    hold = a.t >= a.t[-1] - setup.hold_time
    v = np.diff(a.g_so[hold, :3, 3], axis=0) / dt
    assert float(np.max(np.linalg.norm(v, axis=1))) < setup.rest_speed
    # it was moving at the start: the test is not of a dough at rest throughout
    v0 = np.linalg.norm(a.g_so[1, :3, 3] - a.g_so[0, :3, 3]) / dt
    assert v0 > 0.3
    # the limit usage is the plain ratio of the logged joint speeds
    vmax = rodyman_right_arm().velocity_limits
    ratio = np.max(np.abs(a.qdot) / vmax, axis=0)
    assert np.allclose(ratio, a.limit_usage.velocity, atol=1e-12)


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
