"""``catch.reach_torque_usage``: the catch window's torque edge, and the flight's fallback when
the torques leave no catch time (the window without the torque edge, not the reach ball).

On the default arm a bound below every plan's usage (0.01 of the limits: the arm's gravity
alone needs more) must empty the torque window, so the first plan is made in the pose window
and the run says so. The pose window is what a bound that never binds (100 times the limits)
leaves, edge for edge (:mod:`tosscatch.planning.catch.joint_window`), so the two runs' first
plans must be made in the same window.
"""

from __future__ import annotations

import pytest

from tosscatch.config import apply_overrides
from tosscatch.scenarios.pizza import PizzaConfig, run_pizza
from tosscatch.scenarios.pizza.result import PizzaResult


def _run(bound: float) -> PizzaResult:
    return run_pizza(apply_overrides(PizzaConfig(), {"catch": {"reach_torque_usage": bound}}))


@pytest.fixture(scope="module")
def runs() -> tuple[PizzaResult, PizzaResult]:
    return _run(0.01), _run(100.0)


def test_a_binding_torque_bound_plans_in_the_pose_window(runs) -> None:  # type: ignore[no-untyped-def]
    bound, free = runs
    for result, binds in ((bound, True), (free, False)):
        flight = result.flight
        assert flight is not None and flight.first_plan is not None
        assert flight.torque_binds is binds
        assert result.summary()["catch"]["reach_torque_binds"] is binds
        assert flight.first_plan.problem.workspace is None  # never the reach ball
    reach = bound.flight.first_plan.problem.reach  # type: ignore[union-attr]
    assert reach is not None and reach.intervals
    assert "torque" not in reach.lower + reach.upper
    assert reach == free.flight.first_plan.problem.reach  # type: ignore[union-attr]
