"""The paddle scenario: Schill and Buss, Secs. IV-V, end to end.

:func:`run_paddle` runs the phases of the study, each a function from the validated
:class:`PaddleConfig` and the earlier results to a frozen result:

1. planner accuracy (:mod:`.methods`): the RK4 task planner against the free flight;
2. methods (:mod:`.methods`): S1a/S1b (non-redundant inverse kinematics), S2a/S2b (weighted
   pseudo-inverse) and S3a/S3b (gradient projection) with the ``c*`` optimised by Schill
   eq. (10), for the exploitable paddle lengths 1.5 cm (a) and 5.0 cm (b), and the paper's
   own ``c*`` re-simulated on our model (Schill Fig. 4);
3. flexibility (:mod:`.flexibility`): the ``gamma_rel`` sweep of Schill Fig. 5 and the
   feasible intervals of ``gamma_rel``, ``v0`` and the start point (Sec. IV-C);
4. consistency (:mod:`.consistency`): which initial heading the paper's own ``c*`` and its
   published velocity minima fit;
5. experiment (:mod:`.experiment`, :mod:`.tracking`): the simulated tracking experiment of
   Schill Sec. V (Fig. 8).

:class:`PaddleRun` holds the results; :mod:`.serialise` writes the run folder from them,
:mod:`.table` the printed table, and :mod:`.comparison` the notes, each sentence computed
from the run. Statuses and case names are in :mod:`.status`, the published numbers in
:mod:`.paper`. The robot is ``tosscatch.robots.planar_2r()`` (Schill Table I).
"""

from tosscatch.scenarios.paddle.config import (
    ExperimentConfig,
    FlexibilityConfig,
    OptimisationConfig,
    PaddleConfig,
    TaskConfig,
    check_config,
    fast_config,
)
from tosscatch.scenarios.paddle.consistency import ConsistencyResult, paper_consistency
from tosscatch.scenarios.paddle.experiment import ExperimentResult
from tosscatch.scenarios.paddle.flexibility import FlexibilityResult
from tosscatch.scenarios.paddle.methods import CaseResult, MethodsResult, PlannerAccuracy
from tosscatch.scenarios.paddle.paper import PAPER
from tosscatch.scenarios.paddle.run import PaddleRun, run_paddle
from tosscatch.scenarios.paddle.serialise import (
    paddle_summary,
    paddle_trajectories,
    write_paddle_run,
)
from tosscatch.scenarios.paddle.status import CASES, PaddleStatus
from tosscatch.scenarios.paddle.tasks import make_dynamics, make_tasks

__all__ = [
    "CASES",
    "PAPER",
    "CaseResult",
    "ConsistencyResult",
    "ExperimentConfig",
    "ExperimentResult",
    "FlexibilityConfig",
    "FlexibilityResult",
    "MethodsResult",
    "OptimisationConfig",
    "PaddleConfig",
    "PaddleRun",
    "PaddleStatus",
    "PlannerAccuracy",
    "TaskConfig",
    "check_config",
    "fast_config",
    "make_dynamics",
    "make_tasks",
    "paddle_summary",
    "paddle_trajectories",
    "paper_consistency",
    "run_paddle",
    "write_paddle_run",
]
