"""MuJoCo's poses and velocities against ours, checked on MuJoCo's own motion.

A free body is stepped in MuJoCo without gravity or contact; the finite differences of its
poses (world position, rotation on the manifold) must equal the body twist our conversion
reads from ``qvel``, and ``mj_objectVelocity`` (after ``mj_forward``) must give the same
twist in its ``[w; v]`` order. The issue's facts are checked as stated: ``qvel`` is
``[linear world; angular body]``, ``mj_objectVelocity`` is stale right after ``mj_step``,
and ``mjOBJ_BODY`` reports at the centre of mass in principal axes while ``mjOBJ_XBODY``
reports in the body frame.
"""

from __future__ import annotations

import numpy as np
import pytest

from manifold_support import random_pose as _random_pose
from tosscatch.lie import log_so3
from tosscatch.validation.frames import (
    body_twist_from_free_qvel,
    body_twist_from_object_velocity,
    free_qpos_from_pose,
    free_qvel_from_body_twist,
    pose_from_free_qpos,
)

mujoco = pytest.importorskip("mujoco")

_XML = """<mujoco><option timestep="{h}" gravity="0 0 {g}" integrator="{integrator}"/>
<worldbody><body name="b"><freejoint/>
<inertial pos="{ipos}" quat="{iquat}" mass="0.4" diaginertia="0.002 0.003 0.0045"/>
<geom type="sphere" size="0.01" contype="0" conaffinity="0"/></body></worldbody></mujoco>"""


def _model(
    h: float = 1e-6,
    g: float = 0.0,
    ipos: str = "0 0 0",
    iquat: str = "1 0 0 0",
    integrator: str = "RK4",
) -> tuple[object, object]:
    xml = _XML.format(h=h, g=g, ipos=ipos, iquat=iquat, integrator=integrator)
    m = mujoco.MjModel.from_xml_string(xml)
    return m, mujoco.MjData(m)


@pytest.mark.parametrize("seed", range(5))
def test_body_twist_matches_finite_differences_of_mujoco_poses(seed: int) -> None:
    rng = np.random.default_rng(seed)
    m, d = _model()
    T0 = _random_pose(rng)
    V = rng.normal(size=6) * np.array([1, 1, 1, 5, 5, 5])
    d.qpos[:] = free_qpos_from_pose(T0)
    d.qvel[:] = free_qvel_from_body_twist(T0[:3, :3], V)
    mujoco.mj_forward(m, d)
    assert np.allclose(pose_from_free_qpos(d.qpos), T0, atol=1e-12)
    mujoco.mj_step(m, d)
    T1 = pose_from_free_qpos(d.qpos)
    h = m.opt.timestep
    v_fd = T0[:3, :3].T @ (T1[:3, 3] - T0[:3, 3]) / h  # body axes
    w_fd = log_so3(T0[:3, :3].T @ T1[:3, :3]) / h  # body axes, on the manifold
    assert np.allclose(np.concatenate((v_fd, w_fd)), V, rtol=1e-4, atol=1e-4)
    # qvel is [linear world; angular body]: the conversion reads our twist back
    assert np.allclose(body_twist_from_free_qvel(T1[:3, :3], d.qvel), V, rtol=1e-4, atol=1e-4)


def test_object_velocity_is_angular_first_and_current_only_after_forward() -> None:
    rng = np.random.default_rng(7)
    m, d = _model(h=1e-3, g=-9.81, integrator="Euler")  # the contact phases' integrator
    T0 = _random_pose(rng)
    V = rng.normal(size=6)
    d.qpos[:] = free_qpos_from_pose(T0)
    d.qvel[:] = free_qvel_from_body_twist(T0[:3, :3], V)
    mujoco.mj_forward(m, d)
    res = np.empty(6)
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, 1, res, 1)
    assert np.allclose(body_twist_from_object_velocity(res), V, atol=1e-12)
    assert np.allclose(res[:3], V[3:]) and np.allclose(res[3:], V[:3])  # [w; v]
    for _ in range(10):  # gravity changes the velocity at every step
        mujoco.mj_step(m, d)
    T = pose_from_free_qpos(d.qpos)
    now = body_twist_from_free_qvel(T[:3, :3], d.qvel)
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, 1, res, 1)
    assert not np.allclose(body_twist_from_object_velocity(res), now, atol=1e-6)  # stale
    mujoco.mj_forward(m, d)
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, 1, res, 1)
    assert np.allclose(body_twist_from_object_velocity(res), now, atol=1e-10)


def test_objbody_is_the_centre_of_mass_in_principal_axes_xbody_the_body_frame() -> None:
    """With the inertial frame offset and turned, only XBODY reports the body frame."""
    rng = np.random.default_rng(3)
    c, s = np.cos(0.3), np.sin(0.3)
    m, d = _model(ipos="0.1 0.02 -0.03", iquat=f"{c} 0 0 {s}")
    T0 = _random_pose(rng)
    V = rng.normal(size=6)
    d.qpos[:] = free_qpos_from_pose(T0)
    d.qvel[:] = free_qvel_from_body_twist(T0[:3, :3], V)
    mujoco.mj_forward(m, d)
    res = np.empty(6)
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, 1, res, 1)
    assert np.allclose(body_twist_from_object_velocity(res), V, atol=1e-12)
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, 1, res, 1)
    # at the centre of mass r (body frame), in the principal axes R_i (a turn about z)
    r = np.array([0.1, 0.02, -0.03])
    R_i = np.array([[c * c - s * s, -2 * c * s, 0], [2 * c * s, c * c - s * s, 0], [0, 0, 1]])
    v_com = V[:3] + np.cross(V[3:], r)
    expected = np.concatenate((R_i.T @ v_com, R_i.T @ V[3:]))
    assert np.allclose(body_twist_from_object_velocity(res), expected, atol=1e-12)
    assert not np.allclose(expected, V, atol=1e-3)
