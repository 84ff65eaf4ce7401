"""Every status of the pizza scenario, by phase, and the rule that makes the headline.

Each phase reports a status of its own ``Literal`` type; the run's headline
(:data:`RunStatus`, ``summary.json``'s ``"status"``) never hides a failed phase: it is
``"caught"`` only when every phase stayed within its model's assumptions (toss ``"ok"``,
flight and catch ``"caught"``); otherwise it is the status of the first phase, in pipeline
order, that did not:

- a toss that did not release the dough: ``"toss_failed"`` (the toss status says why);
- a toss that released the dough outside its model (friction, limits, a pulling finger, a
  hand that does not clear the dough after the release):
  ``"toss_"`` + the toss status, e.g. ``"toss_friction_exceeded"``, while the flight and
  catch still run and their result stays under ``summary.json``'s ``"catch"``
  (``catch.status``, the geometric catch);
- a flight/catch failure: its own status (``"no_catch"``, ``"unreachable"``,
  ``"timeout"``, ``"non_finite"``, ``"no_touch"`` (the landing closed its gap plus three
  standard deviations of the estimate without touching the dough), ``"missed"``), or a
  catch that does not hold the dough
  (:mod:`~tosscatch.scenarios.pizza.catch`): ``"collided"`` (the hand came within the
  approach margin before contact), ``"limits_exceeded"`` (the arm's limits from the release
  to contact), ``"impact_unresolved"`` (``stop`` mode: the impact's outcome needs contact
  simulation), ``"not_held"`` (the absorb did not bring the dough to rest within the
  friction cones and limits).
"""

from __future__ import annotations

from typing import Literal, get_args

__all__ = [
    "CATCH_FAILURES",
    "TOSS_MODEL_FAILURES",
    "CatchStatus",
    "FlightStatus",
    "RunStatus",
    "TossStatus",
    "headline_status",
]

#: The toss phase (:mod:`tosscatch.scenarios.pizza.toss`).
TossStatus = Literal[
    "ok",
    "friction_exceeded",
    "pulling_finger",
    "below_min_normal_force",
    "limits_exceeded",
    "not_released",
    "arm_singular",
    "non_finite",
    "separation_failed",
]

#: The flight phase (:mod:`~tosscatch.scenarios.pizza.flight`): it reached the plan's catch
#: time, or why it ended earlier.
FlightStatus = Literal[
    "reached_t_f", "no_catch", "unreachable", "timeout", "non_finite", "no_touch"
]

#: The flight and catch phases (:mod:`~tosscatch.scenarios.pizza.flight`,
#: :mod:`~tosscatch.scenarios.pizza.catch`): the geometric catch at t_f, or why none.
CatchStatus = Literal[
    "caught",
    "missed",
    "collided",
    "limits_exceeded",
    "impact_unresolved",
    "not_held",
    "no_catch",
    "unreachable",
    "timeout",
    "non_finite",
    "no_touch",
]

#: The headline of a run (module docstring): a catch status, or the toss's failure.
RunStatus = Literal[
    CatchStatus,
    "toss_failed",
    "toss_friction_exceeded",
    "toss_pulling_finger",
    "toss_below_min_normal_force",
    "toss_limits_exceeded",
    "toss_separation_failed",
]

#: Toss statuses of a released dough whose toss broke the model's assumptions.
TOSS_MODEL_FAILURES: tuple[TossStatus, ...] = (
    "friction_exceeded",
    "pulling_finger",
    "below_min_normal_force",
    "limits_exceeded",
    "separation_failed",
)
#: Catch statuses other than ``"caught"``.
CATCH_FAILURES: tuple[CatchStatus, ...] = tuple(s for s in get_args(CatchStatus) if s != "caught")

_TOSS_HEADLINE: dict[TossStatus, RunStatus] = {
    "friction_exceeded": "toss_friction_exceeded",
    "pulling_finger": "toss_pulling_finger",
    "below_min_normal_force": "toss_below_min_normal_force",
    "limits_exceeded": "toss_limits_exceeded",
    "separation_failed": "toss_separation_failed",
}


def headline_status(toss: TossStatus, catch: CatchStatus | None) -> RunStatus:
    """The run's status from its phases' (module docstring); ``catch`` None: not reached."""
    if catch is None or toss not in ("ok", *TOSS_MODEL_FAILURES):
        return "toss_failed"
    if toss != "ok":
        return _TOSS_HEADLINE[toss]
    return catch
