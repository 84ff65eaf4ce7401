"""The toss phase (Satici Secs. IV-D, VI-A): one combined-dynamics evaluation, and the toss.

``toss_phase``:

- ``median_s``: one evaluation of the combined arm + dough dynamics, Satici eq. (11)
  (:meth:`GraspedSystem.terms` + :meth:`GraspedSystem.solve`: one Pinocchio pass set, the
  compact ``A = D [I, -Ad_{g_ot} J]`` and ``chi``, a 19 x 19 KKT solve).
- baseline: the same quantities the textbook way, written below: ``A`` and ``chi`` finger by
  finger as printed in Satici Sec. II with the validated :mod:`tosscatch.lie` adjoints and
  brackets, the arm terms from separate :class:`Robot` calls (``fk``, ``body_jacobian``,
  ``body_jacobian_dot``, ``mass_matrix``, ``coriolis_matrix``, ``gravity``), the dough
  terms from :class:`Dough`, and ``Lambda`` from eq. (10) with explicit inverses.
- extra keys: ``toss_wall_s`` (one default :func:`run_toss`), ``toss_simulated_s``,
  ``real_time_factor`` (simulated / wall), ``max_difference`` between the two evaluations.

``tracking_loop``: a tick of the default planned toss's tracking (:func:`track_motion` with
the residuals) when the motion's ticks are one compiled call, against one compiled call per
tick (``fused="tick"``), in paired rounds; ``speedup`` their median ratio.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Literal

import numpy as np

from benchmarks._timing import median_time, paired_median_times
from tosscatch.control.toss import TossController
from tosscatch.grasp import SOFT_FINGER_BASIS, GraspedSystem, GraspState
from tosscatch.lie import adjoint_inv, bracket
from tosscatch.planning.toss import plan_toss, track_motion
from tosscatch.robots import rodyman_right_arm
from tosscatch.scenarios.pizza import PizzaConfig
from tosscatch.scenarios.pizza.config import DEFAULT_Q0, PizzaParams, make_dough
from tosscatch.scenarios.pizza.planned_toss import toss_problem
from tosscatch.scenarios.pizza.toss import make_toss_grasp, run_toss


def _system() -> tuple[GraspedSystem, GraspState, np.ndarray]:
    config = PizzaParams()
    dough = make_dough(config.dough)
    system = GraspedSystem(rodyman_right_arm(), dough, make_toss_grasp(config, dough), 9.81)
    rng = np.random.default_rng(0)
    state = system.initial_state(np.array(DEFAULT_Q0), rng.normal(size=7))
    return system, state, rng.normal(size=7) * 10.0


def _ours(system: GraspedSystem, state: GraspState, tau: np.ndarray) -> np.ndarray:
    system.clear_cache()  # measure the full evaluation, not the cached arm terms
    return system.solve(system.terms(state), tau).Lambda


def _baseline(system: GraspedSystem, state: GraspState, tau: np.ndarray) -> np.ndarray:
    robot, dough, grasp = system.robot, system.dough, system.grasp
    q, qdot = state.q, state.qdot
    g_st = robot.fk(q)
    J = robot.body_jacobian(q)
    Jdot = robot.body_jacobian_dot(q, qdot)
    M_r = robot.mass_matrix(q)
    C = robot.coriolis_matrix(q, qdot)
    N = robot.gravity(q)
    M_o = dough.mass_matrix(state.t)
    phi_o = dough.bias_wrench(state.g_so[:3, :3], state.V_so, state.t, 9.81)
    A_rows, chi_rows = [], []
    V_st = J @ qdot
    for i in range(grasp.k):
        g_tc = np.linalg.inv(g_st) @ state.g_so @ grasp.g_oc[i]
        Ad_oc_inv = adjoint_inv(grasp.g_oc[i])
        Ad_tc_inv = adjoint_inv(g_tc)
        A_rows.append(SOFT_FINGER_BASIS.T @ np.hstack((Ad_oc_inv, -Ad_tc_inv @ J)))
        chi_rows.append(
            SOFT_FINGER_BASIS.T
            @ (bracket(Ad_oc_inv @ state.V_so, Ad_tc_inv @ V_st) - Ad_tc_inv @ Jdot @ qdot)
        )
    rows = list(grasp.rows)
    A = np.vstack(A_rows)[rows]
    chi = np.concatenate(chi_rows)[rows]
    M = np.zeros((13, 13))
    M[:6, :6] = M_o
    M[6:, 6:] = M_r
    Phi = np.concatenate((phi_o, C @ qdot + N))
    T = np.concatenate((np.zeros(6), tau))
    Mi = np.linalg.inv(M)
    return np.linalg.inv(A @ Mi @ A.T) @ (A @ Mi @ (Phi - T) - chi)  # Satici eq. (10)


def bench_toss_phase() -> dict:
    system, state, tau = _system()
    ours = median_time(lambda: _ours(system, state, tau), repeat=7, number=200)
    base = median_time(lambda: _baseline(system, state, tau), repeat=7, number=50)
    diff = float(np.max(np.abs(_ours(system, state, tau) - _baseline(system, state, tau))))
    config = PizzaParams()
    run_toss(config)  # warm-up
    walls = []
    for _ in range(3):
        t0 = time.perf_counter()
        result = run_toss(config)
        walls.append(time.perf_counter() - t0)
    wall = float(np.median(walls))
    simulated = float(result.summary()["release_time"])
    return {
        "median_s": ours,
        "baseline": "eq. (10) with per-finger A, chi via tosscatch.lie and separate Robot calls",
        "baseline_median_s": base,
        "max_difference": diff,
        "toss_wall_s": wall,
        "toss_simulated_s": simulated,
        "real_time_factor": simulated / wall,
        "control_rate_hz": config.toss.control_rate,
        "substeps": config.toss.substeps,
    }


def bench_tracking_loop() -> dict:
    """The default planned toss tracked with its constraint residuals (as ``track_plan``
    does): its ticks as one compiled call against the baseline, one compiled call per tick
    with the log and the residual in Python (``fused="tick"``), paired rounds; per tick."""
    cfg = PizzaConfig()
    setup = cfg.toss_setup()
    robot = rodyman_right_arm(gravity=cfg.gravity)
    dough = make_dough(cfg.dough)
    grasp = make_toss_grasp(setup, dough)
    problem = toss_problem(setup, robot, dough, grasp)
    T = plan_toss(problem).toss
    system = GraspedSystem(robot, dough, grasp, setup.gravity)
    state = system.initial_state(T.q[0], T.qdot[0], t=float(T.t[0]))
    law = TossController(setup.toss.K_d_matrix, problem.V_release)

    def run(fused: bool | Literal["tick"]) -> Callable[[], object]:
        return lambda: track_motion(system, T, law, state, residuals=True, fused=fused)

    (loop, tick), ratio = paired_median_times([run(True), run("tick")], repeat=7, number=1)
    ticks = len(T.t) - 1
    return {
        "median_s": loop / ticks,
        "baseline": "one compiled call per tick, the log and the residual in Python",
        "baseline_median_s": tick / ticks,
        "speedup": 1.0 / ratio,
        "ticks": ticks,
    }


BENCHMARKS = {"toss_phase": bench_toss_phase, "tracking_loop": bench_tracking_loop}
