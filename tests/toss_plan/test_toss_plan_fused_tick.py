"""The tracking loop's compiled paths against the NumPy loop they replace, tick by tick, over
the planned toss of this folder and an absorb from a matched contact at the home pose: each
tick as one compiled call (look-ahead, toss law, finger wrench, RKMK4 substeps;
``fused="tick"``) and the motion's ticks as one compiled call (``fused=True``), which does the
same arithmetic as the per-tick call and must give the same log to the bit (the constraint
residual, compiled there, to 1e-12); a tick the compiled loop declines is done by the NumPy
path and the loop resumes after it."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from absorb_support import home_contact
from tosscatch.bodies import Dough, DoughState
from tosscatch.bodies.shape import SpinStretchShape
from tosscatch.control.toss import TossController
from tosscatch.grasp import GraspedSystem
from tosscatch.planning.toss import track_motion
from tosscatch.scenarios.pizza import absorb
from tosscatch.scenarios.pizza.absorb import AbsorbSetup

K_D = 95.0 * np.eye(6)  # [1/s] the paper's gain
TWIST_TOOL = np.array([0.0, 0.0, -0.6, 0.9, -0.4, 49.0])  # [m/s, rad/s] a tilted matched contact
REL = 1e-12  # agreement relative to each logged quantity's largest magnitude
RESIDUAL = 1e-12  # [m/s, rad/s | m, rad] the compiled constraint residual against NumPy's


class CountingController(TossController):
    """The toss law, counting the ticks its per-tick call completes and the calls of its
    loop; ``declined`` ticks (by index) are declined by both, as a singular system is."""

    def __init__(self, K_d: Any, V_d: Any, declined: tuple[int, ...] = ()) -> None:
        super().__init__(K_d, V_d)
        self.declined = declined
        self.fused_ticks = 0
        self.loop_calls = 0
        self._tick = 0

    def tracking_tick(self, *args: Any) -> Any:
        i, self._tick = self._tick, self._tick + 1
        out = None if i in self.declined else super().tracking_tick(*args)
        self.fused_ticks += out is not None
        return out

    def tracking_ticks(self, system: Any, state: Any, tau: Any, refs: Any, *rest: Any) -> Any:
        self.loop_calls += 1
        if self.declined:  # a non-finite law at those ticks: the kernel's step declines
            refs = refs.copy()
            refs[list(self.declined)] = np.nan
        return super().tracking_ticks(system, state, tau, refs, *rest)


def _agree(reference: dict[str, list[Any]], fused: dict[str, list[Any]]) -> None:
    assert reference.keys() == fused.keys()
    for k in reference:
        a, b = np.array(reference[k]), np.array(fused[k])
        assert a.shape == b.shape, k
        np.testing.assert_array_equal(np.isnan(b), np.isnan(a), err_msg=k)
        scale = max(1.0, float(np.nanmax(np.abs(a), initial=0.0)))
        gap = float(np.nanmax(np.abs(a - b), initial=0.0))
        assert gap <= REL * scale, (k, gap)


def _identical(tick: dict[str, list[Any]], loop: dict[str, list[Any]]) -> None:
    assert tick.keys() == loop.keys()
    for k in tick:
        a, b = np.array(tick[k]), np.array(loop[k])
        assert a.shape == b.shape, k
        if k == "res":  # compiled in the loop, NumPy's in the per-tick path
            np.testing.assert_allclose(b, a, rtol=0, atol=RESIDUAL)
        else:
            np.testing.assert_array_equal(b, a, err_msg=k)


def _three(system: GraspedSystem, motion: Any, law: CountingController, state: Any, **kw: Any):  # type: ignore[no-untyped-def]
    ref = track_motion(system, motion, law, state, fused=False, **kw)
    assert law.fused_ticks == law.loop_calls == 0  # the reference never calls a compiled path
    law._tick = 0
    tick = track_motion(system, motion, law, state, fused="tick", **kw)
    assert law.loop_calls == 0
    loop = track_motion(system, motion, law, state, **kw)
    return ref, tick, loop


def _toss(problem: Any, plan: Any, dough: Dough | None = None) -> tuple[GraspedSystem, Any]:
    T = plan.toss
    body = problem.dough if dough is None else dough
    system = GraspedSystem(problem.robot, body, problem.grasp, problem.gravity)
    return system, system.initial_state(T.q[0], T.qdot[0], t=float(T.t[0]))


def test_the_compiled_paths_track_the_planned_toss_as_the_loop(problem, plan) -> None:
    T = plan.toss
    system, state = _toss(problem, plan)
    law = CountingController(K_D, problem.V_release)
    (log_a, end_a, ok_a), (log_b, end_b, ok_b), (log_c, end_c, ok_c) = _three(
        system, T, law, state, residuals=True
    )
    assert ok_a and ok_b and ok_c and law.fused_ticks == len(T.t) - 1  # every tick fused
    assert law.loop_calls == 1  # all ticks in one compiled call
    _agree(log_a, log_b)
    _identical(log_b, log_c)
    assert end_c.t == end_b.t == end_a.t
    np.testing.assert_allclose(end_b.qdot, end_a.qdot, rtol=0, atol=REL * 1e2)
    np.testing.assert_array_equal(end_c.qdot, end_b.qdot)
    np.testing.assert_array_equal(end_c.g_so, end_b.g_so)


def test_the_compiled_paths_track_an_absorb_as_the_loop(monkeypatch) -> None:
    c = home_contact(TWIST_TOOL)
    runs: list[tuple[Any, Any, Any, int]] = []

    def three(system, motion, controller, state, **kw):  # type: ignore[no-untyped-def]
        law = CountingController(controller.K_d, controller.V_d)
        ref, tick, loop = _three(system, motion, law, state, **kw)
        runs.append((ref, tick, loop, law.fused_ticks))
        return loop

    monkeypatch.setattr(absorb, "track_motion", three)
    R = c.g_so[:3, :3]
    truth = DoughState(p=c.g_so[:3, 3], v=R @ c.V_so[:3], R=R, omega=c.V_so[3:], t=0.0)
    absorb.absorb_phase(AbsorbSetup.of(c.cfg), c.robot, c.dough, c.grasp, c.q, c.qd, 0.0, truth)
    assert len(runs) == 1
    (log_a, _, ok_a), (log_b, _, ok_b), (log_c, _, ok_c), ticks = runs[0]
    assert ok_a and ok_b and ok_c and ticks == len(log_a["q"]) - 1 > 100
    _agree(log_a, log_b)
    _identical(log_b, log_c)


def test_a_stretching_dough_takes_its_inertias_tick_by_tick(problem, plan) -> None:
    """A dough whose inertia changes along the motion: the loop's per-tick inertias (from
    the clock as the steps advance it) are the per-tick call's."""
    r0, h0 = problem.dough.radius, problem.dough.thickness
    shape = SpinStretchShape(r0=r0, h0=h0, r_inf=1.3 * r0, tau=0.2, t0=float(plan.toss.t[0]))
    system, state = _toss(problem, plan, Dough(mass=problem.dough.mass, shape=shape))
    law = CountingController(K_D, problem.V_release)
    ref, tick, loop = _three(system, plan.toss, law, state, residuals=True)
    assert not system.dough.is_rigid and ref[2] and tick[2] and loop[2]
    _agree(ref[0], tick[0])
    _identical(tick[0], loop[0])


