"""Phase: the simulated experiment of Schill Sec. V (Fig. 8).

The reference is the optimised solution of ``experiment.case`` with the input
``gamma_rel = 0`` before ``experiment.ramp_start`` and a linear ramp to
``experiment.ramp_end_g`` at ``t_f`` after it, sampled at the control period; it is tracked by
the PD trials of :mod:`tosscatch.scenarios.paddle.tracking`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

from tosscatch.redundancy.constraints import ArmDynamics
from tosscatch.redundancy.resolution import (
    JointTrajectory,
    PaddleTask,
    RedundancyParameters,
    decoupled_workspace_error,
    resolve,
)
from tosscatch.scenarios.paddle.config import ExperimentConfig, TaskConfig
from tosscatch.scenarios.paddle.methods import WorkspaceError
from tosscatch.scenarios.paddle.tracking import TrackingResult, simulate_tracking

__all__ = ["ExperimentResult", "run_experiment"]


@dataclass(frozen=True)
class ExperimentResult:
    """The experiment.

    Attributes:
        case: the tracked case (``"S2a"`` ... ``"S3b"``).
        reference: the joint reference at the control ticks.
        workspace_error: RK4 workspace errors of the reference [m].
        trials: the tracking trials.
    """

    case: str
    reference: JointTrajectory
    workspace_error: WorkspaceError
    trials: TrackingResult


def _ramp(t: TaskConfig, e: ExperimentConfig) -> Callable[[float], float]:
    """``gamma_rel(t)`` [m/s^2]: 0, then linear to ``ramp_end_g * g`` at ``t_f``."""
    ramp_start, ramp_len = e.ramp_start, t.t_f - e.ramp_start
    ramp_end = e.ramp_end_g * t.g

    def ramp(time: float) -> float:
        if time < ramp_start or ramp_len <= 0:
            return 0.0
        return ramp_end * (time - ramp_start) / ramp_len

    return ramp


def run_experiment(
    robot: ArmDynamics,
    tasks: Mapping[str, PaddleTask],
    params: RedundancyParameters,
    t: TaskConfig,
    e: ExperimentConfig,
) -> ExperimentResult:
    """Plan the reference of ``e.case`` with ``params`` (its optimum) and track it."""
    task = tasks[e.case[2]]
    method = e.case[:2]
    ref_task = PaddleTask(
        task.arm, robot, task.limits, task.path, t.t_f, e.control_period, _ramp(t, e)
    )
    reference = resolve(ref_task, method, params)
    error = WorkspaceError(
        reference.workspace_error_max, decoupled_workspace_error(ref_task, params, method)
    )
    trials = simulate_tracking(
        robot,
        task.arm,
        reference.t,
        reference.q,
        reference.qdot,
        kp=e.kp,
        kd=e.kd,
        encoder_resolution=e.encoder_resolution,
        torque_noise_std=e.torque_noise_std,
        torque_limit=max(abs(t.tau_limits[0]), abs(t.tau_limits[1])),
        substeps=e.substeps,
        trials=e.trials,
        seed=e.seed,
    )
    return ExperimentResult(e.case, reference, error, trials)
