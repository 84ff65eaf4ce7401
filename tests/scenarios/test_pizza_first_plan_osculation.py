"""The first plan's flight passes through the estimator's prediction at the plan's own catch time.

``_FlightLoop._first_plan`` osculates the planner's closed-form flight at the catch time of the
previous solve, up to three times. When the catch time hops between two ripples of the cost
(J(T)), the last solve's flight osculates at the other ripple's time and is millimetres off the
estimator's prediction at its own catch time (Talos' arm: 4.2 mm); the replans then jump back.
Talos' arm at its one feasible cell (h_d 0.02 m, n_d 0.02, seed 0) is such a case: its first plan
must still be made on the flight osculated at its catch time.
"""

from __future__ import annotations

import numpy as np
import pytest

from tosscatch.config import apply_overrides
from tosscatch.scenarios.pizza import PizzaConfig, run_pizza
from tosscatch.scenarios.pizza import flight as flight_module


def test_the_first_plan_osculates_at_its_own_catch_time(monkeypatch: pytest.MonkeyPatch) -> None:
    osculated: dict[int, tuple[float, np.ndarray]] = {}  # id(flight) -> (t_catch, p there)
    original = flight_module._FlightLoop._prediction

    def recording(self, t_now: float, t_catch: float):  # type: ignore[no-untyped-def]
        prediction = original(self, t_now, t_catch)
        osculated[id(prediction)] = (t_catch, self.estimator.predict(t_catch).p.copy())
        return prediction

    monkeypatch.setattr(flight_module._FlightLoop, "_prediction", recording)
    table = {"robot": "talos_left_arm", "toss": {"h_d": 0.02, "n_d": 0.02}}
    result = run_pizza(apply_overrides(PizzaConfig(), table))
    f = result.flight
    plan = f.first_plan
    assert plan is not None and plan.ok
    t_catch, p_estimator = osculated[id(plan.problem.flight)]
    T = float(plan.t_f)
    # the plan's flight is osculated at its own catch time (the loop's settling tolerance) ...
    assert abs(t_catch - (f.first_plan_time + T)) < 1e-4
    # ... so there it is the estimator's prediction (to the flight's rebasing round-off)
    np.testing.assert_allclose(plan.problem.flight.p(T), p_estimator, atol=1e-6)
