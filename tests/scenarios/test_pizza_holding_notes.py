"""The impact and absorb notes follow the data: synthetic results flip every conclusion."""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import numpy as np

from tosscatch.robots import LimitUsage
from tosscatch.scenarios.pizza import PizzaConfig
from tosscatch.scenarios.pizza.catch import AbsorbSummary, HandClearance, Impact
from tosscatch.scenarios.pizza.paper import _clearance_note, absorb_note, impact_note


def _usage(position: float = 0.5, velocity: float = 0.5, torque: float = 0.1) -> LimitUsage:
    return LimitUsage(
        np.array([position, 0.1]), np.array([0.2, velocity]), np.array([torque, 0.0]),
        {"position": 1.0, "velocity": 1.1, "torque": 1.2},
    )  # fmt: skip


PLAN: dict[str, float | str] = {
    "status": "ok", "translation_time": 0.3, "spin_time": 1.33, "spin_time_bound": 1.29,
    "mu_planned": 0.62, "mu_limit": 0.64, "contact_speed_bound": 0.8,
}  # fmt: skip


def _absorb(**changes: object) -> AbsorbSummary:
    base = AbsorbSummary(
        status="at_rest", duration=1.58, mu_required=0.62, limit_usage=_usage(), at_rest=True,
        slip=False, final_speed=3e-6, projected_residual={}, plan=dict(PLAN),
        limit_usage_at_contact=_usage(velocity=0.3),
    )  # fmt: skip
    return replace(base, **changes)  # type: ignore[arg-type]


def _note(absorb: AbsorbSummary) -> str:
    notes = absorb_note(absorb, PizzaConfig())
    assert len(notes) == 1
    return notes[0]


def test_the_absorb_note_reads_its_numbers() -> None:
    note = _note(_absorb())
    assert "spin in 1.33 s" in note and "velocity falls to rest in 0.30 s" in note
    assert "need mu = 0.62, within mu = 0.8" in note
    assert "stay within their limits" in note and "at rest on the hand" in note
    assert "gives 1.29 s" in note and "mu / 1.25 = 0.64" in note


def test_slip_flips_the_friction_sentence() -> None:
    note = _note(_absorb(status="slip", mu_required=2.41, slip=True))
    assert "need mu = 2.41, more than mu = 0.8: the dough slips" in note
    assert "within mu" not in note


def test_limits_flip_and_name_an_inherited_excess() -> None:
    own = _note(_absorb(status="limits_exceeded", limit_usage=_usage(velocity=1.2)))
    assert "exceed their limits" in own and "velocity 1.20" in own
    assert "contact state" not in own  # the contact was within its limits
    inherited = _absorb(
        status="limits_exceeded", limit_usage=_usage(velocity=1.34),
        limit_usage_at_contact=_usage(velocity=1.34),
        plan={**PLAN, "contact_speed_bound": 1.31},
    )  # fmt: skip
    note = _note(inherited)
    assert "already uses 1.34 of a velocity limit" in note and "at least 1.31" in note
    below = _note(replace(inherited, plan={**PLAN, "contact_speed_bound": 0.9}))
    assert "already uses 1.34" in below and "linear programme" not in below


def test_rest_and_divergence_flip() -> None:
    moving = _note(_absorb(status="not_at_rest", at_rest=False, final_speed=0.03))
    assert "not at rest" in moving and "0.03" in moving
    diverged = _note(_absorb(status="non_finite", at_rest=False, duration=0.026))
    assert "diverged" in diverged and "0.026 s" in diverged and "linear programme" not in diverged
    singular = _note(
        _absorb(status="non_finite", duration=0.026, plan={**PLAN, "contact_speed_bound": 7.47})
    )
    assert "at least 7.47 of the speed limits" in singular
    infeasible = _note(_absorb(plan={**PLAN, "status": "infeasible"}))
    assert "no spin-down up to 5 s" in infeasible
    assert absorb_note(None, PizzaConfig()) == []


def _impact(v: float, w: float) -> Impact:
    return Impact(v, -v, w, 0.5 * 0.4 * v * v, needs_contact_simulation=False)


def test_the_impact_note_follows_the_mode_and_the_targets() -> None:
    (both,) = impact_note("matched", _impact(0.02, 0.5))
    assert "within both" in both and "0.020 m/s" in both
    (speed,) = impact_note("matched", _impact(0.065, 0.5))
    assert "the spin within the issue's target, the speed not" in speed
    (spin,) = impact_note("matched", _impact(0.02, 1.31))
    assert "the speed within the issue's target, the spin not" in spin
    (neither,) = impact_note("matched", _impact(0.065, -1.31))
    assert "beyond both" in neither and "-1.31 rad/s" in neither
    (stop,) = impact_note("stop", _impact(1.35, 43.9))
    assert "contact simulation" in stop and "1.350 m/s" in stop and "+43.90 rad/s" in stop
    assert impact_note("matched", None) == []


def _clearance(start: float | None, after: float, inside: int) -> SimpleNamespace:
    return SimpleNamespace(
        hand_clearance=HandClearance(
            min_clearance_before_contact_m=after,
            time_s=1.25,
            point="finger 3",
            samples_inside_dough=inside,
            fingertips_at_t_f_m=0.0,
            window_before_t_f_s=0.05,
            start_window_s=0.09,
            min_clearance_in_start_window_m=start,
        )
    )


def test_the_clearance_note_names_where_the_hand_was_inside() -> None:
    (brake,) = _clearance_note(_clearance(-1.4e-5, 7.9e-3, 3))  # type: ignore[arg-type]
    assert "0.01 mm inside" in brake and "brake's first 90 ms" in brake
    assert "7.9" not in brake and "after the brake" not in brake  # 7.9 mm below is clear
    (later,) = _clearance_note(_clearance(2e-3, -1.66e-2, 166))  # type: ignore[arg-type]
    assert "finger 3 16.60 mm inside it at t = 1.250 s, after the brake" in later
    assert "brake's first" not in later and "166 control ticks" in later
    assert _clearance_note(_clearance(-1e-3, 7.9e-3, 0)) == []  # type: ignore[arg-type]