@pytest.mark.parametrize("declined", [(0,), (3, 4, 300), (747,)])
def test_a_declined_tick_is_done_by_numpy_and_the_loop_resumes(problem, plan, declined) -> None:
    """Ticks the compiled paths decline (the first, a run of two and one later, the last
    with a step): the same log from the per-tick call and the loop, within rounding of the
    NumPy loop's."""
    system, state = _toss(problem, plan)
    law = CountingController(K_D, problem.V_release, declined)
    ref, tick, loop = _three(system, plan.toss, law, state, residuals=True)
    assert ref[2] and tick[2] and loop[2]
    assert law.fused_ticks == len(plan.toss.t) - 1 - len(declined)
    assert law.loop_calls == 1 + len({i + 1 for i in declined} - {len(plan.toss.t) - 1})
    _agree(ref[0], tick[0])
    _identical(tick[0], loop[0])


def test_a_motion_that_blows_up_ends_its_log_alike(problem, plan) -> None:
    """Non-finite torques in the plan from tick 200 on: the state stops being finite and
    every path ends its log at the same tick, the last finite state."""
    T = plan.toss
    system, state = _toss(problem, plan)
    tau = T.tau.copy()
    tau[200:] = np.inf

    broken = SimpleNamespace(t=T.t, V_so=T.V_so, Vdot_so=T.Vdot_so, q=T.q, qdot=T.qdot, tau=tau)
    law = CountingController(K_D, problem.V_release)
    ref, tick, loop = _three(system, broken, law, state, residuals=True)
    assert not (ref[2] or tick[2] or loop[2])
    assert 150 < len(ref[0]["q"]) < len(T.t)
    assert len(ref[0]["F"]) == len(ref[0]["q"])  # a wrench for every logged state's tick
    _agree(ref[0], tick[0])
    _identical(tick[0], loop[0])


def test_a_law_without_a_fused_tick_takes_the_loop(problem, plan) -> None:
    T = plan.toss
    system, state = _toss(problem, plan)
    law = TossController(K_D, problem.V_release)

    class Plain:  # the law's command alone (the PlanController protocol)
        command = law.command

    log_a, _, _ = track_motion(system, T, Plain(), state)
    log_b, _, _ = track_motion(system, T, law, state)
    _agree(log_a, log_b)
