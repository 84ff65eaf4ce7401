"""The numbers Schill and Buss publish (Secs. IV-B, IV-C, V), which the run is compared with."""

from __future__ import annotations

from typing import TypedDict

from tosscatch.redundancy.resolution import RedundancyParameters

__all__ = ["PAPER", "PaperNumbers", "paper_params", "reported_minima"]


class PaperNumbers(TypedDict):
    """The published values, as written into ``summary.json`` under ``"paper"``.

    Keys: ``c`` (the optimised ``c*`` of Schill eq. (10) per case: ``[q3(0) [m], W11, W22,
    W33]`` and, for S3, ``k``), ``min_joint_velocity`` (lowest joint velocities [rad/s]),
    ``gamma_rel_feasible_g`` (feasible ``gamma_rel`` interval [g]), ``v0_feasible``,
    ``x0_line_feasible_d`` (feasible ``d`` [m]), ``experiment_worst_workspace_error_m`` and
    ``planner_workspace_error_m`` [m].
    """

    c: dict[str, list[float]]
    min_joint_velocity: dict[str, dict[str, float]]
    gamma_rel_feasible_g: dict[str, list[float]]
    v0_feasible: str
    x0_line_feasible_d: dict[str, str | list[float]]
    experiment_worst_workspace_error_m: float
    planner_workspace_error_m: float


#: Numbers reported by Schill and Buss (Secs. IV-B, IV-C, V), for the comparison.
PAPER: PaperNumbers = {
    "c": {
        "S2a": [0.015, 31.0, 21.6, 177.7],
        "S2b": [0.041, 81.2, 65.7, 163.5],
        "S3a": [0.015, 31.0, 21.6, 177.7, 0.0],
        "S3b": [0.041, 93.0, 73.9, 160.4, 0.085],
    },
    "min_joint_velocity": {
        "S2a": {"qdot2": -5.67},
        "S2b": {"qdot1": -5.26, "qdot2": -5.14},
        "S3b": {"qdot1": -5.22},
    },
    "gamma_rel_feasible_g": {"S2a": [-0.1, 4.9], "S2b": [-1.1, 5.0]},
    "v0_feasible": "every v0 < 4.2 m/s feasible",
    "x0_line_feasible_d": {"S2a": "much smaller than 1 cm", "S2b": [0.12, 0.21]},
    "experiment_worst_workspace_error_m": 2e-3,
    "planner_workspace_error_m": 1e-6,
}


def paper_params(case: str, paper: PaperNumbers | None = None) -> RedundancyParameters:
    """The paper's ``c*`` of ``case`` as redundancy parameters (``k = 0`` for S2)."""
    c = (PAPER if paper is None else paper)["c"][case]
    return RedundancyParameters(c[0], (c[1], c[2], c[3]), c[4] if len(c) > 4 else 0.0)


def reported_minima(paper: PaperNumbers | None = None) -> list[tuple[str, int, float]]:
    """``(case, joint index, value [rad/s])`` of the lowest joint velocities the paper reports."""
    numbers = PAPER if paper is None else paper
    return [
        (case, int(name[-1]) - 1, float(value))
        for case, joints in numbers["min_joint_velocity"].items()
        for name, value in joints.items()
    ]
