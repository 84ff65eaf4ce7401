"""The paper preset reproduces the stored summary of the default run before the phase redesign.

``tests/data/pizza_default_summary.json`` is the ``summary.json`` of ``tosscatch pizza`` with
the defaults on the commit before the scenario became a pipeline of phases (the defaults then
were the paper's toss; since the planned toss became the default, the same run is
``tosscatch pizza --preset paper``, :func:`~tosscatch.scenarios.pizza.paper_preset`), with
the fields that differ between two executions removed (``timing``, ``created_utc``, ``package``,
``package_version``). Every numeric leaf of today's summary must equal the stored one to
1e-9 (relative or absolute) and every stored key must still exist.

Deliberate exceptions, each with its reason:

- keys added since (``preset``, ``toss.mode``, the planned toss's keys) are not in the
  stored file; every stored key is still compared.
- ``status`` and ``reason``: the headline status no longer hides a failed phase (issue 12):
  the default toss needs more friction than the fingers have (toss status
  ``friction_exceeded``), so the headline is ``toss_friction_exceeded`` while
  ``catch.status`` keeps the geometric result ``caught``. The stored file keeps the old
  headline; this test checks the new one against the phases' statuses instead.

- ``catch.outcome`` (new, issue 14): the paper's ``stop`` catch is ``caught`` at t_f
  (``catch.status``, unchanged) but does not hold the dough: ``limits_exceeded`` (the limits
  from the release to contact; a ``stop`` catch's impact needs contact simulation too).

- ``catch.hand_clearance.min_clearance_before_contact_m`` and ``.time_s``, and
  ``catch.revolutions`` (issue 14): computed from the logged true dough, which between camera
  instants was a ballistic, first-order extrapolation (up to 0.2 mm off at the rim) and is now
  integrated from the camera instant as the truth is: -16.634 mm at 0.182 s became -16.630 mm
  at 0.181 s, and 3.2621 revolutions 3.2604. Checked to 1e-2 (relative; one 1 ms tick of
  0.18 s) instead.

- ``toss.mu_required`` (issue 18): the friction requirement is now the certified optimum of the
  fixed-normal problem (:mod:`tosscatch.grasp.friction`, to 1e-9) instead of the top of a
  bisection bracket of relative width ``RTOL`` = 1e-6 whose steps Clarabel judged within
  ``FEASIBILITY_TOL``: 1.8452093005 became 1.8452083447 (-5.2e-7). Checked to 2e-6 (relative;
  the bracket's width plus the tolerance's share) instead.

The run is the paper preset (its toss and ``stop`` catch), the configuration the stored file
was made with. Later changes of the default run by design (a planned toss, an absorbing
catch, ...) replace the stored file and state their reason in the commit that does so.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest

from tosscatch.io.run_folder import to_jsonable
from tosscatch.scenarios.pizza import paper_preset, run_pizza, summary_of

BASELINE = Path(__file__).resolve().parents[1] / "data" / "pizza_default_summary.json"
TOLERANCE = 1e-9
CHANGED_BY_DESIGN = {"status", "reason"}
ADDED_BY_WRITER = {"figures", "scenario"}  # written by tosscatch pizza, not by the scenario
JUDGED_DOUGH = {  # from the logged true dough, integrated between camera instants since
    "catch.hand_clearance.min_clearance_before_contact_m",
    "catch.hand_clearance.time_s",
    "catch.revolutions",
}
JUDGED_TOLERANCE = 1e-2  # [-] relative: one control tick of 0.18 s, a 1e-3 turn of 3.26
FRICTION_OPTIMUM = {"toss.mu_required"}  # the optimum, no longer a bisection bracket's top
FRICTION_TOLERANCE = 2e-6  # [-] relative: the bracket's RTOL 1e-6 and the tolerance's share


def _leaves(value: Any, path: str = "") -> dict[str, Any]:
    """Every leaf of a JSON tree by its dotted path (list entries as ``[i]``)."""
    if isinstance(value, dict):
        out: dict[str, Any] = {}
        for key, item in value.items():
            out.update(_leaves(item, f"{path}.{key}" if path else key))
        return out
    if isinstance(value, list):
        out = {}
        for i, item in enumerate(value):
            out.update(_leaves(item, f"{path}[{i}]"))
        return out
    return {path: value}


@pytest.fixture(scope="module")
def summaries() -> tuple[dict[str, Any], dict[str, Any]]:
    stored = json.loads(BASELINE.read_text())
    result = run_pizza(paper_preset())
    now = to_jsonable(summary_of(result))
    now.pop("timing")
    return stored, now


def test_every_stored_number_is_reproduced(
    summaries: tuple[dict[str, Any], dict[str, Any]],
) -> None:
    stored, now = summaries
    old, new = _leaves(stored), _leaves(now)
    checked = 0
    for path, value in old.items():
        top = path.split(".")[0].split("[")[0]
        if top in CHANGED_BY_DESIGN or top in ADDED_BY_WRITER:
            continue
        assert path in new, f"summary key {path} disappeared"
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            if not isinstance(value, str):  # sentences may quote new wording; numbers may not
                assert new[path] == value, path
            continue
        got = new[path]
        assert isinstance(got, (int, float)) and not isinstance(got, bool), path
        tol = TOLERANCE
        if path in JUDGED_DOUGH:
            tol = JUDGED_TOLERANCE
        elif path in FRICTION_OPTIMUM:
            tol = FRICTION_TOLERANCE
        assert math.isclose(got, value, rel_tol=tol, abs_tol=TOLERANCE), (path, got, value)
        checked += 1
    assert checked > 200  # the comparison really walked the summary


def test_the_headline_reports_the_first_failed_phase(
    summaries: tuple[dict[str, Any], dict[str, Any]],
) -> None:
    stored, now = summaries
    assert stored["status"] == "caught" and stored["toss"]["status"] == "friction_exceeded"
    assert now["toss"]["status"] == "friction_exceeded"
    assert now["catch"]["status"] == "caught"  # the geometric catch at t_f, as stored
    assert now["catch"]["outcome"] == "limits_exceeded"  # the paper's toss enforces none
    assert now["status"] == "toss_friction_exceeded"
    assert now["params"]["preset"] == "paper" and now["params"]["toss"]["mode"] == "paper"
