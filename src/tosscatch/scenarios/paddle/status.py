"""The names and statuses of the paddle scenario, in one place.

A case is a method (Schill Sec. IV-B: S1 non-redundant, S2 weighted pseudo-inverse, S3
gradient projection) and an exploitable paddle length (a: ``task.q3_max[0]``, b:
``task.q3_max[1]``). The statuses of the phases below them are those of
:mod:`tosscatch.redundancy`, re-exported here: :data:`TrajectoryStatus` (each case's
trajectory, ``cases.*.status``) and :data:`OptimiserStatus` (``cases.*.optimiser.status``).
"""

from __future__ import annotations

from typing import Final, Literal

from tosscatch.redundancy.optimisation import OptimiserStatus
from tosscatch.redundancy.resolution import TrajectoryStatus

__all__ = [
    "CASES",
    "OPTIMISED_CASES",
    "PADDLE_STATUSES",
    "STATUS_MEANING",
    "STUDIES",
    "STUDY_CASES",
    "CaseName",
    "OptimisedCase",
    "OptimiserStatus",
    "PaddleStatus",
    "StudyKind",
    "TrajectoryStatus",
    "paddle_status",
]

CaseName = Literal["S1a", "S1b", "S2a", "S2b", "S3a", "S3b"]
OptimisedCase = Literal["S2a", "S2b", "S3a", "S3b"]
#: The flexibility studies of Schill Sec. IV-C: ``gamma_rel``, initial speed, start point.
StudyKind = Literal["gamma", "v0", "d"]

CASES: Final[tuple[CaseName, ...]] = ("S1a", "S1b", "S2a", "S2b", "S3a", "S3b")
OPTIMISED_CASES: Final[tuple[OptimisedCase, ...]] = ("S2a", "S2b", "S3a", "S3b")
#: The S2 cases whose optimised solutions the flexibility studies use (Schill Sec. IV-C).
STUDY_CASES: Final[tuple[OptimisedCase, ...]] = ("S2a", "S2b")
STUDIES: Final[tuple[StudyKind, ...]] = ("gamma", "v0", "d")

#: The headline status of a run.
PaddleStatus = Literal["ok", "partial", "experiment_diverged"]
PADDLE_STATUSES: Final[tuple[PaddleStatus, ...]] = ("ok", "partial", "experiment_diverged")
STATUS_MEANING: Final[str] = (
    "ok: every optimised case is feasible; partial: some optimised case has no feasible "
    "parameters on our model (see cases.*.violated and notes)"
)


def paddle_status(all_optimised_feasible: bool, experiment_finite: bool) -> PaddleStatus:
    """``experiment_diverged`` beats ``partial`` beats ``ok``: no status hides a failed phase."""
    if not experiment_finite:
        return "experiment_diverged"
    return "ok" if all_optimised_feasible else "partial"
