"""One planned toss shared by the tests of this folder (a plan takes a few seconds)."""

from __future__ import annotations

import pytest
from toss_plan_support import make_problem

from tosscatch.planning.toss import TossPlan, TossProblem, plan_toss

FEASIBLE = (0.02, 0.5)  # [m], [-]: inside the RoDyMan map's feasible region


@pytest.fixture(scope="session")
def problem() -> TossProblem:
    return make_problem(*FEASIBLE)


@pytest.fixture(scope="session")
def plan(problem: TossProblem) -> TossPlan:
    return plan_toss(problem)
