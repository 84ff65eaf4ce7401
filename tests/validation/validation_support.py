"""A constructed pizza run folder with a known answer, for the MuJoCo replays.

The hand starts from rest, accelerates upwards at ``a`` [m/s^2] while spinning up about its
z-axis at ``alpha`` [rad/s^2] for ``t_toss`` and releases the dough, which flies ballistic
and torque-free (a spin about the disc's axis stays constant, so this is exact) until the
hand, waiting still underneath, meets it. The dough sits ``l_h`` above the tool origin on
three fingertips at 0.6 of its radius. The friction the toss needs is closed form:
each finger carries ``f_t = I_zz alpha / (3 rho)`` and ``f_n = m (a + g) / 3``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from tosscatch.bodies import Dough

MASS, RADIUS, THICKNESS, L_H, G = 0.4, 0.15, 0.01, 0.025, 9.81
RHO = 0.6 * RADIUS
DT = 1e-3  # [s] the run's control period


def _pose(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def _rz(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def needed_mu(a: float, alpha: float) -> float:
    """The tangential-to-normal ratio each finger needs during the toss [-]."""
    I_zz = Dough(mass=MASS, radius=RADIUS, thickness=THICKNESS).principal_inertia()[1]
    return (I_zz * alpha / (3 * RHO)) / (MASS * (a + G) / 3)


def write_run(
    folder: Path,
    *,
    a: float = 40.0,
    alpha: float = 400.0,
    t_toss: float = 0.05,
    flight: float = 0.3,
    mu: float = 2.0,
    status: str = "caught",
    hand_raise: float = 0.0,
) -> Path:
    """Write ``summary.json`` and ``trajectories.npz`` of the constructed run into ``folder``.

    ``hand_raise`` [m] lifts the waiting hand: its fingertips then enter the falling dough
    before the contact sample (the run models no contact there), ``hand_raise`` deep at it.
    """
    folder.mkdir(parents=True, exist_ok=True)
    n_toss = round(t_toss / DT)
    n_fly = round(flight / DT)
    t = np.arange(n_toss + n_fly + 1) * DT
    p0 = np.array([0.3, -0.2, 1.4])
    offset = np.array([0.0, 0.0, L_H])
    T_tool, T_dough, V_tool, V_dough = [], [], [], []
    t_r = n_toss * DT
    v_r, w_r = a * t_r, alpha * t_r
    p_r = p0 + np.array([0.0, 0.0, 0.5 * a * t_r**2])
    yaw_r = 0.5 * alpha * t_r**2
    t_c = t[-1]
    s_c = t_c - t_r
    p_dough_c = p_r + offset + np.array([0.0, 0.0, v_r * s_c - 0.5 * G * s_c**2])
    R_c = _rz(yaw_r + w_r * s_c)
    for ti in t:
        if ti <= t_r + 1e-12:  # toss: the dough rides on the hand
            R = _rz(0.5 * alpha * ti**2)
            p = p0 + np.array([0.0, 0.0, 0.5 * a * ti**2])
            V = np.array([0.0, 0.0, a * ti, 0.0, 0.0, alpha * ti])
            T_tool.append(_pose(R, p))
            T_dough.append(_pose(R, p + offset))
            V_tool.append(V)
            V_dough.append(V)
        else:  # flight: the hand waits still at the catch pose
            s = ti - t_r
            R = _rz(yaw_r + w_r * s)
            p = p_r + offset + np.array([0.0, 0.0, v_r * s - 0.5 * G * s**2])
            T_tool.append(_pose(R_c, p_dough_c - offset + np.array([0.0, 0.0, hand_raise])))
            V_tool.append(np.zeros(6))
            T_dough.append(_pose(R, p))
            V_dough.append(np.array([0.0, 0.0, v_r - G * s, 0.0, 0.0, w_r]))
    angles = math.pi / 2 + 2 * math.pi * np.arange(3) / 3
    fingers = np.stack(
        (RHO * np.cos(angles), RHO * np.sin(angles), np.full(3, L_H - 0.5 * THICKNESS)), axis=1
    )
    n = t.size
    phase = np.ones(n, dtype=np.int8)
    phase[: n_toss + 1] = 0
    phase[-1] = 2
    np.savez_compressed(
        folder / "trajectories.npz",
        t=t,
        T_world_tool=np.array(T_tool),
        T_world_dough=np.array(T_dough),
        V_tool_body=np.array(V_tool),
        V_dough_body=np.array(V_dough),
        dough_radius=np.full(n, RADIUS),
        dough_thickness=np.full(n, THICKNESS),
        phase=phase,
        release_index=np.array(n_toss),
        contact_index=np.array(n - 1),
        finger_points_tool=fingers,
        palm_centre_tool=np.zeros(3),
    )
    ratio = needed_mu(a, alpha)
    summary = {
        "scenario": "pizza",
        "package_version": "test",
        "status": status,
        "toss": {
            "max_tangential_to_normal_ratio": ratio,
            "max_torsion_to_normal_ratio": 0.0,
            "min_normal_force": MASS * G / 3,
            "friction_mu_lower_bound": ratio,
        },
        "params": {
            "gravity": G,
            "dough": {
                "mass": MASS,
                "radius": RADIUS,
                "thickness": THICKNESS,
                "shape": "constant",
                "stretch": 1.1,
                "stretch_time": 0.5,
            },
            "fingers": {"mu": mu, "torsional_friction": 0.005},
            "aero": {"enabled": False},
        },
    }
    (folder / "summary.json").write_text(json.dumps(summary))
    return folder
