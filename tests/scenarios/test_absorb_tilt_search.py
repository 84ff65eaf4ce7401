"""The absorb's searched tilt stop: its speed usage recomputed on finer samples, and no
worse than the quarter-period stop it replaces.

A matched contact at the home pose with tilt rates (joint rates weighted by the speed limits,
as a catch hands them over); the plan's reported speed usage against the peak ratio of a
fresh resolution of the chosen profile on four times the samples, its friction against the
exact requirement (:func:`~tosscatch.grasp.min_friction_along`, not the screen the search
uses), and the quarter-period body-held stop either slower on the joints or beyond friction.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from absorb_support import home_contact
from tosscatch.grasp import min_friction_along
from tosscatch.scenarios.pizza import PizzaConfig
from tosscatch.scenarios.pizza.absorb import AbsorbSetup
from tosscatch.scenarios.pizza.absorb_plan import (
    RAMP,
    AbsorbProfile,
    motion_of,
    plan_absorb,
)

TWIST_TOOL = np.array([0.0, 0.0, -0.6, 0.9, -0.4, 49.0])  # [m/s, rad/s] a tilted matched contact


def _peak_speed(robot, grasp, dough, q, p: AbsorbProfile, cfg: PizzaConfig) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    """(peak speed usage, exact mu) of ``p`` over its tilt window on 241 uniform samples."""
    end = max(p.tilt_time, p.close_time)
    t = p.t_contact + np.linspace(0.0, end, 241)
    m = motion_of(robot, q, grasp, dough, p, t, cfg.gravity)
    ratio = float(np.max(np.abs(m.qdot) / np.asarray(robot.velocity_limits)))
    return ratio, float(min_friction_along(grasp, m.F_o, cfg.fingers.torsional_friction).mu)


def test_the_tilt_stop_is_searched_for_the_joint_speeds() -> None:
    c = home_contact(TWIST_TOOL)
    cfg, robot, dough, grasp, q = c.cfg, c.robot, c.dough, c.grasp, c.q
    setup = AbsorbSetup.of(cfg)
    R_c = c.g_so[:3, :3]
    first = AbsorbProfile(R_c @ c.V_so[:3], c.V_so[3:].copy(), 0.0, setup.finger_close_time,
                          setup.absorb_duration, setup.absorb_duration)  # fmt: skip
    mu_limit = setup.mu / setup.friction_safety
    plan = plan_absorb(robot, dough, grasp, q, first, gravity=cfg.gravity, mu_limit=mu_limit,
                       gamma=setup.torsional_friction,
                       min_normal=setup.min_normal_force)  # fmt: skip
    assert plan.status == "ok" and np.isfinite(plan.speed_usage_tilt)
    speed, _ = _peak_speed(robot, grasp, dough, q, plan.profile, cfg)
    assert speed == pytest.approx(plan.speed_usage_tilt, rel=1e-2)
    # the quarter-period body-held stop (the one replaced): not slower on the joints unless
    # it is beyond friction
    quarter = dataclasses.replace(plan.profile, tilt_share=0.25, tilt_turn=0.0, tilt_ramp=RAMP)
    q_speed, q_mu = _peak_speed(robot, grasp, dough, q, quarter, cfg)
    assert speed <= q_speed + 1e-9 or q_mu > mu_limit, (speed, q_speed, q_mu)
