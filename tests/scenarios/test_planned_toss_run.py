"""The default pizza run's planned toss, checked from its run folder (``tosscatch pizza``).

Contracts: the tracked toss reaches the commanded release twist within
``toss.release_tolerance``; the summary's executed limit usage is the per-joint peak of
``|q - centre| / half-range``, ``|qdot| / qdot_max`` and ``|tau| / tau_max`` recomputed here
from the logged toss and brake joints of ``trajectories.npz``; the clearance after the release
is recomputed from the logged tool poses against the dough flown here from the logged release
state (SciPy ``solve_ivp`` on Euler's equations, not the library's flight code); the status
follows from the reported numbers; the release's hand acceleration is below ``-g``.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tosscatch.cli import main
from tosscatch.robots import rodyman_right_arm


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, Any], dict[str, Any]]:
    out = tmp_path_factory.mktemp("pizza") / "run"
    assert main(["pizza", "--out", str(out), "--no-animation"]) in (0, 1)
    summary = json.loads((out / "summary.json").read_text())
    with np.load(out / "trajectories.npz") as npz:
        arrays = {k: npz[k] for k in npz.files}
    assert (out / "figures" / "fig2a_toss.png").stat().st_size > 10_000
    return summary, arrays


def test_the_default_toss_is_planned_and_reaches_the_release_twist(
    run: tuple[dict[str, Any], dict[str, Any]],
) -> None:
    summary, tr = run
    toss = summary["toss"]
    assert summary["params"]["toss"]["mode"] == "planned" and toss["mode"] == "planned"
    i = int(tr["release_index"])
    V = tr["V_dough_body"][i]
    error = float(np.linalg.norm(V - np.array(toss["commanded_twist"])))
    assert error < summary["params"]["toss"]["release_tolerance"]
    assert error == pytest.approx(toss["release_twist_error_norm"], abs=1e-12)
    assert toss["duration"]["executed"] == pytest.approx(tr["toss_t"][-1] - tr["toss_t"][0])


def _usage(robot: Any, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> dict[str, np.ndarray]:
    lower, upper = (np.asarray(x, dtype=float) for x in robot.joint_limits)
    out = {"position": np.zeros(robot.n), "velocity": np.zeros(robot.n),
           "torque": np.zeros(robot.n)}  # fmt: skip
    for j in range(robot.n):
        if np.isfinite(lower[j]) and np.isfinite(upper[j]):  # else continuous: no limit
            centre, half = 0.5 * (lower[j] + upper[j]), 0.5 * (upper[j] - lower[j])
            out["position"][j] = max(abs(x - centre) / half for x in q[:, j])
        out["velocity"][j] = max(abs(x) for x in qd[:, j]) / robot.velocity_limits[j]
        out["torque"][j] = max(abs(x) for x in tau[:, j]) / robot.torque_limits[j]
    return out


def test_executed_limit_usage_is_recomputed_from_the_logged_joints(
    run: tuple[dict[str, Any], dict[str, Any]],
) -> None:
    summary, tr = run
    robot = rodyman_right_arm()
    assert len(tr["brake_t"]) > 10 and tr["brake_t"][0] == pytest.approx(tr["toss_t"][-1])
    # the brake's first tick is the release state with the brake's torque, applied from then on
    q = np.vstack((tr["toss_q"], tr["brake_q"]))
    qd = np.vstack((tr["toss_qdot"], tr["brake_qdot"]))
    tau = np.vstack((tr["toss_tau"], tr["brake_tau"]))
    mine = _usage(robot, q, qd, tau)
    reported = summary["toss"]["limit_usage"]
    for kind in ("position", "velocity", "torque"):
        assert np.allclose(reported[kind], mine[kind], rtol=1e-12, atol=1e-12), kind
    within = all(float(np.max(r)) <= 1.0 for r in mine.values())
    assert reported["within_limits"] == within
    # the logged tool poses are the forward kinematics of the logged brake joints
    for k in (0, len(tr["brake_t"]) // 2, len(tr["brake_t"]) - 1):
        assert np.allclose(robot.fk(tr["brake_q"][k]), tr["brake_T_world_tool"][k], atol=1e-12)


def _flight(summary: dict[str, Any], tr: dict[str, Any], times: np.ndarray) -> list[np.ndarray]:
    """The dough's poses at ``times`` from the logged release state (independent flight)."""
    i = int(tr["release_index"])
    T0, V0 = tr["T_world_dough"][i], tr["V_dough_body"][i]
    p0, R0 = T0[:3, 3], T0[:3, :3]
    v0 = R0 @ V0[:3]
    d = summary["params"]["dough"]
    m, r, h = d["mass"], d["radius"], d["thickness"]
    I = np.diag([m * (3 * r**2 + h**2) / 12, m * (3 * r**2 + h**2) / 12, m * r**2 / 2])
    g = summary["params"]["gravity"]

    def rhs(_t: float, y: np.ndarray) -> np.ndarray:
        R, w = y[:9].reshape(3, 3), y[9:]
        W = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
        return np.concatenate(((R @ W).ravel(), np.linalg.solve(I, -np.cross(w, I @ w))))

    t_r = float(tr["t"][i])
    sol = solve_ivp(rhs, (0.0, float(times[-1] - t_r)), np.concatenate((R0.ravel(), V0[3:])),
                    t_eval=times - t_r, rtol=1e-11, atol=1e-12)  # fmt: skip
    poses = []
    for k, s in enumerate(times - t_r):
        T = np.eye(4)
        T[:3, :3] = sol.y[:9, k].reshape(3, 3)
        T[:3, 3] = p0 + v0 * s + 0.5 * s**2 * np.array([0.0, 0.0, -g])
        poses.append(T)
    return poses


def test_clearance_after_release_is_recomputed_from_the_logged_poses(
    run: tuple[dict[str, Any], dict[str, Any]],
) -> None:
    summary, tr = run
    t, T_tool = tr["brake_t"][1:], tr["brake_T_world_tool"][1:]
    d = summary["params"]["dough"]
    points_tool = [*tr["finger_points_tool"], tr["palm_centre_tool"]]
    best = np.inf
    for T_dough, T_t in zip(_flight(summary, tr, t), T_tool, strict=True):
        n, c = T_dough[:3, 2], T_dough[:3, 3]
        for p_tool in points_tool:
            p = T_t[:3, :3] @ p_tool + T_t[:3, 3]
            if np.linalg.norm((c - p) - (n @ (c - p)) * n) <= d["radius"]:
                best = min(best, float(n @ (c - p)) - 0.5 * d["thickness"])
    release = summary["toss"]["release"]
    assert release["min_clearance_after_release"] == pytest.approx(best, abs=1e-9)
    assert release["finger_opening_time"] == summary["params"]["toss"]["finger_opening_time"]
    g = summary["params"]["gravity"]
    assert release["hand_normal_acceleration"] < -g
    ok = (
        best > 0.0
        and summary["toss"]["limit_usage"]["within_limits"]
        and summary["toss"]["mu_required"] <= summary["toss"]["mu"]
    )
    assert (summary["toss"]["status"] == "ok") == ok
    if summary["toss"]["status"] != "ok":
        assert summary["status"].startswith("toss_")
