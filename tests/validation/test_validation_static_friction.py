"""A dough resting on a still, tilted hand in MuJoCo needs the static mu ours computes.

Ours: :func:`tosscatch.grasp.min_friction` of the weight's wrench on the tilted grasp (the
exact conic requirement; ``tan(theta)`` for a rigid plane). MuJoCo's scene holds the dough at
2 % above it (creep below 0.05 mm in 0.45 s) and lets it slide at 2 % below (millimetres).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from validation_support import write_run

from tosscatch.grasp import make_grasp, min_friction
from tosscatch.lie import exp_so3
from tosscatch.validation import MujocoParams, RunRecord, load_run

pytest.importorskip("mujoco")

TILT = math.atan(0.5)  # [rad] the hand's tilt about its x-axis
STEP = 2e-4  # [s]


def _static_mu(record: RunRecord, T_tool: np.ndarray, g_to: np.ndarray) -> float:
    frames = []
    for p in record.finger_points_tool:
        g = np.eye(4)
        g[:3, 3] = (np.linalg.inv(g_to) @ np.append(p, 1.0))[:3]
        frames.append(g)
    grasp = make_grasp(np.array(frames), g_to)
    R_d = (T_tool @ g_to)[:3, :3]
    weight = np.concatenate((R_d.T @ np.array([0.0, 0.0, record.mass * record.gravity]), [0] * 3))
    return float(min_friction(grasp, weight, record.torsional_friction).mu)


def _creep(record: RunRecord, T_tool: np.ndarray, g_to: np.ndarray, mu: float) -> float:
    """How far [m] the dough moves on the still hand from 0.05 s to 0.5 s at ``mu``."""
    import mujoco

    from tosscatch.validation.replay import _dough, _scene_spec, _set_body
    from tosscatch.validation.scene import build_scene

    scene = build_scene(_scene_spec(record, mu, 0), MujocoParams(), STEP)
    _set_body(scene, "tool", T_tool, np.zeros(6))
    _set_body(scene, "dough", T_tool @ g_to, np.zeros(6))
    mujoco.mj_forward(scene.model, scene.data)
    settled = np.zeros(3)
    for i in range(round(0.5 / STEP)):
        _set_body(scene, "tool", T_tool, np.zeros(6))
        mujoco.mj_step(scene.model, scene.data)
        if i == round(0.05 / STEP):
            settled = _dough(scene)[0][:3, 3].copy()
    return float(np.linalg.norm(_dough(scene)[0][:3, 3] - settled))


def test_mujoco_holds_the_dough_at_our_static_mu(tmp_path: Path) -> None:
    record = load_run(write_run(tmp_path / "run", alpha=0.0))
    g_to = np.linalg.inv(record.T_world_tool[0]) @ record.T_world_dough[0]
    T_tool = np.eye(4)
    T_tool[:3, :3] = exp_so3(np.array([TILT, 0.0, 0.0]))
    T_tool[:3, 3] = [0.0, 0.0, 1.0]
    mu = _static_mu(record, T_tool, g_to)
    assert mu == pytest.approx(math.tan(TILT), rel=1e-5)  # a flat grasp: the plane's tan
    assert _creep(record, T_tool, g_to, 1.02 * mu) < 5e-5
    assert _creep(record, T_tool, g_to, 0.98 * mu) > 2e-3
