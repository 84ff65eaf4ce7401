"""The replan tolerance (``catch.replan_tolerance``, issue 18): skip the replans not needed.

At every camera frame at which the flight would replan, it compares the newest prediction's
catch point at the committed catch time with the current plan's, ``|dc| + r_f |dn|`` (``r_f``
the fingertips' radius about the tool's z-axis), and skips the replan when that is below the
tolerance. Checked on the default run (seed 0):

- a tolerance below every move the run makes skips nothing and leaves the run exactly as at 0
  (every summary number, every arm sample);
- the largest tolerance skips every replan: only the first plan is made, and every decision
  compares against that plan's catch point; the landing still follows the newest estimate;
- a moderate one skips exactly the frames whose catch point, recomputed here from the logged
  predictions with the fingertip radius taken from the toss, moved less than it from the
  plan in force, and that plan is the one made at the last frame that was not skipped; the
  logged predictions are the estimator's, the same as those of the run that never skips.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from tosscatch.config import apply_overrides
from tosscatch.io.run_folder import to_jsonable
from tosscatch.scenarios.pizza import PizzaConfig, PizzaResult, run_pizza, summary_of
from tosscatch.scenarios.pizza.config import RANGES
from tosscatch.scenarios.pizza.flight import ReplanLog
from tosscatch.scenarios.pizza.samples import fingers_in_tool

TINY = 1e-9  # [m] below any move of the default run (checked on the run)
MODERATE = 1e-3  # [m] between the default run's smallest and largest moves (checked)
HUGE = RANGES["catch.replan_tolerance"][1]  # [m] the largest the configuration accepts


def _run(tolerance: float) -> PizzaResult:
    return run_pizza(apply_overrides(PizzaConfig(), {"catch": {"replan_tolerance": tolerance}}))


@pytest.fixture(scope="module")
def runs() -> dict[float, PizzaResult]:
    return {tol: _run(tol) for tol in (0.0, TINY, MODERATE, HUGE)}


def _log(result: PizzaResult) -> ReplanLog:
    log = result.flight.replans
    assert log is not None and len(log.t) >= 3  # the default run replans a few times
    return log


def _comparable(result: PizzaResult) -> dict[str, Any]:
    summary = to_jsonable(summary_of(result))
    summary.pop("timing")  # the wall clock
    summary["params"]["catch"].pop("replan_tolerance")  # the key the runs differ in
    return dict(summary)


def _moved(log: ReplanLog, radius: float) -> np.ndarray:
    dc = np.linalg.norm(log.c_new - log.c_plan, axis=1)
    dn = np.linalg.norm(log.n_new - log.n_plan, axis=1)
    return dc + radius * dn


def test_a_tolerance_below_every_move_changes_nothing(runs: dict[float, PizzaResult]) -> None:
    base, tiny = runs[0.0], runs[TINY]
    assert np.min(_log(base).moved) > TINY
    assert tiny.catch is not None and tiny.catch.replans_skipped == 0
    assert _comparable(tiny) == _comparable(base)
    np.testing.assert_array_equal(tiny.flight.arm.q, base.flight.arm.q)
    np.testing.assert_array_equal(tiny.flight.arm.tau, base.flight.arm.tau)


def test_the_largest_tolerance_keeps_the_first_plan(runs: dict[float, PizzaResult]) -> None:
    res = runs[HUGE]
    log, c = _log(res), res.catch
    assert c is not None
    assert (c.plans, c.replans, c.replan_failures) == (1, 0, 0)
    assert c.replans_skipped == len(log.t) and bool(np.all(log.skipped))
    # every decision compares against the first plan's catch point at its catch time
    np.testing.assert_array_equal(log.t_f, np.full(len(log.t), log.t_f[0]))
    np.testing.assert_allclose(log.c_plan, np.tile(log.c_plan[0], (len(log.t), 1)), atol=1e-12)
    assert res.flight.plan is res.flight.first_plan
    landing = res.flight.landing
    if landing is not None:  # it follows the frames after the last decision
        assert landing.t_prediction > log.t[-1]


def test_a_moderate_tolerance_skips_exactly_the_small_moves(
    runs: dict[float, PizzaResult],
) -> None:
    res, base = runs[MODERATE], runs[0.0]
    log, c = _log(res), res.catch
    assert c is not None
    radius = float(np.max(np.linalg.norm(fingers_in_tool(res.toss)[:, :2], axis=1)))
    moved = _moved(log, radius)
    np.testing.assert_allclose(moved, log.moved, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(log.skipped, moved < MODERATE)
    assert 0 < c.replans_skipped < len(log.t)  # the tolerance separates the run's moves
    assert c.replans_skipped == int(np.sum(moved < MODERATE))
    assert c.replans + c.replan_failures == int(np.sum(moved >= MODERATE))
    # the plan in force: the one made at the last frame not skipped (the catch time kept)
    assert c.replan_failures == 0  # a failed replan keeps its plan: none on this run
    chained = 0
    for i in range(1, len(log.t)):
        if log.t_f[i] != log.t_f[i - 1]:
            continue  # a replan moved the catch time: its flight is compared there
        source = log.c_plan[i - 1] if log.skipped[i - 1] else log.c_new[i - 1]
        np.testing.assert_allclose(log.c_plan[i], source, atol=1e-9)
        chained += 1
    assert chained >= len(log.t) // 2
    # the predictions are the estimator's: those of the run that never skips, frame by frame
    b = _log(base)
    rows = np.minimum(np.searchsorted(b.t, log.t), len(b.t) - 1)
    same = (b.t[rows] == log.t) & (b.t_f[rows] == log.t_f)  # the same frame and catch time
    assert np.any(same)
    np.testing.assert_allclose(log.c_new[same], b.c_new[rows[same]], atol=1e-12)
    np.testing.assert_allclose(log.n_new[same], b.n_new[rows[same]], atol=1e-12)
