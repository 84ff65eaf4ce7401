"""The planned toss (issue 13): one plan, and the feasibility map.

``toss_plan``:

- ``median_s``: one :func:`~tosscatch.planning.toss.plan_toss` of a feasible RoDyMan toss
  (h_d = 0.02 m, n_d = 0.5, the paper's perturbation; durations searched, plan at 1 kHz with
  every constraint recomputed on it).
- baseline: the unplanned paper toss, one default ``run_toss`` (eqs. (15)-(16) from rest on
  the arm + grasp DAE at 1 kHz), timed in the same run.
- extra keys: the plan's ``duration``, ``mu_required``, ``evaluations``, ``status``.

``toss_map``:

- ``median_s``: a 6 x 6 :func:`~tosscatch.planning.toss.toss_feasibility_map` over
  h_d 0.01-0.5 m and n_d 0.5-5 (warm-started cells at 250 Hz).
- baseline: one plan at the full rate (the map's cost in plans is ``ratio``).
- extra keys: ``cells``, ``feasible_cells``, ``seconds_per_cell``.
"""

from __future__ import annotations

import time

import numpy as np

from tosscatch.bodies import Dough
from tosscatch.bodies.projectile import desired_release_twist
from tosscatch.grasp import contact_frames_under_disc, make_grasp
from tosscatch.planning.toss import TossProblem, plan_toss, toss_feasibility_map
from tosscatch.robots import rodyman_right_arm
from tosscatch.robots.rodyman import rodyman_home_configuration
from tosscatch.scenarios.pizza.config import PizzaParams
from tosscatch.scenarios.pizza.toss import run_toss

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
        "q0": rodyman_home_configuration(),
    }


def _timed(fn):  # type: ignore[no-untyped-def]
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def bench_toss_plan() -> dict:
    s = _setup()
    V = desired_release_twist(0.02, 0.5) + _PERTURBATION
    problem = TossProblem(s["robot"], s["dough"], s["grasp"], s["q0"], V, mu=0.8,
                          torsional_friction=0.005)  # fmt: skip
    ours, plan = _timed(lambda: plan_toss(problem))
    base, _ = _timed(lambda: run_toss(PizzaParams()))
    return {
        "median_s": ours,
        "baseline": "the unplanned paper toss: one default run_toss (eqs. (15)-(16) from rest)",
        "baseline_median_s": base,
        "status": plan.status,
        "duration": plan.duration,
        "mu_required": plan.mu_required,
        "evaluations": plan.evaluations,
    }


def bench_toss_map() -> dict:
    s = _setup()
    heights = [0.01, 0.02, 0.04, 0.08, 0.2, 0.5]
    revolutions = [0.5, 1.0, 2.0, 3.0, 4.0, 5.0]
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


BENCHMARKS = {"toss_plan": bench_toss_plan, "toss_map": bench_toss_map}
