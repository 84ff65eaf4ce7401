"""The combined DAE (Satici eqs. (9)-(11)): KKT vs eq. (10), rigid holding, energy, integrator."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from grasp_support import make_system, random_arm_state

from tosscatch.errors import GraspError
from tosscatch.grasp import GraspedSystem, GraspState, distribute_wrench


@pytest.fixture(scope="module")
def system() -> GraspedSystem:
    return make_system()


@pytest.mark.parametrize("seed", range(4))
def test_lambda_of_eq10_equals_the_kkt_solution_of_eq11(system, seed: int) -> None:
    rng = np.random.default_rng(seed)
    q, qdot = random_arm_state(rng, speed=2.0)
    state = system.initial_state(q, qdot)
    terms = system.terms(state)
    tau = rng.normal(size=7) * 10.0
    sol = system.solve(terms, tau)
    lam10 = system.contact_forces_eq10(terms, tau)
    np.testing.assert_allclose(sol.Lambda, lam10, rtol=1e-9, atol=1e-9)
    # and the solution satisfies both block rows of eq. (11)
    T = np.concatenate((np.zeros(6), tau))
    np.testing.assert_allclose(
        terms.M @ sol.Vdot + terms.Phi, T + terms.A.T @ sol.Lambda, atol=1e-9
    )
    np.testing.assert_allclose(terms.A @ sol.Vdot + terms.chi, 0.0, atol=1e-9)


def test_dough_terms_agree_with_the_dough_model(system) -> None:
    """The fast M_o / phi_o used in the loop equal Dough.mass_matrix / bias_wrench."""
    for variable in (False, True):
        sysm = make_system(variable_shape=variable)
        rng = np.random.default_rng(5)
        state = sysm.initial_state(*random_arm_state(rng), t=0.03)
        terms = sysm.terms(state)
        np.testing.assert_allclose(terms.M_o, sysm.dough.mass_matrix(0.03), atol=1e-15)
        phi = sysm.dough.bias_wrench(state.g_so[:3, :3], state.V_so, 0.03, 9.81)
        np.testing.assert_allclose(terms.phi_o, phi, atol=1e-12)


def test_with_gravity_compensation_hand_and_dough_move_as_one_rigid_body(system) -> None:
    """Projection off: the DAE alone keeps g_so = g_st(q) g_to (drift only from RK4)."""
    rng = np.random.default_rng(11)
    q, qdot = random_arm_state(rng, speed=1.5)
    state = system.initial_state(q, qdot)
    worst = 0.0
    for _ in range(300):  # 0.3 s at 1 kHz
        state, _ = system.step(state, system.holding_torques(state), 1e-3, project=False)
        vel, pose = system.residuals(state)
        worst = max(worst, vel, pose)
    assert worst < 1e-8
    g_expected = system.robot.fk(state.q) @ system.grasp.g_to
    np.testing.assert_allclose(state.g_so, g_expected, atol=1e-8)
    assert np.linalg.norm(state.q - q) > 0.1  # it really moved


def test_gravity_compensation_holds_the_system_at_rest(system) -> None:
    rng = np.random.default_rng(12)
    q, _ = random_arm_state(rng)
    state = system.initial_state(q)
    for _ in range(100):
        state, _ = system.step(state, system.holding_torques(state), 1e-3)
    assert np.abs(state.qdot).max() < 1e-9
    assert np.abs(state.V_so).max() < 1e-9


@pytest.mark.parametrize("project", [False, True])
def test_energy_is_conserved_without_gravity_and_torques(project: bool) -> None:
    sysm = make_system(gravity=0.0)
    rng = np.random.default_rng(13)
    q, qdot = random_arm_state(rng, speed=3.0)
    state = sysm.initial_state(q, qdot)
    E0 = sysm.energy(state)
    for _ in range(300):
        state, _ = sysm.step(state, np.zeros(7), 1e-3, project=project)
    assert abs(sysm.energy(state) - E0) < 1e-8 * E0


def test_rkmk4_drift_of_one_step_is_fifth_order(system) -> None:
    """Halving the step divides the one-step constraint drift by ~2^5 (RKMK4 local error)."""
    rng = np.random.default_rng(14)
    q, qdot = random_arm_state(rng, speed=3.0)
    state = system.initial_state(q, qdot)
    tau = rng.normal(size=7) * 5.0
    drifts = []
    for h in (4e-3, 2e-3):
        _, report = system.step(state, tau, h)
        drifts.append(report.velocity_drift)
    assert drifts[0] / drifts[1] > 20.0


def test_one_step_error_against_a_fine_reference_is_fifth_order(system) -> None:
    """Error of one step vs 128 tiny steps: halving h divides it by ~2^5 (RKMK4)."""
    rng = np.random.default_rng(15)
    q, qdot = random_arm_state(rng, speed=3.0)
    state = system.initial_state(q, qdot)
    tau = rng.normal(size=7) * 5.0
    errors = []
    for h in (4e-3, 2e-3):
        coarse, _ = system.step(state, tau, h, project=False)
        fine = state
        for _ in range(128):
            fine, _ = system.step(fine, tau, h / 128, project=False)
        pose = pin.log6(pin.SE3(np.linalg.inv(fine.g_so) @ coarse.g_so)).vector
        errors.append(np.linalg.norm(pose) + np.linalg.norm(coarse.qdot - fine.qdot))
    assert errors[1] < 1e-5
    assert errors[0] / errors[1] > 20.0


def test_non_finite_torques_give_a_non_finite_state_not_an_exception(system) -> None:
    state = system.initial_state(random_arm_state(np.random.default_rng(1))[0])
    with np.errstate(all="ignore"):
        bad, report = system.step(state, np.full(7, np.inf), 1e-3)
    assert not np.all(np.isfinite(bad.g_so))
    assert report.velocity_drift == np.inf


def test_gravity_must_match_the_robot() -> None:
    sysm = make_system()
    with pytest.raises(GraspError) as info:
        GraspedSystem(sysm.robot, sysm.dough, sysm.grasp, gravity=3.0)
    assert info.value.field == "gravity"


def test_finger_forces_realise_the_wrench_and_share_a_vertical_load_equally(system) -> None:
    F = np.array([0.0, 0.0, 12.0, 0.0, 0.0, 0.0])
    forces = distribute_wrench(system.grasp, F, mu=0.8, gamma=0.005)
    assert forces.wrench_residual < 1e-12
    np.testing.assert_allclose(forces.normal, 4.0, atol=1e-12)
    np.testing.assert_allclose(forces.lam[:, [0, 1, 3]], 0.0, atol=1e-12)
    assert forces.friction_ok(0.8, 0.005)


def test_finger_forces_under_a_yaw_torque_use_tangential_forces(system) -> None:
    """Yaw torque M_z with load F_z: each finger carries ~M_z / (3 rho r) tangentially."""
    F = np.array([0.0, 0.0, 12.0, 0.0, 0.0, 1.08])
    forces = distribute_wrench(system.grasp, F, mu=0.8, gamma=0.005)
    assert forces.wrench_residual < 1e-12
    tangential = np.hypot(forces.lam[:, 0], forces.lam[:, 1])
    np.testing.assert_allclose(tangential, 1.08 / (3 * 0.09), rtol=0.02)
    assert not forces.friction_ok(0.8, 0.005)  # 4 N tangential on 4 N normal
    assert forces.friction_ok(1.2, 0.005)


def test_a_pulling_finger_shows_as_negative_normal_force(system) -> None:
    F = np.array([0.0, 0.0, -5.0, 0.0, 0.0, 0.0])  # the dough pulled down harder than g
    forces = distribute_wrench(system.grasp, F, mu=0.8, gamma=0.005)
    assert np.all(forces.normal < 0.0)
    assert not forces.friction_ok(10.0, 1.0)


@pytest.mark.parametrize("seed", range(3))
def test_dae_equals_pinocchio_aba_of_the_arm_with_the_dough_as_rigid_payload(seed: int) -> None:
    """Independent check: the dough welded to the hand is an extra body on the last link.

    Pinocchio's ABA on that augmented model must give the same joint accelerations as the
    constrained DAE of Satici eq. (11) (constant-inertia dough, the fingers holding it).
    """
    sysm = make_system()
    robot, dough, grasp = sysm.robot, sysm.dough, sysm.grasp
    model = robot.model.copy()
    tool = model.frames[robot.frame_id("tool")]
    placement = tool.placement * pin.SE3(grasp.g_to[:3, :3], grasp.g_to[:3, 3])
    body = pin.Inertia(dough.mass, np.zeros(3), dough.inertia(0.0))
    model.appendBodyToJoint(tool.parentJoint, body, placement)
    data = model.createData()
    rng = np.random.default_rng(40 + seed)
    q, qdot = random_arm_state(rng, speed=2.0)
    tau = rng.normal(size=7) * 10.0
    state = sysm.initial_state(q, qdot)
    sol = sysm.solve(sysm.terms(state), tau)
    qddot_ref = pin.aba(model, data, q, qdot, tau)
    np.testing.assert_allclose(sol.Vdot[6:], qddot_ref, rtol=1e-9, atol=1e-9)


def test_the_state_caches_do_not_change_a_control_tick() -> None:
    """A tracking tick (the terms at the state and at a look-ahead state, then two steps)
    with the two-entry caches warm gives, bit for bit, what a system evaluated from cold
    caches at every call gives: a cache hit is only ever the same state's terms."""
    system = make_system(variable_shape=True)
    rng = np.random.default_rng(4)
    state = system.initial_state(*random_arm_state(rng, speed=2.0), t=0.02)
    tau = 5.0 * rng.normal(size=7)

    def tick(cold: bool) -> tuple[np.ndarray, ...]:
        s = state
        out = []
        for _ in range(3):
            if cold:
                system.clear_cache()
            terms = system.terms(s)
            # states that share all but one field with s: a cache must tell them apart
            for probe in (
                GraspState(s.g_so, -s.V_so, s.q, -s.qdot, s.t),
                GraspState(s.g_so, s.V_so, s.q, s.qdot, s.t + 0.01),
            ):
                if cold:
                    system.clear_cache()
                out.append(system.solve(system.terms(probe), tau).Vdot)
            if cold:
                system.clear_cache()
            mid = system.predict_euler(s, tau, 5e-4)
            if cold:
                system.clear_cache()
            out.append(system.solve(system.terms(mid), tau).Vdot)
            out.append(system.solve(terms, tau).F_o)
            for _ in range(2):
                if cold:
                    system.clear_cache()
                s, _ = system.step(s, tau, 5e-4)
            out.extend((s.g_so, s.V_so, s.q, s.qdot))
        return tuple(out)

    cold = tick(cold=True)
    system.clear_cache()
    warm = tick(cold=False)
    for a, b in zip(cold, warm, strict=True):
        np.testing.assert_array_equal(a, b)
