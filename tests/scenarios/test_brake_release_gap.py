"""The hand after a perturbed release: out of the dough, falling behind it by the brake's margin.

A 60-run campaign of ``examples/campaign_robustness.toml`` judged 26 runs ``collided`` within
the separation brake's first milliseconds (the fingertips 0.05 um to 0.12 mm inside the
dough). Measured on runs 0-19: against the dough's flight integrated finely from the tracked
release, the executed hand is never inside; the overlap is the judge's dough between camera
instants (the flight's logged "true" dough is ballistic in position and first order in
orientation, ``R exp(s omega)``, off by up to 0.2 mm at the rim of a spinning, tilting disc
within a 10 ms camera period). The last test states what the judge must see: it failed until
the flight phase logged the true dough at its control ticks integrated from the camera
instant (one RKMK4 step, as its truth).

Ground truth here: the dough's flight from the tracked release state, RKMK4 at 0.1 ms (50
times finer than the run's 5 ms truth; the error falls as ``h^4``) with the run's own air
wrench, at the executed control ticks of the start window (:mod:`~tosscatch.scenarios.pizza.
separation`). The brake's design: relative to the ballistic dough the hand falls away along
the release normal at ``brake_margin g``, so the gap grows as ``brake_margin g t^2 / 2``.
The tolerance of that growth is the run's own: the executed hand's largest displacement from
the brake's reference (fingertips and palm), plus the air's displacement of the dough from
the ballistic path (``|a_air| t^2 / 2``, the fine truth's acceleration minus gravity).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tosscatch.bodies import aero_wrench, simulate_flight
from tosscatch.grasp import hand_clearance
from tosscatch.scenarios.pizza import PizzaConfig, run_pizza
from tosscatch.scenarios.pizza.samples import after_release, fingers_in_tool

# release twist perturbations [v; w] (body; m/s, rad/s) and camera rates [Hz], rounded from
# runs 0, 5 and 10 of examples/campaign_robustness.toml (each judged inside the dough then)
RELEASES = [
    ((0.08, -0.06, 0.0, 1.15, 0.21, 0.0), 200.0),
    ((0.07, -0.14, 0.0, 1.2, -0.54, 0.0), 100.0),
    ((0.11, -0.03, 0.0, 0.67, -1.05, 0.0), 100.0),
]
FINE_STEP = 1e-4  # [s] the ground truth's RKMK4 step


def _config(perturbation: tuple[float, ...], camera_rate: float) -> PizzaConfig:
    cfg = PizzaConfig()
    return dataclasses.replace(
        cfg,
        toss=dataclasses.replace(cfg.toss, twist_perturbation=perturbation),
        camera=dataclasses.replace(cfg.camera, rate=camera_rate),
    )


@dataclasses.dataclass(frozen=True)
class _Window:
    """The start window's executed ticks against the fine truth."""

    t: np.ndarray  # [s] since the release
    gap_fine: np.ndarray  # [m] executed hand against the fine truth
    gap_judged: np.ndarray  # [m] executed hand against the run's logged true dough
    hand_error: np.ndarray  # [m] largest hand-point displacement, executed vs reference
    air: np.ndarray  # [m] |a_air| t^2 / 2 of the fine truth
    margin: float  # [-] toss.brake_margin
    gravity: float  # [m/s^2]
    judged_min: float | None  # the run's own min_clearance_in_start_window_m


def _hand(T: np.ndarray, fingers_tool: np.ndarray) -> np.ndarray:
    """Fingertips then the palm centre (N, k + 1, 3), world, at tool poses ``T`` (N, 4, 4)."""
    tips = T[:, None, :3, 3] + np.einsum("nij,kj->nki", T[:, :3, :3], fingers_tool)
    return np.concatenate([tips, T[:, None, :3, 3]], axis=1)


def _window(cfg: PizzaConfig) -> _Window:
    res = run_pizza(cfg)
    flight, toss = res.flight, res.toss
    assert flight is not None and flight.separation is not None and res.catch is not None
    brake, fingers_tool = flight.separation, fingers_in_tool(toss)
    s = after_release(flight, fingers_tool)
    t = s.t - flight.t_release
    inside = t <= brake.duration + 1e-12
    t, s_t = t[inside], s.t[inside]
    wrench = aero_wrench(cfg.aero.model(), flight.dough.shape) if cfg.aero.enabled else None
    span = float(t[-1]) + 10 * FINE_STEP  # past the window: central differences at its end
    truth = simulate_flight(
        flight.dough, toss.release, span, FINE_STEP, wrench=wrench, gravity=cfg.gravity
    )
    k = np.rint((s_t - truth.t[0]) / (truth.t[1] - truth.t[0])).astype(int)
    assert np.allclose(truth.t[k], s_t, atol=1e-9)
    T_fine = np.tile(np.eye(4), (len(k), 1, 1))
    T_fine[:, :3, :3], T_fine[:, :3, 3] = truth.R[k], truth.p[k]
    hand = _hand(s.T_tool[inside], fingers_tool)
    r, h = s.radius[inside], s.thickness[inside]
    T_ref = np.array([brake.reference(x).T_world_ref for x in s_t])
    a = np.gradient(np.gradient(truth.p, truth.t, axis=0), truth.t, axis=0)[k]
    a_air = a + np.array([0.0, 0.0, cfg.gravity])
    return _Window(
        t=t,
        gap_fine=hand_clearance(T_fine, r, h, hand).per_sample,
        gap_judged=hand_clearance(s.T_dough[inside], r, h, hand).per_sample,
        hand_error=np.max(np.linalg.norm(hand - _hand(T_ref, fingers_tool), axis=2), axis=1),
        air=0.5 * np.maximum.accumulate(np.linalg.norm(a_air, axis=1)) * t**2,
        margin=cfg.toss.brake_margin,
        gravity=cfg.gravity,
        judged_min=res.catch.hand_clearance.min_clearance_in_start_window_m,
    )


@pytest.fixture(scope="module", params=RELEASES, ids=["run0", "run5", "run10"])
def window(request) -> _Window:
    return _window(_config(*request.param))


def test_the_hand_stays_out_of_the_true_dough(window: _Window) -> None:
    assert len(window.t) > 10  # the whole start window, tick by tick
    assert float(np.min(window.gap_fine)) >= 0.0


def test_the_gap_grows_at_the_brake_margin(window: _Window) -> None:
    w = window
    design = 0.5 * w.margin * w.gravity * w.t**2
    assert np.all(w.gap_fine >= design - (w.hand_error + w.air))
    # and not by a gap that is there from the start: the design at the window's end
    assert w.gap_fine[-1] >= design[-1] - (w.hand_error[-1] + w.air[-1]) > 0.0


def test_the_judge_sees_the_hand_out_of_the_dough(window: _Window) -> None:
    assert float(np.min(window.gap_fine)) >= 0.0
    assert np.all(window.gap_judged >= 0.0)
    assert window.judged_min is not None and window.judged_min >= 0.0
