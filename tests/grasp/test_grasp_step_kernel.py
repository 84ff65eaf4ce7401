"""The compiled grasp step (:func:`tosscatch.grasp._kernels.rkmk4_step`) against the reference.

The reference is :class:`GraspedSystem` with ``_compiled = False``: Pinocchio's arm terms and
the step in NumPy (four ``_rates`` stages, Pinocchio's ``exp6``), which share no code with
the chain kernels. Every step of a planned toss (the default configuration's plan tracked by
``track_plan``) and of an absorb is repeated from the same state by the reference and both
new states are compared; the stretching dough (time-varying inertia) on random torques.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest
import scipy.linalg
from grasp_support import make_system, random_arm_state

from absorb_support import home_contact
from tosscatch.bodies import DoughState
from tosscatch.control.toss import TossController
from tosscatch.grasp import GraspedSystem, GraspState, _kernels
from tosscatch.robots import rodyman_right_arm
from tosscatch.scenarios.pizza import PizzaConfig, make_dough
from tosscatch.scenarios.pizza.absorb import AbsorbSetup, absorb_phase
from tosscatch.scenarios.pizza.planned_toss import planned_toss_phase

#: One step's difference, relative to the state's size (at least 1): the two paths round
#: differently (the chain's sums, the exponential); the largest seen is 1e-15 (toss, absorb).
REL = 1e-12
#: The same under random torques: the arm's terms agree to ~1e-15, but 5 N m on the light
#: wrist gives accelerations of ~1e4 rad/s^2 through a KKT matrix of condition ~3e3, so one
#: step's qdot differs by up to ~2e-12 (the NumPy step on the chain's terms equals the
#: compiled step to 4e-15: the difference is the terms' rounding, not the integrator).
REL_RANDOM = 1e-11


class Reference(GraspedSystem):
    _compiled = False


def _difference(a: GraspState, b: GraspState) -> float:
    """Largest entry of ``a - b`` over the state's fields, relative to the field's size."""
    worst = 0.0
    for x, y in ((a.g_so, b.g_so), (a.V_so, b.V_so), (a.q, b.q), (a.qdot, b.qdot)):
        worst = max(worst, float(np.abs(x - y).max()) / max(1.0, float(np.abs(y).max())))
    return worst


@pytest.fixture
def paired_steps(monkeypatch: pytest.MonkeyPatch) -> Iterator[list[float]]:
    """Every compiled step of the block also taken by a reference twin from the same state:
    the relative differences, one per step."""
    compiled = GraspedSystem.step
    twins: dict[int, Reference] = {}
    found: list[float] = []

    def step(
        self: GraspedSystem, state: GraspState, tau: np.ndarray, dt: float, *,
        project: bool = True, drift: bool = True,
    ) -> tuple:  # fmt: skip
        new, report = compiled(self, state, tau, dt, project=project, drift=drift)
        if id(self) not in twins:
            twins[id(self)] = Reference(self.robot, self.dough, self.grasp, self.gravity)
        ref, ref_report = compiled(twins[id(self)], state, tau, dt, project=project, drift=drift)
        found.append(_difference(new, ref))
        if drift:
            assert report.velocity_drift == pytest.approx(ref_report.velocity_drift, abs=1e-12)
        return new, report

    monkeypatch.setattr(GraspedSystem, "step", step)
    # the tracking loop's steps, not its compiled ticks (tests/toss_plan compares them with it)
    monkeypatch.setattr(TossController, "tracking_tick", lambda *_: None)
    monkeypatch.setattr(TossController, "tracking_ticks", None)
    yield found


def test_every_step_of_a_planned_toss_equals_the_reference(paired_steps: list[float]) -> None:
    cfg = PizzaConfig()
    robot = rodyman_right_arm(gravity=cfg.gravity)
    _, done = planned_toss_phase(cfg.toss_setup(), robot, make_dough(cfg.dough))
    assert done is not None and done.executed.status == "ok"
    assert len(paired_steps) > 500
    assert max(paired_steps) < REL


def test_every_step_of_an_absorb_equals_the_reference(paired_steps: list[float]) -> None:
    c = home_contact(np.array([0.0, 0.0, -0.6, 0.0, 0.0, 49.0]))
    R = c.g_so[:3, :3]
    truth = DoughState(p=c.g_so[:3, 3], v=R @ c.V_so[:3], R=R, omega=c.V_so[3:], t=0.0)
    absorb_phase(AbsorbSetup.of(c.cfg), c.robot, c.dough, c.grasp, c.q, c.qd, 0.0, truth)
    assert len(paired_steps) > 500
    assert max(paired_steps) < REL


@pytest.mark.parametrize("project", [True, False])
def test_a_stretching_dough_steps_as_the_reference(project: bool) -> None:
    """Time-varying inertia (``dI/dt`` in the dough's bias) on 200 steps, each from the
    compiled path's state; also without the projection (the integrator alone)."""
    system = make_system(variable_shape=True)
    reference = Reference(system.robot, system.dough, system.grasp, system.gravity)
    rng = np.random.default_rng(8)
    state = system.initial_state(*random_arm_state(rng, speed=2.0), t=0.01)
    worst = 0.0
    for _ in range(200):
        tau = 5.0 * rng.normal(size=7)
        new, report = system.step(state, tau, 5e-4, project=project)
        ref, ref_report = reference.step(state, tau, 5e-4, project=project)
        worst = max(worst, _difference(new, ref))
        assert report.pose_drift == pytest.approx(ref_report.pose_drift, abs=1e-12)
        state = new
    assert worst < REL_RANDOM


def _twist_matrix(xi: np.ndarray) -> np.ndarray:
    w = xi[3:]
    X = np.zeros((4, 4))
    X[:3, :3] = [[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]]
    X[:3, 3] = xi[:3]
    return X


@pytest.mark.parametrize("scale", [1e-9, 1e-3, 9e-3, 1.1e-2, 0.5, 3.0])
def test_the_kernels_se3_exponential_is_the_matrix_exponential(scale: float) -> None:
    """Both branches of ``_exp_se3`` (Taylor below |w| = 1e-2, closed form above) against
    :func:`scipy.linalg.expm` of the twist's 4 x 4 matrix, at angles around the switch.
    (Pinocchio's ``exp6`` is off by up to 2e-14 near |w| = 1e-3, so it is not the
    reference here.)"""
    rng = np.random.default_rng(10)
    for _ in range(50):
        xi = rng.normal(size=6)
        xi[3:] *= scale / np.linalg.norm(xi[3:])
        expected = scipy.linalg.expm(_twist_matrix(xi))
        np.testing.assert_allclose(_kernels._exp_se3(xi), expected, rtol=0, atol=4e-15)
