"""The planned toss (issue 13): one plan, and the feasibility map.

``toss_plan``:

- ``median_s``: the pizza pipeline's default toss phase
  (:func:`~tosscatch.scenarios.pizza.planned_toss.planned_toss_phase`: the plan to the
  default target h_d = 0.037 m, n_d = 1.5 from the pizza's start, tracked at 1 kHz on the arm
  + grasp DAE, the brake executed); ``plan_s`` of it is the plan alone.
- baseline: the paper preset's toss phase (eqs. (15)-(16) from rest on the arm + grasp DAE at
  1 kHz, 0.08 s), timed in the same run.
- extra keys: ``plan_s``, the plan's ``duration``, ``mu_required``, ``evaluations``,
  ``status`` (the executed toss's).

``toss_motion``:

- ``median_s``: :func:`~tosscatch.planning.toss.resolve_motion` of the default plan's toss
  (its 1 kHz samples from rest to the release) from the plan's profile, a
  :class:`~tosscatch.planning.toss.joint_motion.SampledTwist` (the twist table filled at
  once, each RK4 stage's algebra compiled).
- baseline: the same profile as a per-time
  :data:`~tosscatch.planning.toss.joint_motion.TwistFunction` (each stage's twist and
  rates in NumPy), timed in interleaved rounds.
- extra keys: ``samples``, ``paired_ratio`` (median over the rounds of ours over the
  baseline), ``max_q_difference`` [rad] between the two motions.

``toss_map``:

- ``median_s``: a 6 x 6 :func:`~tosscatch.planning.toss.toss_feasibility_map` over
  h_d 0.01-0.5 m and n_d 0.5-5 (warm-started cells at 250 Hz) from the pizza pipeline's
  start (the grid of ``tosscatch toss --map``).
- baseline: one plan at the full rate (the map's cost in plans is ``ratio``).
- extra keys: ``cells``, ``feasible_cells``, ``seconds_per_cell``.
"""

from __future__ import annotations

import time

import numpy as np

from benchmarks._timing import paired_median_times
from tosscatch.bodies import Dough
from tosscatch.bodies.projectile import desired_release_twist
from tosscatch.grasp import contact_frames_under_disc, make_grasp
from tosscatch.planning.toss import TossProblem, plan_toss, resolve_motion, toss_feasibility_map
from tosscatch.robots import rodyman_right_arm
from tosscatch.scenarios.pizza.config import DEFAULT_Q0

_PERTURBATION = np.array([0.1, -0.1, 0.0, 0.75, -0.5, 0.0])  # the paper's, body [m/s, rad/s]


def _setup() -> dict:
    dough = Dough(mass=0.4, radius=0.15, thickness=0.01)
    g_oc = contact_frames_under_disc(0.15, 0.01, count=3, radius_fraction=0.6, phase=np.pi / 2)
    g_to = np.eye(4)
    g_to[2, 3] = 0.025
    return {
        "robot": rodyman_right_arm(),
        "dough": dough,
        "grasp": make_grasp(g_oc, g_to, dough_radius=0.15),
        "q0": np.array(DEFAULT_Q0),  # the pizza pipeline's start
    }


def _timed(fn):  # type: ignore[no-untyped-def]
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def bench_toss_plan() -> dict:
    from tosscatch.scenarios.pizza import PizzaConfig, paper_preset
    from tosscatch.scenarios.pizza.config import make_dough
    from tosscatch.scenarios.pizza.planned_toss import planned_toss_phase, toss_problem
    from tosscatch.scenarios.pizza.toss import make_toss_grasp, toss_phase

    cfg, paper = PizzaConfig(), paper_preset()
    robot, dough = rodyman_right_arm(), make_dough(cfg.dough)
    problem = toss_problem(cfg.toss_setup(), robot, dough, make_toss_grasp(cfg, dough))
    plan_s, _ = _timed(lambda: plan_toss(problem))
    ours, (result, done) = _timed(lambda: planned_toss_phase(cfg.toss_setup(), robot, dough))
    assert done is not None  # the default start is not singular
    base, _ = _timed(lambda: toss_phase(paper.toss_setup(), robot, dough))
    return {
        "median_s": ours,
        "baseline": "the paper preset's toss phase (eqs. (15)-(16) from rest, 0.08 s)",
        "baseline_median_s": base,
        "plan_s": plan_s,
        "status": result.status,
        "duration": done.plan.duration,
        "mu_required": done.executed.mu_required,
        "evaluations": done.plan.evaluations,
    }


def bench_toss_motion() -> dict:
    from tosscatch.scenarios.pizza import PizzaConfig
    from tosscatch.scenarios.pizza.config import make_dough
    from tosscatch.scenarios.pizza.planned_toss import toss_problem
    from tosscatch.scenarios.pizza.toss import make_toss_grasp

    cfg = PizzaConfig()
    robot, dough = rodyman_right_arm(), make_dough(cfg.dough)
    problem = toss_problem(cfg.toss_setup(), robot, dough, make_toss_grasp(cfg, dough))
    plan = plan_toss(problem)
    profile, t = plan.profile, plan.toss.t

    def call(time_s: float, R_so: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        w, w_dot = profile.angular(time_s)
        v, a, _ = profile.linear_world(time_s)
        v_b = R_so.T @ v
        return np.concatenate((v_b, w)), np.concatenate((R_so.T @ a - np.cross(w, v_b), w_dot))

    def resolve(twist):  # type: ignore[no-untyped-def]
        return resolve_motion(robot, problem.q0, problem.grasp.g_to, twist, t, dough=dough,
                              gravity=problem.gravity)  # fmt: skip

    (ours, base), ratio = paired_median_times(
        [lambda: resolve(profile), lambda: resolve(call)], repeat=5, number=1
    )
    diff = float(np.max(np.abs(resolve(profile).q - resolve(call).q)))
    return {
        "median_s": ours,
        "baseline": "the same profile as a per-time TwistFunction (NumPy rates)",
        "baseline_median_s": base,
        "samples": len(t),
        "paired_ratio": ratio,
        "max_q_difference": diff,
    }


def bench_toss_map() -> dict:
    s = _setup()
    from tosscatch.commands.toss import MAP_HEIGHTS, MAP_REVOLUTIONS

    heights, revolutions = list(MAP_HEIGHTS), list(MAP_REVOLUTIONS)
    ours, rows = _timed(
        lambda: toss_feasibility_map(
            s["robot"], heights, revolutions, dough=s["dough"], grasp=s["grasp"], q0=s["q0"],
            mu=0.8, torsional_friction=0.005, perturbation=_PERTURBATION,
        )
    )  # fmt: skip
    V = desired_release_twist(0.02, 0.5) + _PERTURBATION
    problem = TossProblem(s["robot"], s["dough"], s["grasp"], s["q0"], V, mu=0.8,
                          torsional_friction=0.005)  # fmt: skip
    base, _ = _timed(lambda: plan_toss(problem))
    return {
        "median_s": ours,
        "baseline": "one toss plan at 1 kHz",
        "baseline_median_s": base,
        "cells": len(rows),
        "feasible_cells": sum(r.feasible for r in rows),
        "seconds_per_cell": ours / len(rows),
    }


BENCHMARKS = {
    "toss_plan": bench_toss_plan,
    "toss_motion": bench_toss_motion,
    "toss_map": bench_toss_map,
}
