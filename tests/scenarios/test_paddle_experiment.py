"""The simulated experiment of Schill Sec. V and the drive-train inertia option."""

from __future__ import annotations

import numpy as np
import pytest

from tosscatch.errors import RedundancyError
from tosscatch.redundancy.constraints import ReflectedInertia, inverse_dynamics
from tosscatch.redundancy.resolution import RedundancyParameters, decoupled_workspace_error, resolve
from tosscatch.robots import planar_2r
from tosscatch.scenarios.paddle import PaddleConfig, make_tasks
from tosscatch.scenarios.paddle.tracking import simulate_tracking

PARAMS = RedundancyParameters(0.0471, (1.0, 0.833, 1.80))


@pytest.fixture(scope="module")
def reference():
    task = make_tasks(PaddleConfig())["b"]
    return task, resolve(
        task, "S2", PARAMS, gamma_rel=lambda t: 0.0 if t < 0.03 else 4 * 9.81 * (t - 0.03) / 0.03
    )


def _run(task, ref, **kw):
    args = {
        "kp": 12000.0,
        "kd": 100.0,
        "encoder_resolution": 1.5e-5,
        "torque_noise_std": 0.5,
        "torque_limit": 50.0,
        "substeps": 10,
        "trials": 3,
        "seed": 4,
    }
    args.update(kw)
    return simulate_tracking(task.dynamics, task.arm, ref.t, ref.q, ref.qdot, **args)


def test_seeded_and_reproducible(reference) -> None:
    task, ref = reference
    a, b = _run(task, ref), _run(task, ref)
    assert np.array_equal(a.error, b.error)
    assert not np.allclose(a.error[0], a.error[1])  # trials differ
    assert a.finite and a.worst_workspace_error < 5e-3
    clean = _run(task, ref, encoder_resolution=0.0, torque_noise_std=0.0)
    assert np.allclose(clean.error[0], clean.error[2])  # no randomness left
    assert np.all(clean.std_error < 1e-15)


def test_tracking_improves_with_gain(reference) -> None:
    task, ref = reference
    low = _run(task, ref, kp=3000.0, encoder_resolution=0.0, torque_noise_std=0.0, trials=1)
    high = _run(task, ref, encoder_resolution=0.0, torque_noise_std=0.0, trials=1)
    assert high.worst_workspace_error < low.worst_workspace_error


def test_reflected_inertia_adds_a_diagonal() -> None:
    base = planar_2r()
    dyn = ReflectedInertia(base, (0.1, 0.2))
    rng = np.random.default_rng(2)
    q, qd, qdd = rng.normal(size=(3, 10, 2))
    tau = inverse_dynamics(dyn, q, qd, qdd)
    assert np.allclose(tau, inverse_dynamics(base, q, qd, qdd) + qdd * [0.1, 0.2], atol=1e-12)
    with pytest.raises(RedundancyError):
        ReflectedInertia(base, (-1.0, 0.0))


def test_decoupled_integration_is_second_order() -> None:
    # With gamma_rel != 0 the task velocity is not linear in t, so the mean of two planner
    # samples is a second-order estimate of the half-step velocity.
    nominal = make_tasks(PaddleConfig())["b"]
    errors = []
    for div in (1, 2):
        task = type(nominal)(
            nominal.arm, nominal.dynamics, nominal.limits, nominal.path, 0.06, 1e-3 / div, 3 * 9.81
        )
        errors.append((decoupled_workspace_error(task, PARAMS), resolve(task, "S2", PARAMS)))
    (coarse, traj), (fine, _) = errors
    assert 3.0 < coarse / fine < 5.0
    assert traj.workspace_error_max < 1e-3 * coarse  # the coupled RK4 is far more accurate
