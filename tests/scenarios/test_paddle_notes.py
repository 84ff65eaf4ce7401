"""The paddle notes follow the data: synthetic results flip every conclusion they draw."""

from __future__ import annotations

from dataclasses import replace

import pytest

from tosscatch.scenarios.paddle.comparison import CaseFacts, ComparisonFacts, paddle_notes
from tosscatch.scenarios.paddle.flexibility import Limiting
from tosscatch.scenarios.paddle.methods import WorkspaceError


def _violation(name: str, worst: float, limit: float) -> dict[str, float | str]:
    side = "lower" if worst < limit else "upper"
    return {
        "side": side,
        "limit": limit,
        "worst": worst,
        "excess": abs(worst - limit),
        "excess_normalized": 0.05,
        "t_worst": 0.03,
        "t_first": 0.02,
        "t_last": 0.04,
    }


Q3 = {"q3": _violation("q3", -0.001, 0.0)}
QDOT = {"qdot2": _violation("qdot2", -6.6, -6.0)}
TAU = {"tau1": _violation("tau1", 55.0, 50.0)}


def _case(name: str, violations=None, margin=None, k=None, tau=(10.0, 5.0)) -> CaseFacts:
    violations = {} if violations is None else violations
    optimised = name[:2] != "S1"
    return CaseFacts(
        name=name,
        feasible=not violations,
        violations=violations,
        max_abs_torque_Nm=tau,
        min_margin=(margin if margin is not None else 0.1) if optimised else None,
        starts=2 if optimised else None,
        k=k,
        paper_violations=Q3 if optimised else None,
    )


def _facts(**changes) -> ComparisonFacts:
    cases = {
        "S1a": _case("S1a", QDOT, tau=(36.8, 20.0)),
        "S1b": _case("S1b", QDOT, tau=(30.8, 20.0)),
        "S2a": _case("S2a", {**Q3, **QDOT}, margin=-0.054),
        "S2b": _case("S2b"),
        "S3a": _case("S3a", {**Q3, **QDOT}, margin=-0.051, k=-0.013),
        "S3b": _case("S3b", k=0.08),
    }
    cases.update(changes.pop("cases", {}))
    base = ComparisonFacts(
        virtual_joint_angle_deg=0.0,
        tau_limit_Nm=50.0,
        cases=cases,
        fig5_lowest_q3_m=[-8.1e-4, -8.1e-4, -8.1e-4],
        empty_studies={"S2a": ["gamma_rel"], "S2b": []},
        configured_heading_deg=-39.0,
        configured_rms=0.21,
        best_heading_deg=-36.2,
        best_rms=0.008,
        scan_deg=(-47.0, -31.0),
        scan_step_deg=0.05,
        paper_s2a_at_best_feasible=True,
        paper_s2a_at_best_q3_range_m=(2.5e-4, 0.015),
        gamma_s2b_g=(-1.4, 10.4),
        gamma_s2b_limiting=Limiting(lower=("qdot1",), upper=("tau1",)),
        experiment_workspace=WorkspaceError(4e-11, 3e-6),
    )
    return replace(base, **changes)


def _note(facts: ComparisonFacts, start: str) -> str:
    found = [n for n in paddle_notes(facts) if n.startswith(start)]
    assert len(found) == 1, (start, paddle_notes(facts))
    return found[0]


def _has(facts: ComparisonFacts, start: str) -> bool:
    return any(n.startswith(start) for n in paddle_notes(facts))


def test_failure_cause_follows_the_violated_constraints() -> None:
    kin = _note(_facts(), "S2a:")
    assert "The failure is kinematic" in kin and "dynamic" not in kin
    dyn = _note(_facts(cases={"S2a": _case("S2a", TAU, margin=-0.01)}), "S2a:")
    assert "The failure is dynamic" in dyn and "kinematic" not in dyn
    both = _note(_facts(cases={"S2a": _case("S2a", {**Q3, **TAU}, margin=-0.01)}), "S2a:")
    assert "both kinematic (q3) and dynamic (tau1" in both


def test_a_feasible_case_gets_no_failure_note() -> None:
    assert _has(_facts(), "S3a:")
    assert not _has(_facts(cases={"S3a": _case("S3a", k=0.0)}), "S3a:")


@pytest.mark.parametrize(
    ("s3_margin", "expected", "absent"),
    [(-0.051, "the gradient term raises", "does not help"), (-0.06, "does not help", "raises")],
)
def test_gradient_term_verdict_follows_the_margins(s3_margin, expected, absent) -> None:
    facts = _facts(cases={"S3a": _case("S3a", {**Q3, **QDOT}, margin=s3_margin, k=-0.01)})
    note = _note(facts, "S3a:")
    assert expected in note and absent not in note


def test_rate_independence_is_claimed_only_when_the_sweep_shows_it() -> None:
    assert "finds S2 rate independent" in _note(_facts(), "S2a:")
    varying = _note(_facts(fig5_lowest_q3_m=[-8e-4, -2e-3, 1e-3]), "S2a:")
    assert "varying with gamma_rel" in varying and "rate independent here" not in varying


def test_s1_note_checks_velocities_and_torques() -> None:
    note = _note(_facts(), "S1:")
    assert "violate the velocity limits, as in the paper" in note
    assert "stay below the torque limit" in note
    calm = {"S1a": _case("S1a", tau=(36.8, 1.0)), "S1b": _case("S1b", tau=(30.8, 1.0))}
    note = _note(_facts(cases=calm), "S1:")
    assert "stays within the velocity limits, unlike the paper" in note
    strong = {
        "S1a": _case("S1a", {**QDOT, **TAU}, tau=(55.0, 1.0)),
        "S1b": _case("S1b", {**QDOT, **TAU}, tau=(56.0, 1.0)),
    }
    note = _note(_facts(cases=strong), "S1:")
    assert "exceed the torque limit, as in the paper" in note and "stay below" not in note
    one = {"S1a": _case("S1a", QDOT, tau=(36.8, 1.0)), "S1b": _case("S1b", tau=(30.8, 1.0))}
    assert "only S1a violates the velocity limits" in _note(_facts(cases=one), "S1:")


def test_consistency_note_follows_the_scan() -> None:
    note = _note(_facts(), "Consistency")
    assert "2.8 deg shallower" in note and "S2a and S3a have no feasible c" in note
    steeper = _note(_facts(best_heading_deg=-41.0), "Consistency")
    assert "2.0 deg steeper" in steeper
    flat = _note(_facts(best_rms=0.2), "Consistency")
    assert "does not single out another heading" in flat and "thus fit" not in flat
    same = _note(_facts(best_heading_deg=-39.0, best_rms=0.21), "Consistency")
    assert "the published numbers fit this task" in same
    feasible = {name: _case(name, k=0.0) for name in ("S2a", "S3a")}
    assert "every optimised case is feasible" in _note(_facts(cases=feasible), "Consistency")


def test_gamma_note_names_the_limiting_constraints_against_the_paper() -> None:
    note = _note(_facts(), "S2b gamma_rel")
    assert "upper end is set by tau1 (as in the paper)" in note
    assert "lower end by qdot1 (paper: q3)" in note
    assert "torques are lower than the paper's" not in note  # tau1 does limit it
    soft = _note(_facts(gamma_s2b_limiting=Limiting(("q3",), ("qdot1",))), "S2b gamma_rel")
    assert "upper end is set by qdot1 (paper: tau1)" in soft
    assert "lower end by q3 (as in the paper)" in soft
    assert "torques are lower than the paper's" in soft
    assert _has(_facts(gamma_s2b_g=None, gamma_s2b_limiting=None), "S2b has no feasible")
