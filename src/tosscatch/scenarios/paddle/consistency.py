"""Phase: which initial heading lets the paper's own ``c*`` reproduce its velocity minima.

Schill Sec. IV-B reports, for its ``c*``, the lowest joint velocities of S2a (``qdot2``), S2b
(``qdot1``, ``qdot2``) and S3b (``qdot1``). These depend on kinematics only (no masses, no
torque model) and on the task geometry. This diagnostic re-simulates the paper's ``c*`` on a
fine scan of the initial heading ``alpha0`` around ``task.heading_deg`` (``x0``, ``v0`` and
everything else fixed), and reports the heading whose minima are closest (RMS) to the
published ones, with the feasibility of every paper ``c*`` there. It changes no default: it
locates the discrepancy between Table I and the published results.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

import tosscatch.scenarios.paddle.paper as paper_numbers
from tosscatch._validate import Array
from tosscatch.redundancy.ballistic_path import BallisticPath
from tosscatch.redundancy.constraints import ArmDynamics
from tosscatch.redundancy.resolution import resolve, simulate_batch
from tosscatch.scenarios.paddle.config import PaddleConfig
from tosscatch.scenarios.paddle.tasks import make_tasks

__all__ = ["HEADING_SCAN_DEG", "ConsistencyResult", "HeadingFit", "PaperCase", "paper_consistency"]

#: Half-width and step of the heading scan [deg].
HEADING_SCAN_DEG = (8.0, 0.05)
MEANING = (
    "diagnostic only (no default changed): the paper's c* re-simulated on a scan of the "
    "initial heading alpha0; the published lowest joint velocities [rad/s] are compared with ours"
)


@dataclass(frozen=True)
class HeadingFit:
    """Our lowest joint velocities with the paper's ``c*`` at one heading.

    Attributes:
        heading_deg: initial heading ``alpha0`` [deg].
        min_joint_velocity: ``"S2b.qdot1"`` ... -> our lowest joint velocity [rad/s].
        rms_error: RMS distance to the published minima [rad/s] (inf when non-finite).
    """

    heading_deg: float
    min_joint_velocity: dict[str, float]
    rms_error: float


@dataclass(frozen=True)
class PaperCase:
    """The paper's ``c*`` of one case re-simulated at the best heading.

    Attributes:
        feasible: every constraint holds.
        violated: names of the violated constraints.
        q3_range: lowest and highest ``q3`` [m].
        min_joint_velocity: lowest ``qdot1``, ``qdot2`` [rad/s], shape (2,).
    """

    feasible: bool
    violated: tuple[str, ...]
    q3_range: tuple[float, float]
    min_joint_velocity: Array


@dataclass(frozen=True)
class ConsistencyResult:
    """The heading scan.

    Attributes:
        reported: the published lowest joint velocities [rad/s], by ``"case.qdotJ"``.
        configured: the fit at the configured heading (``task.heading_deg``).
        best: the fit at the scan's heading of least RMS error.
        paper_c_at_best: case -> the paper's ``c*`` re-simulated at ``best.heading_deg``.
        scan_deg: first and last heading of the scan and its step [deg].
    """

    reported: dict[str, float]
    configured: HeadingFit
    best: HeadingFit
    paper_c_at_best: dict[str, PaperCase]
    scan_deg: tuple[float, float, float]

    def as_dict(self) -> dict[str, Any]:
        """``summary.json["paper_consistency"]``."""

        def fit(h: HeadingFit) -> dict[str, Any]:
            return {
                "heading_deg": h.heading_deg,
                "min_joint_velocity": dict(h.min_joint_velocity),
                "rms_error": h.rms_error,
            }

        return {
            "meaning": MEANING,
            "reported_min_joint_velocity": dict(self.reported),
            "configured_heading": fit(self.configured),
            "best_heading": fit(self.best),
            "paper_c_at_best_heading": {
                case: {
                    "feasible": p.feasible,
                    "violated": list(p.violated),
                    "q3_range": list(p.q3_range),
                    "min_joint_velocity": p.min_joint_velocity,
                }
                for case, p in self.paper_c_at_best.items()
            },
            "scan_deg": list(self.scan_deg),
        }


def _headings(heading_deg: float) -> tuple[Array, float]:
    half, step = HEADING_SCAN_DEG
    lo, hi = max(heading_deg - half, -89.0), min(heading_deg + half, 89.0)
    n = round((hi - lo) / step)
    return np.union1d(np.linspace(lo, lo + n * step, n + 1), [heading_deg]), step


def _scan_minima(config: PaddleConfig, robot: ArmDynamics | None, headings: Array) -> Array:
    """Lowest joint velocities [rad/s] of the paper's ``c*``, (headings, reported minima)."""
    t = config.task
    tasks = make_tasks(config, robot)
    paths = [BallisticPath(t.x0, t.v0, math.radians(float(h)), t.g) for h in headings]
    reported = paper_numbers.reported_minima(paper_numbers.PAPER)
    B = len(headings)
    values = np.full((B, len(reported)), np.nan)
    for case in sorted({r[0] for r in reported}):
        p, method = paper_numbers.paper_params(case, paper_numbers.PAPER), case[:2]
        sim = simulate_batch(
            tasks[case[2]],
            method,
            np.full(B, p.q3_0),
            np.tile(p.weights, (B, 1)),
            np.full(B, p.k if method == "S3" else 0.0),
            paths=paths,
        )
        for j, (c, joint, _) in enumerate(reported):
            if c == case:
                values[:, j] = np.where(sim.finite, sim.qdot[:, :, joint].min(axis=1), np.nan)
    return values


def paper_consistency(config: PaddleConfig, robot: ArmDynamics | None = None) -> ConsistencyResult:
    """Scan the initial heading (see the module docstring); ``config`` is already valid."""
    t = config.task
    headings, step = _headings(t.heading_deg)
    values = _scan_minima(config, robot, headings)
    reported = paper_numbers.reported_minima(paper_numbers.PAPER)
    target = np.array([r[2] for r in reported])
    with np.errstate(invalid="ignore"):
        rms = np.sqrt(np.mean((values - target) ** 2, axis=1))
    rms = np.where(np.isfinite(rms), rms, np.inf)
    i_cfg = int(np.argmin(np.abs(headings - t.heading_deg)))
    i_best = int(np.argmin(rms))
    best_tasks = make_tasks(
        replace(config, task=replace(t, heading_deg=float(headings[i_best]))), robot
    )
    paper_c = {}
    for case in paper_numbers.PAPER["c"]:
        params = paper_numbers.paper_params(case, paper_numbers.PAPER)
        tr = resolve(best_tasks[case[2]], case[:2], params)
        paper_c[case] = PaperCase(
            tr.feasible, tuple(tr.violated), tr.q3_range, tr.min_joint_velocity
        )
    labels = [f"{c}.qdot{j + 1}" for c, j, _ in reported]

    def at(i: int) -> HeadingFit:
        return HeadingFit(
            float(headings[i]), dict(zip(labels, values[i].tolist(), strict=True)), float(rms[i])
        )

    return ConsistencyResult(
        reported=dict(zip(labels, target.tolist(), strict=True)),
        configured=at(i_cfg),
        best=at(i_best),
        paper_c_at_best=paper_c,
        scan_deg=(float(headings[0]), float(headings[-1]), step),
    )
