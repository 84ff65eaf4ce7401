"""Soft-finger constraints: A, chi (against finite differences), row selection, bad layouts."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from grasp_support import (
    RADIUS,
    THICKNESS,
    grasp_offset,
    make_system,
    random_arm_state,
    random_pose,
)

from tosscatch.errors import GraspError
from tosscatch.grasp import (
    SOFT_FINGER_BASIS,
    constraint_bias,
    constraint_matrix,
    contact_frames_under_disc,
    make_grasp,
    object_contact_map,
    select_independent_rows,
)
from tosscatch.lie import adjoint_inv, bracket


def _paper_A(grasp, g_so, g_st, J):
    """Satici Sec. II finger by finger: rows B^T [Ad^-1_{g_oc_i}, -Ad^-1_{g_tc_i} J]."""
    rows = []
    for i in range(grasp.k):
        g_tc = np.linalg.inv(g_st) @ g_so @ grasp.g_oc[i]
        rows.append(
            SOFT_FINGER_BASIS.T @ np.hstack((adjoint_inv(grasp.g_oc[i]), -adjoint_inv(g_tc) @ J))
        )
    return np.vstack(rows)


def _paper_chi(grasp, g_so, V_so, g_st, V_st, Jdot_qdot):
    """Satici eq. (3) finger by finger, with [x, y] = ad(x) y and Ad^-1_{g_tc} = Ad_{g_ct}."""
    out = []
    for i in range(grasp.k):
        g_tc = np.linalg.inv(g_st) @ g_so @ grasp.g_oc[i]
        Ad_ct = adjoint_inv(g_tc)
        term = bracket(adjoint_inv(grasp.g_oc[i]) @ V_so, Ad_ct @ V_st) - Ad_ct @ Jdot_qdot
        out.append(SOFT_FINGER_BASIS.T @ term)
    return np.concatenate(out)


@pytest.fixture(scope="module")
def system():
    return make_system()


def test_soft_finger_basis_transmits_forces_and_normal_torque() -> None:
    B = SOFT_FINGER_BASIS
    assert B.shape == (6, 4)
    np.testing.assert_array_equal(B[:3, :3], np.eye(3))
    np.testing.assert_array_equal(B[3:, 3], [0.0, 0.0, 1.0])
    assert np.linalg.matrix_rank(B) == 4


@pytest.mark.parametrize("seed", range(4))
def test_compact_A_and_chi_equal_the_paper_finger_by_finger_form(system, seed: int) -> None:
    rng = np.random.default_rng(seed)
    q, qdot = random_arm_state(rng)
    robot, grasp = system.robot, system.grasp
    g_so, V_so = random_pose(rng), rng.normal(size=6)
    g_st, J = robot.fk(q), robot.body_jacobian(q)
    Jdq = robot.body_jacobian_dot(q, qdot) @ qdot
    np.testing.assert_allclose(
        constraint_matrix(grasp, g_so, g_st, J), _paper_A(grasp, g_so, g_st, J), atol=1e-12
    )
    np.testing.assert_allclose(
        constraint_bias(grasp, g_so, V_so, g_st, J @ qdot, Jdq),
        _paper_chi(grasp, g_so, V_so, g_st, J @ qdot, Jdq),
        atol=1e-11,
    )


@pytest.mark.parametrize("seed", range(6))
def test_chi_is_the_time_derivative_of_A_along_the_motion(system, seed: int) -> None:
    """chi = (dA/dt) V with V held fixed: central differences of A(t) V on SE(3) x R^7."""
    rng = np.random.default_rng(100 + seed)
    robot, grasp = system.robot, system.grasp
    q, qdot = random_arm_state(rng, speed=2.0)
    g_so, V_so = random_pose(rng), rng.normal(size=6) * 2.0
    V = np.concatenate((V_so, qdot))

    def A_V(s: float) -> np.ndarray:
        qs = q + s * qdot
        gs = g_so @ pin.exp6(pin.Motion(s * V_so)).homogeneous
        return constraint_matrix(grasp, gs, robot.fk(qs), robot.body_jacobian(qs)) @ V

    h = 1e-5
    fd = (A_V(h) - A_V(-h)) / (2.0 * h)
    J = robot.body_jacobian(q)
    chi = constraint_bias(
        grasp, g_so, V_so, robot.fk(q), J @ qdot, robot.body_jacobian_dot(q, qdot) @ qdot
    )
    np.testing.assert_allclose(chi, fd, atol=1e-7 * max(1.0, np.abs(chi).max()))


def test_the_dough_resting_in_the_hand_satisfies_A_V_zero(system) -> None:
    rng = np.random.default_rng(7)
    q, qdot = random_arm_state(rng)
    state = system.initial_state(q, qdot)
    robot = system.robot
    A = constraint_matrix(system.grasp, state.g_so, robot.fk(q), robot.body_jacobian(q))
    assert np.linalg.norm(A @ np.concatenate((state.V_so, qdot))) < 1e-12
    assert np.linalg.matrix_rank(A) == 6


def _row_space_projector(M: np.ndarray) -> np.ndarray:
    U, s, _ = np.linalg.svd(M.T, full_matrices=False)
    U = U[:, s > 1e-10 * s[0]]
    return U @ U.T


def test_selected_rows_span_the_same_constraint_space_as_all_rows(system) -> None:
    grasp = system.grasp
    assert len(grasp.rows) == 6
    rng = np.random.default_rng(3)
    q, _ = random_arm_state(rng)
    A = constraint_matrix(
        grasp, random_pose(rng), system.robot.fk(q), system.robot.body_jacobian(q)
    )
    np.testing.assert_allclose(
        _row_space_projector(A[list(grasp.rows)]), _row_space_projector(A), atol=1e-10
    )


def test_the_paper_selection_is_independent_and_spans_the_same_space() -> None:
    """Satici Sec. VII: all rows of finger 1 and the z rows of fingers 2 and 3."""
    g_oc = contact_frames_under_disc(RADIUS, THICKNESS)
    paper = (0, 1, 2, 3, 6, 10)
    grasp = make_grasp(g_oc, grasp_offset(), rows=paper)
    assert grasp.rows == paper
    D = object_contact_map(g_oc)
    np.testing.assert_allclose(
        _row_space_projector(D[list(paper)]), _row_space_projector(D), atol=1e-10
    )


@pytest.mark.parametrize("count", [3, 4, 5])
def test_row_selection_finds_rank_six_for_any_ring_of_fingers(count: int) -> None:
    D = object_contact_map(contact_frames_under_disc(RADIUS, THICKNESS, count=count))
    rows = select_independent_rows(D)
    assert len(rows) == 6
    assert np.linalg.matrix_rank(D[list(rows)]) == 6


def test_two_fingers_do_not_fix_the_dough() -> None:
    g_oc = contact_frames_under_disc(RADIUS, THICKNESS, count=2)
    with pytest.raises(GraspError, match="rank 5 < 6") as info:
        make_grasp(g_oc, grasp_offset())
    assert info.value.field == "fingers"


def test_collinear_fingers_do_not_fix_the_dough() -> None:
    g_oc = np.tile(np.eye(4), (3, 1, 1))
    g_oc[:, 0, 3] = [-0.05, 0.0, 0.05]
    with pytest.raises(GraspError) as info:
        make_grasp(g_oc, grasp_offset())
    assert info.value.field == "fingers"


def test_fingers_outside_the_dough_are_rejected() -> None:
    g_oc = contact_frames_under_disc(RADIUS, THICKNESS)
    g_oc[1, 0, 3] = 0.3
    with pytest.raises(GraspError, match="outside the dough") as info:
        make_grasp(g_oc, grasp_offset(), dough_radius=RADIUS)
    assert info.value.field == "fingers"


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"count": 0}, "fingers.count"),
        ({"radius_fraction": 1.5}, "fingers.radius_fraction"),
        ({"radius_fraction": 0.0}, "fingers.radius_fraction"),
    ],
)
def test_bad_layout_parameters_name_the_field(kwargs, field: str) -> None:
    with pytest.raises(GraspError) as info:
        contact_frames_under_disc(RADIUS, THICKNESS, **kwargs)
    assert info.value.field == field


def test_dependent_explicit_rows_are_rejected() -> None:
    g_oc = contact_frames_under_disc(RADIUS, THICKNESS)
    with pytest.raises(GraspError) as info:
        make_grasp(g_oc, grasp_offset(), rows=(2, 6, 10, 0, 4, 8))  # no torque rows
    assert info.value.field == "rows"
