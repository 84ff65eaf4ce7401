"""The one serialiser of the paddle scenario: ``summary.json``, ``trajectories.npz``, figures.

Everything here reads the typed results of :class:`~tosscatch.scenarios.paddle.PaddleRun`;
the keys of the run folder are written in this module only (the printed table and the notes
read the typed results too).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from tosscatch._validate import Array
from tosscatch.redundancy.constraints import ConstraintLimits
from tosscatch.redundancy.resolution import JointTrajectory
from tosscatch.robots import TABLE_I
from tosscatch.scenarios.paddle.methods import CaseResult
from tosscatch.scenarios.paddle.paper import PAPER
from tosscatch.scenarios.paddle.status import CASES, STATUS_MEANING, STUDY_CASES
from tosscatch.scenarios.paddle.tasks import make_tasks

if TYPE_CHECKING:
    from tosscatch.scenarios.paddle.run import PaddleRun

__all__ = ["FIGURES", "paddle_summary", "paddle_trajectories", "write_paddle_run"]

#: The figures of a run folder, relative to it (Schill Figs. 4, 5 and 8).
FIGURES = (
    "figures/fig4_methods.png",
    "figures/fig5_gamma_sweep.png",
    "figures/fig8_joint_errors.png",
)


def _trajectory_summary(traj: JointTrajectory, limits: ConstraintLimits) -> dict[str, Any]:
    return {
        "feasible": traj.feasible,
        "status": traj.status,
        "violated": list(traj.violated),
        "min_joint_velocity": traj.min_joint_velocity,
        "max_joint_velocity": traj.qdot[:, :2].max(axis=0),
        "max_abs_torque": traj.max_abs_torque,
        "q3_range": list(traj.q3_range),
        "q0": traj.q[0],
        "barrier_integral": traj.barrier_integral,
        "workspace_error_max_m": traj.workspace_error_max,
        "violations": limits.violation_report(traj.h, traj.t),
    }


def _case_summary(case: CaseResult) -> dict[str, Any]:
    entry = _trajectory_summary(case.trajectory, case.limits)
    res = case.optimisation
    if res is None or case.paper is None:
        return entry
    entry.update(
        c=res.c,
        weights_normalized=np.asarray(res.params.weights),
        k=res.params.k,
        q3_0=res.params.q3_0,
        min_margin=res.min_margin,
        optimiser={
            "status": res.status,
            "message": res.solver_message,
            "iterations": res.iterations,
            "evaluations": res.evaluations,
            "starts": res.starts,
        },
    )
    pc = np.asarray(PAPER["c"][case.name], dtype=float)
    entry["paper"] = {
        "c": pc,
        "weights_normalized": pc[1:4] / pc[1],
        "c_in_our_model": _trajectory_summary(case.paper, case.limits),
    }
    return entry


def _flexibility_summary(run: PaddleRun) -> dict[str, Any]:
    fx = run.flexibility
    studies = fx.studies
    limiting = {
        kind: {
            case: {
                "lower": None if s.limiting.lower is None else list(s.limiting.lower),
                "upper": None if s.limiting.upper is None else list(s.limiting.upper),
            }
            for case, s in by_case.items()
        }
        for kind, by_case in studies.items()
    }
    return {
        "gamma_rel_feasible_g": {c: s.interval.interval for c, s in studies["gamma"].items()},
        "gamma_rel_study": {c: s.as_dict() for c, s in studies["gamma"].items()},
        "fig5_gamma_rel_g": {
            str(k): {
                "feasible": tr.feasible,
                "violated": list(tr.violated),
                "max_abs_torque": tr.max_abs_torque,
                "q3_range": list(tr.q3_range),
            }
            for k, tr in fx.fig5.items()
        },
        "v0_feasible_max": {c: fx.v0_max(c) for c in STUDY_CASES},
        "v0_all_below_nominal_feasible": {c: fx.v0_all_below_nominal(c) for c in STUDY_CASES},
        "v0_study": {c: s.as_dict() for c, s in studies["v0"].items()},
        "x0_line_feasible_d": {c: s.interval.interval for c, s in studies["d"].items()},
        "x0_line_study": {c: s.as_dict() for c, s in studies["d"].items()},
        "study_limiting_constraints": limiting,
    }


def _experiment_summary(run: PaddleRun) -> dict[str, Any]:
    ex = run.experiment.trials
    ref = run.experiment.reference
    return {
        "case": run.experiment.case,
        "trials": int(ex.error.shape[0]),
        "seed": ex.seed,
        "finite": ex.finite,
        "worst_workspace_error_m": ex.worst_workspace_error,
        "max_abs_mean_joint_error_rad": np.max(np.abs(ex.mean_error), axis=0),
        "max_two_sigma_rad": np.max(2 * ex.std_error, axis=0),
        "reference_feasible": ref.feasible,
        "reference_violated": list(ref.violated),
    }


def _planner_summary(run: PaddleRun) -> dict[str, float]:
    p = run.planner
    out = {
        "rk4_vs_free_flight_m": p.rk4_vs_free_flight_m,
        "rk4_vs_fine_rk4_m": p.rk4_vs_fine_rk4_m,
        "path_height_error_m": p.path_height_error_m,
    }
    errors = {**run.methods.workspace_errors, "experiment": run.experiment.workspace_error}
    for name, e in errors.items():
        out[f"{name}_coupled_rk4_workspace_error_m"] = e.coupled_rk4_m
        out[f"{name}_decoupled_rk4_workspace_error_m"] = e.decoupled_rk4_m
    return out


def paddle_summary(run: PaddleRun) -> dict[str, Any]:
    """``summary.json`` of a run (numpy values included; ``write_run`` converts them)."""
    return {
        "status": run.status,
        "status_meaning": STATUS_MEANING,
        "cases": {name: _case_summary(run.methods.cases[name]) for name in CASES},
        **_flexibility_summary(run),
        "paper_consistency": run.consistency.as_dict(),
        "experiment": _experiment_summary(run),
        "planner": _planner_summary(run),
        "paper": PAPER,
        "notes": run.notes,
        "parameters": run.config.as_dict(),
        "robot": dict(TABLE_I),
        "figures": list(FIGURES),
    }


def _world(p: Array) -> Array:
    """Paper plane ``(x1, x2)`` -> world ``(x, 0, z)``, shape (..., 3)."""
    p = np.asarray(p, dtype=float)
    return np.stack([p[..., 0], np.zeros(p.shape[:-1]), p[..., 1]], axis=-1)


def _figure_series(run: PaddleRun) -> dict[str, Array]:
    """The series of Schill Figs. 4, 5 and 8 (``fig4_*``, ``fig5_*``, ``fig8_*``)."""
    ex = run.experiment.trials
    fig5 = run.flexibility.fig5
    cases = run.methods.cases
    out: dict[str, Array] = {
        "fig4_t": cases["S1a"].trajectory.t,
        "fig5_gamma_g": np.array(sorted(fig5)),
        "fig5_t": fig5[min(fig5)].t,
        "fig5_q3": np.array([fig5[k].q[:, 2] for k in sorted(fig5)]),
        "fig5_tau1": np.array([fig5[k].tau[:, 0] for k in sorted(fig5)]),
        "fig8_t": ex.t,
        "fig8_error": ex.error,
        "fig8_mean": ex.mean_error,
        "fig8_std": ex.std_error,
        "fig8_workspace_error": ex.workspace_error,
    }
    for case in CASES:
        tr = cases[case].trajectory
        out[f"fig4_{case}_q"] = tr.q
        out[f"fig4_{case}_qdot"] = tr.qdot[:, :2]
        out[f"fig4_{case}_tau"] = tr.tau
    return out


def paddle_trajectories(run: PaddleRun) -> dict[str, Array]:
    """``trajectories.npz`` content: the animation contract plus the figure data.

    The animated motion is the first experiment trial (actual actuated joints, planned
    ``q3``) with the part in free flight; ``case`` names the tracked case.
    """
    cfg = run.config
    ex = run.experiment.trials
    ref = run.experiment.reference
    task = make_tasks(cfg)[run.experiment.case[2]]
    arm, q3_max, path = task.arm, task.q3_max, task.path
    q = np.concatenate([ex.q[0], ref.q[:, 2:3]], axis=-1)
    pts = arm.points(q, q3_max)  # base, elbow, paddle base, paddle end, contact
    x1 = np.linspace(path.x0[0] - 0.15, float(ref.x_planned[-1, 0]) + 0.1, 200)
    return {
        "t": ex.t,
        "arm_points_world": _world(pts[:, :3]),
        "paddle_segment_world": _world(pts[:, 2:4]),
        "ball_world": _world(path.part_position(ex.t)),
        "ballistic_path_world": _world(np.stack([x1, path.height_at(x1)], axis=-1)),
        "ee_world": _world(pts[:, 4]),
        "ee_planned_world": _world(ref.x_planned),
        "q_reference": ref.q,
        "gamma_rel_reference": ref.gamma_rel,
        "limits_qdot": np.array(cfg.task.qdot_limits),
        "limits_tau": np.array(cfg.task.tau_limits),
        "q3_max_cases": np.array(cfg.task.q3_max),
        "case": np.array(run.experiment.case),
        **_figure_series(run),
    }


def write_paddle_run(run: PaddleRun, folder: str | Path, *, animation: bool = True) -> Path:
    """Write the run folder of ``run`` atomically and return its path."""
    from tosscatch.io.run_folder import write_run

    trajectories = paddle_trajectories(run)

    def figures(fig_dir: Path) -> None:
        from tosscatch.viz.paddle_figures import write_paddle_figures

        write_paddle_figures(fig_dir, trajectories)

    return write_run(
        folder,
        scenario="paddle",
        summary=paddle_summary(run),
        trajectories=trajectories,
        figures=figures,
        animation=animation,
    )
