"""A committed replan checks the approach again (``replan_committed``).

A new estimate moves the dough's path against the hand: the fixed-time re-solve may come
closer to the lower face than the margin. The replan then moves the catch time to the nearest
admissible time whose approach keeps it. Checked against a plain-loop clearance
(``reference_clearance``) and a brute-force grid of fixed-time solves.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from test_committed_replan import _shifted, _state_at
from test_matched_catch import APPROACH, FLIGHT, _fixed, _rising_tool, reference_clearance

from tosscatch.planning import CatchProblem, plan_catch
from tosscatch.planning.catch import plan as plan_module

D = 0.05  # [s] from the first plan to the replan


def _first() -> CatchProblem:
    return CatchProblem(
        _rising_tool(-0.06, 0.1), FLIGHT, 0.01, l_h=0.025, t_max=1.0, approach=APPROACH
    )


def _clearance_against(plan, flight, t_end: float) -> float:
    """``reference_clearance`` of ``plan`` against another flight (the replan's)."""
    import test_matched_catch as m

    saved = m.FLIGHT
    m.FLIGHT = flight
    try:
        return reference_clearance(plan, t_end, 101)
    finally:
        m.FLIGHT = saved


def test_a_replan_that_would_collide_moves_to_the_nearest_clear_time():
    plan = plan_catch(_first())
    assert plan.ok and plan.t_f_bound.constraint == "clearance", plan.reason
    flight = _shifted(plan.problem.flight, D, dv=-0.05)  # the dough estimated falling faster
    tool = _state_at(plan, D)
    T = plan.t_f - D  # the committed time on the replan's clock
    new_problem = replace(plan.problem, flight=flight, tool=tool)
    at_committed = _fixed(replace(new_problem, approach=None), T, "fixed")
    assert _clearance_against(at_committed, flight, T - 0.02) < APPROACH.margin  # collides
    replan = plan.replan(flight, tool, elapsed=D, t_f_mode="fixed")
    assert replan.ok, replan.reason
    assert replan.t_f > T  # later: the hand has longer to stay below the faster dough
    assert replan.t_f_bound.constraint == "clearance"
    assert replan.clearance is not None  # at the edge: the least shift the margin needs
    assert replan.clearance.minimum == pytest.approx(APPROACH.margin, abs=2e-5)
    ours = _clearance_against(replan, flight, replan.t_f - 0.02)
    assert ours >= APPROACH.margin - 2e-4  # (the reference's denser sampling)
    # the nearest: every fixed-time solve between the committed and the new time collides
    for T_k in np.linspace(T, replan.t_f, 12)[:-1]:
        p = _fixed(replace(new_problem, approach=None), float(T_k), "lower")
        assert _clearance_against(p, flight, float(T_k) - 0.02) < APPROACH.margin, T_k
    # and the end conditions are the new estimate's at the new time
    end = replan.sample(replan.t_f)
    assert np.allclose(end.T_world_tool[:3, 3], new_problem.catch_point(replan.t_f), atol=1e-9)


def test_a_replan_that_keeps_the_margin_keeps_the_committed_time():
    plan = plan_catch(_first())
    flight = _shifted(plan.problem.flight, D, dv=+0.05)  # falling slower: more room
    replan = plan.replan(flight, _state_at(plan, D), elapsed=D, t_f_mode="fixed")
    assert replan.ok and replan.t_f == plan.t_f - D
    assert replan.clearance is not None and replan.clearance.ok
    ref = _clearance_against(replan, flight, replan.t_f - 0.02)
    assert replan.clearance.minimum == pytest.approx(ref, abs=2e-4)


def test_a_replan_with_no_clear_time_says_so():
    plan = plan_catch(_first())
    # a tool rising into the dough: no catch time keeps it clear (as the first plan's test)
    bad = replace(plan.problem, tool=_rising_tool(-0.04, 0.2))
    replan = plan_module.replan_committed(plan, bad, 0.0)
    assert replan.status == "approach_collides" and not replan.ok
    assert replan.reason is not None and replan.reason.check == "clearance"
    assert replan.reason.value < APPROACH.margin
    lo, hi = plan_module._window_of(bad, bad.flight.catch_target(bad.l_h))[1][0]
    for T in np.linspace(lo, hi, 12):
        p = _fixed(replace(bad, approach=None), float(T), "lower")
        if p.ok:
            assert reference_clearance(p, float(T) - 0.02, 101) < APPROACH.margin, T


def test_a_replan_inside_the_contact_window_is_not_checked():
    # the last replans start inside the final approach, where the hand is meant to close on
    # the dough: the state now is already within the margin, and nothing before the window
    # is left to check
    plan = plan_catch(_first())
    d = plan.t_f - 0.1 * APPROACH.contact_window
    flight = _shifted(plan.problem.flight, d)
    tool = _state_at(plan, d)
    assert reference_clearance(plan, d, 2, APPROACH.fingertips_tool, d) < APPROACH.margin
    replan = plan.replan(flight, tool, elapsed=d, t_f_mode="fixed")
    assert replan.ok and replan.t_f == pytest.approx(plan.t_f - d, abs=1e-12)
    assert replan.clearance is not None and math.isinf(replan.clearance.minimum)
