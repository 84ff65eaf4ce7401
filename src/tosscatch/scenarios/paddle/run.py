"""The paddle pipeline: planner accuracy -> methods -> flexibility -> consistency -> experiment.

Each phase is a function of the validated configuration and the results before it, returning
a frozen result (see ``docs/architecture.md``); :class:`PaddleRun` holds them all, and
:mod:`tosscatch.scenarios.paddle.serialise` writes the run folder from it.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from tosscatch.redundancy.resolution import RedundancyParameters
from tosscatch.scenarios.paddle.config import PaddleConfig, check_config
from tosscatch.scenarios.paddle.consistency import ConsistencyResult, paper_consistency
from tosscatch.scenarios.paddle.experiment import ExperimentResult, run_experiment
from tosscatch.scenarios.paddle.flexibility import FlexibilityResult, study_flexibility
from tosscatch.scenarios.paddle.methods import (
    MethodsResult,
    PlannerAccuracy,
    planner_accuracy,
    resolve_methods,
)
from tosscatch.scenarios.paddle.status import (
    OPTIMISED_CASES,
    STUDY_CASES,
    PaddleStatus,
    paddle_status,
)
from tosscatch.scenarios.paddle.tasks import make_dynamics, make_tasks

__all__ = ["PaddleRun", "ProgressFn", "run_paddle"]

log = logging.getLogger(__name__)

#: ``progress(fraction in [0, 1], note)``.
ProgressFn = Callable[[float, str], None]


@dataclass(frozen=True)
class PaddleRun:
    """Everything :func:`run_paddle` computed, one result per phase.

    Attributes:
        config: the validated parameters.
        planner: accuracy of the RK4 task planner.
        methods: S1, S2, S3 for both paddle lengths, with the paper's ``c*`` on our model.
        flexibility: Fig. 5 and the feasible intervals of Schill Sec. IV-C.
        consistency: the heading scan of :func:`paper_consistency`.
        experiment: the simulated experiment of Schill Sec. V.
    """

    config: PaddleConfig
    planner: PlannerAccuracy
    methods: MethodsResult
    flexibility: FlexibilityResult
    consistency: ConsistencyResult
    experiment: ExperimentResult

    @property
    def status(self) -> PaddleStatus:
        """``experiment_diverged``, else ``partial`` when an optimised case is infeasible."""
        feasible = all(self.methods.cases[c].feasible for c in OPTIMISED_CASES)
        return paddle_status(feasible, self.experiment.trials.finite)

    @property
    def ok(self) -> bool:
        """The run completed without a failed phase (``ok`` or ``partial``)."""
        return self.status != "experiment_diverged"

    @property
    def notes(self) -> list[str]:
        """The comparison with the paper, every sentence computed from this run."""
        from tosscatch.scenarios.paddle.comparison import comparison_facts, paddle_notes

        return paddle_notes(comparison_facts(self))

    def write(self, folder: str | Path, *, animation: bool = True) -> Path:
        """Write the run folder (``summary.json``, ``trajectories.npz``, figures, animation)."""
        from tosscatch.scenarios.paddle.serialise import write_paddle_run

        return write_paddle_run(self, folder, animation=animation)


def run_paddle(config: PaddleConfig | None = None, progress: ProgressFn | None = None) -> PaddleRun:
    """Run every phase of the paddle scenario (Schill and Buss, Secs. IV-V).

    Args:
        config: the parameters; default :class:`PaddleConfig()` (Schill Table I).
        progress: optional callback ``(fraction in [0, 1], note)``.

    Raises:
        ConfigError: ``config`` is not a :class:`PaddleConfig` or is invalid (before any work).
    """
    config = check_config(PaddleConfig() if config is None else config)

    def report(frac: float, note: str) -> None:
        log.info("%3.0f %% %s", 100 * frac, note)
        if progress is not None:
            progress(frac, note)

    robot = make_dynamics(config)
    tasks = make_tasks(config, robot)
    planner = planner_accuracy(tasks["a"])
    report(0.02, "S1")
    order: dict[str, int] = {case: i for i, case in enumerate(OPTIMISED_CASES)}
    methods = resolve_methods(
        tasks,
        config.optimisation,
        lambda case: report(0.05 + 0.1 * order[case], f"optimising {case}"),
    )
    optimum: dict[str, RedundancyParameters] = {
        case: _optimum(methods, case) for case in OPTIMISED_CASES
    }
    report(0.5, "gamma_rel sweep (Fig. 5)")
    flexibility = study_flexibility(
        tasks,
        {case: optimum[case] for case in STUDY_CASES},
        config.task,
        config.flexibility,
        lambda case: report(0.55 + 0.1 * order[case], f"flexibility {case}"),
    )
    report(0.75, "consistency check (heading scan)")
    consistency = paper_consistency(config, robot)
    report(0.8, "experiment")
    e = config.experiment
    experiment = run_experiment(robot, tasks, optimum[e.case], config.task, e)
    report(1.0, "done")
    return PaddleRun(config, planner, methods, flexibility, consistency, experiment)


def _optimum(methods: MethodsResult, case: str) -> RedundancyParameters:
    opt = methods.cases[case].optimisation
    assert opt is not None  # every S2/S3 case is optimised
    return opt.params
