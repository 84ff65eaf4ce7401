"""Synthetic run folders that follow the trajectories contract exactly.

They are built here (not by the scenarios) so that the animation is tested on its own:
a 7-point arm polyline whose end follows the dough, a spinning disc with a growing radius on
a parabola (pizza), and a planar 2R arm with a paddle, a virtual joint and a ball (paddle).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

G = np.array([0.0, 0.0, -9.81])  # [m/s^2]

PIZZA_T_RELEASE = 0.30  # [s]
PIZZA_T_CATCH = 0.75  # [s]


def _rot_z(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    R = np.zeros((*a.shape, 3, 3))
    R[..., 0, 0], R[..., 0, 1], R[..., 1, 0], R[..., 1, 1] = c, -s, s, c
    R[..., 2, 2] = 1.0
    return R


def _rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _hermite(t: np.ndarray, t0: float, t1: float, p0, v0, p1, v1) -> np.ndarray:
    """Cubic Hermite segment from (p0, v0) at t0 to (p1, v1) at t1, evaluated at t."""
    h = t1 - t0
    s = ((t - t0) / h)[:, None]
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    return h00 * p0 + h10 * h * v0 + h01 * p1 + h11 * h * v1


def pizza_trajectories(rate_hz: float = 1000.0, duration: float = 1.0) -> dict[str, np.ndarray]:
    """A 1 s pizza run at ``rate_hz``: toss to 0.30 s, flight to 0.75 s, then caught."""
    t = np.arange(0.0, duration + 0.5 / rate_hz, 1.0 / rate_hz)
    n = t.size
    tr, tc = PIZZA_T_RELEASE, PIZZA_T_CATCH
    p_release = np.array([0.55, 0.0, 0.85])
    v_release = np.array([0.45, 0.05, 2.0])
    dt_f = tc - tr
    p_catch = p_release + v_release * dt_f + 0.5 * G * dt_f**2
    v_catch = v_release + G * dt_f
    phase = np.where(t < tr, 0, np.where(t < tc, 1, 2)).astype(np.int8)

    dough = np.empty((n, 3))
    toss, flight, caught = phase == 0, phase == 1, phase == 2
    dough[toss] = _hermite(
        t[toss], 0.0, tr, np.array([0.35, -0.05, 0.55]), np.zeros(3), p_release, v_release
    )
    tf = (t[flight] - tr)[:, None]
    dough[flight] = p_release + v_release * tf + 0.5 * G * tf**2
    dough[caught] = _hermite(
        t[caught],
        tc,
        max(duration, tc + 0.05),
        p_catch,
        v_catch,
        p_catch + np.array([0.05, 0.0, -0.1]),
        np.zeros(3),
    )

    spin = 2.0 + 14.0 * np.clip((t - 0.1) / (tr - 0.1), 0.0, 1.0)  # [rad/s]
    angle = np.concatenate(([0.0], np.cumsum(0.5 * (spin[1:] + spin[:-1]) * np.diff(t))))
    R_dough = _rot_z(angle) @ _rot_x(0.15)
    radius = 0.12 + 0.05 * np.clip((t - tr) / dt_f, 0.0, 1.0)  # [m] grows in flight
    thickness = 0.012 * (0.12 / radius) ** 2  # [m] volume kept

    tool = dough - np.array([0.0, 0.0, 0.03])
    tool[flight] = _hermite(
        t[flight],
        tr,
        tc,
        p_release - [0, 0, 0.03],
        np.array([0.2, 0.0, 0.5]),
        p_catch - [0, 0, 0.03],
        v_catch,
    )
    R_tool = np.where(flight[:, None, None], R_dough[np.searchsorted(t, tr)], R_dough)
    T_tool = np.tile(np.eye(4), (n, 1, 1))
    T_tool[:, :3, :3], T_tool[:, :3, 3] = R_tool, tool
    T_dough = np.tile(np.eye(4), (n, 1, 1))
    T_dough[:, :3, :3], T_dough[:, :3, 3] = R_dough, dough

    base = np.zeros((n, 3))
    shoulder = np.tile([0.0, 0.0, 0.45], (n, 1))
    wrist = tool - np.array([0.0, 0.0, 0.12])
    mid = 0.5 * (shoulder + wrist)
    elbow = mid + np.array([0.0, -0.25, 0.05])
    arm = np.stack(
        [base, shoulder, shoulder, elbow, 0.5 * (elbow + wrist), wrist, tool], axis=1
    )  # a repeated point (a spherical shoulder) is a zero-length link
    finger_angles = np.array([0.0, 2.0 * np.pi / 3, 4.0 * np.pi / 3])
    offsets = 0.09 * np.stack(
        [np.cos(finger_angles), np.sin(finger_angles), np.full(3, 0.02)], axis=1
    )
    fingers = tool[:, None, :] + np.einsum("nij,kj->nki", R_tool, offsets)
    q = 0.3 * np.sin(np.outer(t, np.arange(1, 8)))

    s = np.linspace(0.0, dt_f + 0.05, 40)[:, None]
    predicted = p_release + v_release * s + 0.5 * G * s**2 + np.array([0.01, 0.0, 0.0])
    planned = tool[flight][::15]
    T_catch = T_tool[np.searchsorted(t, tc)]
    return {
        "t": t,
        "q": q,
        "arm_points_world": arm,
        "T_world_tool": T_tool,
        "T_world_dough": T_dough,
        "dough_radius": radius,
        "dough_thickness": thickness,
        "finger_points_world": fingers,
        "phase": phase,
        "dough_path_predicted": predicted,
        "tool_path_planned": planned,
        "T_world_tool_catch": T_catch,
    }


def paddle_trajectories(rate_hz: float = 1000.0, duration: float = 0.6) -> dict[str, np.ndarray]:
    """A planar 2R paddle run in the x-z plane: the virtual joint slides, the ball falls."""
    t = np.arange(0.0, duration + 0.5 / rate_hz, 1.0 / rate_hz)
    n = t.size
    l1, l2, q3max = 0.5, 0.4, 0.3  # [m]
    q1 = 0.9 - 0.4 * t / duration
    q2 = -0.8 + 0.3 * np.sin(np.pi * t / duration)
    q3 = q3max * (0.2 + 0.6 * t / duration)

    def planar(a: np.ndarray) -> np.ndarray:  # unit vector at angle a in the x-z plane
        return np.stack([np.cos(a), np.zeros_like(a), np.sin(a)], axis=1)

    base = np.zeros((n, 3))
    elbow = base + l1 * planar(q1)
    paddle_base = elbow + l2 * planar(q1 + q2)
    blade = planar(q1 + q2 - 1.2)
    paddle_end = paddle_base + q3max * blade
    ee = paddle_base + q3[:, None] * blade
    # The ball falls onto the end-effector point at the final time.
    v0 = np.array([-0.6, 0.0, -2.9])  # [m/s] at the final time: falling, thrown up earlier
    p_final = ee[-1] + np.array([0.0, 0.0, 0.03])
    ball = p_final + v0 * (t - t[-1])[:, None] + 0.5 * G * ((t - t[-1]) ** 2)[:, None]
    s = np.linspace(t[0], t[-1], 60)[:, None] - t[-1]
    ballistic = p_final + v0 * s + 0.5 * G * s**2
    return {
        "t": t,
        "q": np.stack([q1, q2, q3], axis=1),
        "arm_points_world": np.stack([base, elbow, paddle_base], axis=1),
        "paddle_segment_world": np.stack([paddle_base, paddle_end], axis=1),
        "ball_world": ball,
        "ballistic_path_world": ballistic,
        "ee_world": ee,
    }


TRAJECTORIES: dict[str, Callable[[], dict[str, np.ndarray]]] = {
    "pizza": pizza_trajectories,
    "toss": pizza_trajectories,
    "paddle": paddle_trajectories,
}


def write_synthetic_run(
    folder: Path, scenario: str, trajectories: dict[str, np.ndarray] | None = None, **summary
) -> Path:
    """Write ``summary.json`` and ``trajectories.npz`` of a synthetic run into ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    traj = TRAJECTORIES[scenario]() if trajectories is None else trajectories
    np.savez_compressed(folder / "trajectories.npz", **traj)
    full = {"scenario": scenario, "status": "synthetic", "package_version": "test", **summary}
    (folder / "summary.json").write_text(json.dumps(full))
    return folder


@pytest.fixture(scope="session")
def make_trajectories() -> Callable[..., dict[str, np.ndarray]]:
    """``make_trajectories("pizza", rate_hz=1000.0)`` -> fresh synthetic trajectories."""

    def make(scenario: str, **kwargs: float) -> dict[str, np.ndarray]:
        return TRAJECTORIES[scenario](**kwargs)

    return make


@pytest.fixture(scope="session")
def run_writer() -> Callable[..., Path]:
    """``run_writer(folder, scenario, trajectories=None, **summary)`` -> the run folder."""
    return write_synthetic_run


@pytest.fixture
def synthetic_run(tmp_path: Path) -> Callable[..., Path]:
    """``synthetic_run("pizza")`` -> path of a fresh synthetic run folder."""

    def make(scenario: str, trajectories: dict[str, np.ndarray] | None = None, **summary) -> Path:
        return write_synthetic_run(tmp_path / f"run_{scenario}", scenario, trajectories, **summary)

    return make


@pytest.fixture(scope="session")
def synthetic_runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """One synthetic run folder per scenario, shared by the session (treat as read-only)."""
    root = tmp_path_factory.mktemp("synthetic_runs")
    return {name: write_synthetic_run(root / name, name) for name in TRAJECTORIES}
