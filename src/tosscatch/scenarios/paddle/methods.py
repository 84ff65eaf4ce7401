"""Phase: the joint trajectories of S1, S2 and S3 (Schill Sec. IV-B, Fig. 4).

S1a/S1b are the non-redundant inverse kinematics; S2a/S2b (weighted pseudo-inverse) and
S3a/S3b (gradient projection) use the ``c*`` optimised by Schill eq. (10). The paper's own
``c*`` is re-simulated on our model beside them, and the accuracy of the RK4 task planner is
measured (Schill Sec. IV-C: about 1e-6 m with RK4 at 1 ms).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from tosscatch.redundancy.ballistic_path import plan_ballistic_path
from tosscatch.redundancy.constraints import ConstraintLimits
from tosscatch.redundancy.optimisation import OptimisationResult, optimise_redundancy
from tosscatch.redundancy.resolution import (
    JointTrajectory,
    PaddleTask,
    decoupled_workspace_error,
    resolve,
)
from tosscatch.scenarios.paddle.config import OptimisationConfig
from tosscatch.scenarios.paddle.paper import paper_params
from tosscatch.scenarios.paddle.status import OPTIMISED_CASES, STUDY_CASES, CaseName

__all__ = [
    "CaseResult",
    "MethodsResult",
    "PlannerAccuracy",
    "WorkspaceError",
    "planner_accuracy",
    "resolve_methods",
]


@dataclass(frozen=True)
class PlannerAccuracy:
    """The RK4 task planner on the nominal path with ``gamma_rel = 0``.

    Attributes:
        rk4_vs_free_flight_m: largest distance to the part's free flight [m].
        rk4_vs_fine_rk4_m: largest distance to the planner at ``dt / 64`` [m].
        path_height_error_m: largest distance of the planned points from the path [m].
    """

    rk4_vs_free_flight_m: float
    rk4_vs_fine_rk4_m: float
    path_height_error_m: float


@dataclass(frozen=True)
class WorkspaceError:
    """Workspace error of a fixed-step RK4 resolution [m] (Schill Sec. IV-C).

    Attributes:
        coupled_rk4_m: planner and joints integrated as one ODE.
        decoupled_rk4_m: as two loops (half-step task velocity from two planner samples).
    """

    coupled_rk4_m: float
    decoupled_rk4_m: float


@dataclass(frozen=True)
class CaseResult:
    """One case: its trajectory, its limits and, for S2/S3, the optimisation and the paper's c*.

    Attributes:
        name: ``"S1a"`` ... ``"S3b"``.
        trajectory: the resolved trajectory (the optimised one for S2/S3).
        limits: the constraint limits of its paddle length.
        optimisation: Schill eq. (10) result (None for S1).
        paper: the paper's ``c*`` re-simulated on our model (None for S1).
    """

    name: CaseName
    trajectory: JointTrajectory
    limits: ConstraintLimits
    optimisation: OptimisationResult | None = None
    paper: JointTrajectory | None = None

    @property
    def feasible(self) -> bool:
        """Every constraint holds at every sample."""
        return self.trajectory.feasible

    @property
    def violations(self) -> dict[str, dict[str, float | str]]:
        """Each violated constraint: worst value, limit, excess and when."""
        tr = self.trajectory
        return self.limits.violation_report(tr.h, tr.t)

    @property
    def paper_violations(self) -> dict[str, dict[str, float | str]] | None:
        """The same for the paper's ``c*`` on our model (None for S1)."""
        if self.paper is None:
            return None
        return self.limits.violation_report(self.paper.h, self.paper.t)


@dataclass(frozen=True)
class MethodsResult:
    """Every case, with the S2 workspace errors.

    Attributes:
        cases: ``"S1a"`` ... ``"S3b"`` -> its result, in :data:`CASES` order.
        workspace_errors: ``"S2a"``, ``"S2b"`` -> the RK4 workspace errors of the optimum.
    """

    cases: dict[str, CaseResult]
    workspace_errors: dict[str, WorkspaceError]


def planner_accuracy(task: PaddleTask) -> PlannerAccuracy:
    """Compare the planner with the free flight and with itself at ``dt / 64``."""
    path = task.path
    plan = plan_ballistic_path(path, task.t_f, task.dt, 0.0)
    fine = plan_ballistic_path(path, task.t_f, task.dt / 64, 0.0)
    return PlannerAccuracy(
        rk4_vs_free_flight_m=float(
            np.max(np.linalg.norm(plan.x - path.part_position(plan.t), axis=-1))
        ),
        rk4_vs_fine_rk4_m=float(np.max(np.linalg.norm(plan.x - fine.x[::64], axis=-1))),
        path_height_error_m=plan.path_error_max,
    )


def resolve_methods(
    tasks: Mapping[str, PaddleTask],
    settings: OptimisationConfig,
    on_case: Callable[[str], None] | None = None,
) -> MethodsResult:
    """S1 for both paddle lengths, then the optimised S2/S3 cases and the paper's c*.

    ``on_case(name)`` is called before each optimisation (progress reports).
    """
    cases: dict[str, CaseResult] = {}
    for label in "ab":
        name: CaseName = "S1a" if label == "a" else "S1b"
        cases[name] = CaseResult(name, resolve(tasks[label], "S1"), tasks[label].limits)
    for case in OPTIMISED_CASES:
        if on_case is not None:
            on_case(case)
        task = tasks[case[2]]
        res = optimise_redundancy(
            task,
            case[:2],
            starts=settings.starts,
            max_iter=settings.max_iter,
            tol=settings.tol,
            barrier_margin=settings.barrier_margin,
        )
        paper = resolve(task, case[:2], paper_params(case))
        cases[case] = CaseResult(case, res.trajectory, task.limits, res, paper)
    errors: dict[str, WorkspaceError] = {}
    for case in STUDY_CASES:
        opt = cases[case].optimisation
        assert opt is not None  # S2 cases are optimised above
        errors[case] = WorkspaceError(
            cases[case].trajectory.workspace_error_max,
            decoupled_workspace_error(tasks[case[2]], opt.params),
        )
    return MethodsResult(cases, errors)
