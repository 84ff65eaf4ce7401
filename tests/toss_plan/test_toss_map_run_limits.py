"""A cell the map marks feasible is a toss the pizza run plans within its limits at 1 kHz.

The map is what ``tosscatch toss --map`` runs (the default configuration: RoDyMan, the default
twist perturbation); each feasible cell is planned again as the pizza run plans it
(``planned_toss.toss_problem`` of the configuration at that target) and the plan's joint
samples are checked against the limits here, from the samples themselves.
"""

from __future__ import annotations

import inspect

import numpy as np

from robot_support import usage_from_samples
from tosscatch.config import apply_overrides
from tosscatch.planning.toss import plan_toss, toss_feasibility_map
from tosscatch.scenarios.pizza import PizzaConfig
from tosscatch.scenarios.pizza.config import make_dough
from tosscatch.scenarios.pizza.planned_toss import (
    PLAN_DURATION_RTOL,
    PLAN_SEARCH_SAMPLES,
    toss_problem,
)
from tosscatch.scenarios.pizza.toss import make_toss_grasp

# (0.05 m, 1.5 rev): a cell the former map (250 Hz, another search) marked feasible, whose
# run plan peaked at 1.056 of joint 3's speed limit; (0.02 m, 1.0 rev): feasible either way.
_CELLS = ((0.02, 0.05), (1.0, 1.5))


def _map_rows(cfg: PizzaConfig):
    setup, robot = cfg.toss_setup(), cfg.arm()
    dough = make_dough(cfg.dough)
    f = cfg.fingers
    return toss_feasibility_map(
        robot, _CELLS[0], _CELLS[1], dough=dough, grasp=make_toss_grasp(setup, dough),
        q0=setup.q0, mu=f.mu, torsional_friction=f.torsional_friction,
        perturbation=cfg.toss.twist_perturbation, min_normal_force=f.min_normal_force,
        gravity=cfg.gravity,
    )  # fmt: skip


def test_a_feasible_cell_is_a_run_plan_within_limits_at_the_control_rate() -> None:
    cfg = PizzaConfig().validate()
    rows = _map_rows(cfg)
    feasible = [r for r in rows if r.feasible]
    assert feasible  # the grid holds a feasible cell: the check below is not vacuous
    for row in feasible:
        run = apply_overrides(PizzaConfig(), {"toss": {"h_d": row.h_d, "n_d": row.n_d}})
        run = run.validate()
        setup, robot = run.toss_setup(), run.arm()
        dough = make_dough(run.dough)
        plan = plan_toss(toss_problem(setup, robot, dough, make_toss_grasp(setup, dough)))
        dt = np.diff(np.concatenate((plan.toss.t, plan.brake.t[1:])))
        np.testing.assert_allclose(dt, 1.0 / run.toss.control_rate, rtol=1e-9)  # every tick
        q, qd, tau = (np.vstack((getattr(plan.toss, k), getattr(plan.brake, k)))
                      for k in ("q", "qdot", "tau"))  # fmt: skip
        usage = usage_from_samples(robot, q, qd, tau)
        worst = {k: float(np.max(u)) for k, u in usage.items()}
        assert max(worst.values()) <= 1.0, (row.h_d, row.n_d, worst)
        assert plan.status == "ok"


def test_the_maps_plan_settings_are_the_runs() -> None:
    defaults = inspect.signature(toss_feasibility_map).parameters
    toss = PizzaConfig().toss
    assert defaults["rate"].default == toss.control_rate
    assert defaults["search_samples"].default == PLAN_SEARCH_SAMPLES
    assert defaults["duration_rtol"].default == PLAN_DURATION_RTOL
    assert defaults["brake_margin"].default == toss.brake_margin
    assert defaults["finger_opening_time"].default == toss.finger_opening_time
    assert defaults["warm_start"].default is False
