"""The absorb's projected residual compares the true dough and the grasp's as one motion.

The dough's yaw in the hand is arbitrary, so the grasp's frame and the true dough's differ
about the normal; the same rigid motion seen from both must give a zero twist residual, and
a known relative velocity and spin their norm.
"""

from __future__ import annotations

import numpy as np
import pytest

from tosscatch.bodies import DoughState
from tosscatch.grasp import GraspState
from tosscatch.lie import exp_so3
from tosscatch.scenarios.pizza.absorb import _residual


def _states(
    yaw: float, offset: np.ndarray, dv: np.ndarray, dw: np.ndarray
) -> tuple[GraspState, DoughState]:
    R_true = exp_so3(np.array([0.02, -0.01, 0.4]))
    p_true = np.array([0.3, -0.1, 1.2])
    v_true, w_true_world = np.array([-0.1, 0.05, -0.8]), np.array([0.3, -0.7, 51.0])
    R_g = R_true @ exp_so3(np.array([0.0, 0.0, yaw]))  # the same normal, another yaw
    p_g = p_true + offset
    v_g = v_true + np.cross(w_true_world, offset) - dv  # the rigid field at p_g, less dv
    g_so = np.eye(4)
    g_so[:3, :3], g_so[:3, 3] = R_g, p_g
    V_so = np.concatenate((R_g.T @ v_g, R_g.T @ (w_true_world - dw)))
    truth = DoughState(p_true, v_true, R_true, R_true.T @ w_true_world)
    return GraspState(g_so, V_so, np.zeros(7), np.zeros(7)), truth


@pytest.mark.parametrize("yaw", [0.0, -1.314, 2.5])
def test_one_rigid_motion_has_no_twist_residual(yaw: float) -> None:
    offset = np.array([0.0008, -0.0005, 0.0002])
    residual = _residual(*_states(yaw, offset, np.zeros(3), np.zeros(3)))
    assert residual["twist"] < 1e-12
    assert residual["position_m"] == pytest.approx(float(np.linalg.norm(offset)), abs=1e-15)
    assert residual["angle_deg"] < 1e-6


def test_a_relative_motion_is_its_norm_in_any_yaw() -> None:
    dv, dw = np.array([0.03, -0.02, 0.01]), np.array([0.5, 0.0, -0.26])
    expected = float(np.linalg.norm(np.concatenate((dv, dw))))
    for yaw in (0.0, 0.9, -2.0):
        residual = _residual(*_states(yaw, np.zeros(3), dv, dw))
        assert residual["twist"] == pytest.approx(expected, rel=1e-12)


def test_the_dough_is_grasped_where_it_lands() -> None:
    """The landed grasp keeps the true dough's in-plane offset and yaw on the hand and the
    fingers where they are on the hand; only the height (and tilt) are projected away."""
    from tosscatch.bodies import Dough
    from tosscatch.grasp import contact_frames_under_disc, make_grasp
    from tosscatch.scenarios.pizza.absorb import landed_grasp

    dough = Dough(mass=0.4, radius=0.15, thickness=0.01)
    g_to = np.eye(4)
    g_to[2, 3] = 0.025
    nominal = make_grasp(contact_frames_under_disc(0.15, 0.01), g_to, dough_radius=0.15)
    g_st = np.eye(4)
    g_st[:3, :3], g_st[:3, 3] = exp_so3(np.array([0.1, -0.3, 2.0])), [0.2, 0.4, 1.1]
    yaw, offset = -1.3, np.array([0.0009, -0.0004, 0.0006])  # lands 0.6 mm high
    rel = np.eye(4)
    rel[:3, :3] = exp_so3(np.array([0.002, -0.001, 0.0])) @ exp_so3(np.array([0.0, 0.0, yaw]))
    rel[:3, 3] = g_to[:3, 3] + offset
    T_true = g_st @ rel
    truth = DoughState(T_true[:3, 3], np.zeros(3), T_true[:3, :3], np.zeros(3))
    landed = landed_grasp(nominal, g_st, truth, float(dough.radius or 0.0))
    np.testing.assert_allclose(landed.g_tf, nominal.g_tf, atol=1e-12)  # the fingers stay
    np.testing.assert_allclose(landed.g_to[:2, 3], offset[:2], atol=1e-12)
    assert landed.g_to[2, 3] == pytest.approx(0.025)
    R = landed.g_to[:3, :3]
    assert np.arctan2(R[1, 0], R[0, 0]) == pytest.approx(yaw, abs=1e-5)
    np.testing.assert_allclose(R[:, 2], [0.0, 0.0, 1.0], atol=1e-12)
    g_so = g_st @ landed.g_to
    state = GraspState(g_so, np.zeros(6), np.zeros(7), np.zeros(7))
    residual = _residual(state, truth)
    assert residual["position_m"] == pytest.approx(offset[2], abs=1e-12)
