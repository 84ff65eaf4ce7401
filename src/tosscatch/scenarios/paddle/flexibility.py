"""Phase: the flexibility studies of Schill Sec. IV-C with the optimised S2 solutions.

The ``gamma_rel`` sweep of Schill Fig. 5 (S2a), and for S2a and S2b the feasible intervals of
``gamma_rel`` [g], of the initial speed ``v0`` [m/s] and of ``d``, the start point on the line
``x2 = x2*(0) + (d - x1*(0))`` [m] (Schill Fig. 3), with the constraints that end each one.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from tosscatch._validate import Array
from tosscatch.redundancy.ballistic_path import BallisticPath
from tosscatch.redundancy.flexibility import Boundary, FeasibleInterval, feasible_interval
from tosscatch.redundancy.resolution import (
    BatchSimulation,
    JointTrajectory,
    PaddleTask,
    RedundancyParameters,
    resolve,
    simulate_batch,
)
from tosscatch.scenarios.paddle.config import FlexibilityConfig, TaskConfig
from tosscatch.scenarios.paddle.status import STUDIES, STUDY_CASES, StudyKind

__all__ = ["FlexibilityResult", "Limiting", "StudyResult", "study_flexibility", "sweep_fig5"]


@dataclass(frozen=True)
class Limiting:
    """The constraints violated just beyond each end of a feasible interval.

    Schill Sec. IV-C names them (``gamma_rel``: ``T1 bar`` above, ``Q3 bar`` below).
    ``None``: that end has no infeasible point inside the search grid.
    """

    lower: tuple[str, ...] | None
    upper: tuple[str, ...] | None


@dataclass(frozen=True)
class StudyResult:
    """One study of one case: its feasible interval and what limits it."""

    interval: FeasibleInterval
    limiting: Limiting

    def as_dict(self) -> dict[str, Any]:
        """``summary.json``'s ``*_study`` entry of this case."""
        fi = self.interval

        def b(x: Boundary | None) -> dict[str, Any] | None:
            if x is None:
                return None
            return {"inside": x.inside, "outside": x.outside, "steps": x.iterations}

        return {
            "interval": None if fi.interval is None else list(fi.interval),
            "contains_nominal": fi.contains_nominal,
            "lower_bracket": b(fi.lower),
            "upper_bracket": b(fi.upper),
            "grid": fi.grid,
            "grid_feasible": fi.grid_feasible,
        }


@dataclass(frozen=True)
class FlexibilityResult:
    """The sweeps.

    Attributes:
        fig5: ``gamma_rel`` [g] -> S2a trajectory with that constant input (Schill Fig. 5).
        studies: ``"gamma"``, ``"v0"``, ``"d"`` -> ``"S2a"``, ``"S2b"`` -> its result.
        nominal_v0: the configured initial speed [m/s].
    """

    fig5: dict[float, JointTrajectory]
    studies: dict[StudyKind, dict[str, StudyResult]]
    nominal_v0: float

    def v0_max(self, case: str) -> float | None:
        """Largest feasible initial speed [m/s] of the interval around the nominal one."""
        fi = self.studies["v0"][case].interval
        return fi.upper.inside if fi.upper is not None and fi.contains_nominal else None

    def v0_all_below_nominal(self, case: str) -> bool:
        """Every grid speed up to the nominal one is feasible."""
        fi = self.studies["v0"][case].interval
        return bool(np.all(fi.grid_feasible[fi.grid <= self.nominal_v0]))


def _grid(search: tuple[float, float, float]) -> Array:
    lo, hi, step = search
    n = round((hi - lo) / step)
    return np.linspace(lo, lo + n * step, n + 1)


def _study_sim(
    task: PaddleTask, case: str, params: RedundancyParameters, kind: StudyKind, g: float
) -> Callable[[Array], BatchSimulation]:
    """Batch simulation of one study at the given values (``gamma`` in g, ``v0``, ``d``)."""
    method = case[:2]
    t0 = task.path

    def fn(values: Array) -> BatchSimulation:
        values = np.atleast_1d(values)
        B = len(values)
        paths = None
        gammas = None
        if kind == "gamma":
            gammas = [float(x) * g for x in values]
        elif kind == "v0":
            paths = [BallisticPath(t0.x0, float(x), t0.heading, t0.g) for x in values]
        else:  # d: x0 on the line x2 = x2*(0) + (d - x1*(0))
            paths = [
                BallisticPath((float(d), t0.x0[1] + float(d) - t0.x0[0]), t0.v0, t0.heading, t0.g)
                for d in values
            ]
        return simulate_batch(
            task,
            method,
            np.full(B, params.q3_0),
            np.tile(params.weights, (B, 1)),
            np.full(B, params.k if method == "S3" else 0.0),
            paths=paths,
            gammas=gammas,
        )

    return fn


def _one_study(
    task: PaddleTask,
    case: str,
    params: RedundancyParameters,
    kind: StudyKind,
    t: TaskConfig,
    f: FlexibilityConfig,
) -> StudyResult:
    sim_fn = _study_sim(task, case, params, kind, t.g)
    search, nominal, tol = {
        "gamma": (f.gamma_search_g, 0.0, f.gamma_tol_g),
        "v0": (f.v0_search, t.v0, f.v0_tol),
        "d": (f.d_search, t.x0[0], f.d_tol),
    }[kind]
    fi = feasible_interval(
        lambda values: sim_fn(values).feasible(task.limits), _grid(search), nominal, tol
    )
    ends: dict[str, tuple[str, ...] | None] = {"lower": None, "upper": None}
    for side, b in (("lower", fi.lower), ("upper", fi.upper)):
        if b is not None and b.outside is not None:
            ends[side] = tuple(sim_fn(np.array([b.outside])).violated(task.limits)[0])
    return StudyResult(fi, Limiting(ends["lower"], ends["upper"]))


def sweep_fig5(
    task_a: PaddleTask, params_s2a: RedundancyParameters, t: TaskConfig, f: FlexibilityConfig
) -> dict[float, JointTrajectory]:
    """S2a with each constant ``gamma_rel`` of ``flexibility.fig5_gamma_g`` (Schill Fig. 5)."""
    return {
        float(gg): resolve(task_a, "S2", params_s2a, gamma_rel=float(gg) * t.g)
        for gg in f.fig5_gamma_g
    }


def study_flexibility(
    tasks: Mapping[str, PaddleTask],
    params: Mapping[str, RedundancyParameters],
    t: TaskConfig,
    f: FlexibilityConfig,
    on_case: Callable[[str], None] | None = None,
) -> FlexibilityResult:
    """Fig. 5 and the three studies of both S2 cases (``params``: the optimised S2 ones)."""
    fig5 = sweep_fig5(tasks["a"], params["S2a"], t, f)
    studies: dict[StudyKind, dict[str, StudyResult]] = {kind: {} for kind in STUDIES}
    for case in STUDY_CASES:
        if on_case is not None:
            on_case(case)
        for kind in STUDIES:
            studies[kind][case] = _one_study(tasks[case[2]], case, params[case], kind, t, f)
    return FlexibilityResult(fig5, studies, t.v0)
