"""The tracking loop's fused tick (one compiled call: look-ahead, toss law, finger wrench,
RKMK4 substeps) against the NumPy loop it replaces, tick by tick, over the planned toss of
this folder and an absorb from a matched contact at the home pose."""

from __future__ import annotations

from typing import Any

import numpy as np

from absorb_support import home_contact
from tosscatch.bodies import DoughState
from tosscatch.control.toss import TossController
from tosscatch.grasp import GraspedSystem
from tosscatch.planning.toss import track_motion
from tosscatch.scenarios.pizza import absorb
from tosscatch.scenarios.pizza.absorb import AbsorbSetup

K_D = 95.0 * np.eye(6)  # [1/s] the paper's gain
TWIST_TOOL = np.array([0.0, 0.0, -0.6, 0.9, -0.4, 49.0])  # [m/s, rad/s] a tilted matched contact
REL = 1e-12  # agreement relative to each logged quantity's largest magnitude


class CountingController(TossController):
    """The toss law, counting the ticks its fused call completes."""

    fused_ticks = 0

    def tracking_tick(self, *args: Any) -> Any:
        out = super().tracking_tick(*args)
        self.fused_ticks += out is not None
        return out


def _agree(reference: dict[str, list[Any]], fused: dict[str, list[Any]]) -> None:
    assert reference.keys() == fused.keys()
    for k in reference:
        a, b = np.array(reference[k]), np.array(fused[k])
        assert a.shape == b.shape, k
        scale = max(1.0, float(np.max(np.abs(a))))
        assert np.max(np.abs(a - b)) <= REL * scale, (k, float(np.max(np.abs(a - b))))


def _both(system: GraspedSystem, motion: Any, law: CountingController, state: Any, **kw: Any):  # type: ignore[no-untyped-def]
    ref = track_motion(system, motion, law, state, fused=False, **kw)
    assert law.fused_ticks == 0  # the reference loop never calls the fused tick
    fused = track_motion(system, motion, law, state, **kw)
    return ref, fused


def test_the_fused_tick_tracks_the_planned_toss_as_the_loop(problem, plan) -> None:
    T = plan.toss
    system = GraspedSystem(problem.robot, problem.dough, problem.grasp, problem.gravity)
    state = system.initial_state(T.q[0], T.qdot[0], t=float(T.t[0]))
    law = CountingController(K_D, problem.V_release)
    (log_a, end_a, ok_a), (log_b, end_b, ok_b) = _both(system, T, law, state, residuals=True)
    assert ok_a and ok_b and law.fused_ticks == len(T.t) - 1  # every tick by the fused call
    _agree(log_a, log_b)
    assert end_b.t == end_a.t
    np.testing.assert_allclose(end_b.qdot, end_a.qdot, rtol=0, atol=REL * 1e2)


def test_the_fused_tick_tracks_an_absorb_as_the_loop(monkeypatch) -> None:
    c = home_contact(TWIST_TOOL)
    runs: list[tuple[Any, Any, int]] = []

    def both(system, motion, controller, state, **kw):  # type: ignore[no-untyped-def]
        law = CountingController(controller.K_d, controller.V_d)
        ref, fused = _both(system, motion, law, state, **kw)
        runs.append((ref, fused, law.fused_ticks))
        return fused

    monkeypatch.setattr(absorb, "track_motion", both)
    R = c.g_so[:3, :3]
    truth = DoughState(p=c.g_so[:3, 3], v=R @ c.V_so[:3], R=R, omega=c.V_so[3:], t=0.0)
    absorb.absorb_phase(AbsorbSetup.of(c.cfg), c.robot, c.dough, c.grasp, c.q, c.qd, 0.0, truth)
    assert len(runs) == 1
    (log_a, _, ok_a), (log_b, _, ok_b), ticks = runs[0]
    assert ok_a and ok_b and ticks == len(log_a["q"]) - 1 > 100
    _agree(log_a, log_b)


def test_a_law_without_a_fused_tick_takes_the_loop(problem, plan) -> None:
    T = plan.toss
    system = GraspedSystem(problem.robot, problem.dough, problem.grasp, problem.gravity)
    state = system.initial_state(T.q[0], T.qdot[0], t=float(T.t[0]))
    law = TossController(K_D, problem.V_release)

    class Plain:  # the law's command alone (the PlanController protocol)
        command = law.command

    log_a, _, _ = track_motion(system, T, Plain(), state)
    log_b, _, _ = track_motion(system, T, law, state)
    _agree(log_a, log_b)
