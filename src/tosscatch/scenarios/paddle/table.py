"""The table ``tosscatch paddle`` prints: our numbers beside the paper's, from the typed results."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from tosscatch.scenarios.paddle.paper import PAPER
from tosscatch.scenarios.paddle.status import STUDY_CASES

if TYPE_CHECKING:
    from tosscatch.scenarios.paddle.run import PaddleRun

__all__ = ["table_lines"]

Cell = float | int | bool | str | None | Sequence[float] | np.ndarray


def _f(x: Cell, fmt: str = ".3g") -> str:
    if x is None:
        return "-"
    if isinstance(x, (list, tuple, np.ndarray)):
        return "[" + " ".join(_f(e, fmt) for e in x) + "]"
    if isinstance(x, (bool, np.bool_)):
        return "yes" if x else "no"
    if isinstance(x, (int, float, np.floating, np.integer)):
        return format(x, fmt)
    return str(x)


def _case_lines(run: PaddleRun) -> list[str]:
    lines = [
        f"{'case':<5} {'feasible':<8} {'min qdot [rad/s]':<18} {'max|tau| [N m]':<16} "
        f"{'q3 range [cm]':<16} c (W11 = 1)  |  paper c (W11 = 1)"
    ]
    for name, case in run.methods.cases.items():
        tr = case.trajectory
        q3 = [100 * x for x in tr.q3_range]
        row = (
            f"{name:<5} {_f(tr.feasible):<8} {_f(tr.min_joint_velocity):<18} "
            f"{_f(tr.max_abs_torque):<16} {_f(q3):<16}"
        )
        if case.optimisation is not None:
            pc = PAPER["c"][name]
            norm = [pc[0], 1.0, pc[2] / pc[1], pc[3] / pc[1], *pc[4:]]
            row += f" {_f(case.optimisation.c)}  |  {_f(norm)}"
        lines.append(row)
    minima = PAPER["min_joint_velocity"]
    lines.append(
        "paper: min qdot "
        + ", ".join(
            f"{case} " + " / ".join(f"{j} {v:g}" for j, v in joints.items())
            for case, joints in minima.items()
        )
        + " rad/s"
    )
    return lines


def _study_line(run: PaddleRun, case: str) -> str:
    fx = run.flexibility
    gamma = fx.studies["gamma"][case]
    fi, lim = gamma.interval, gamma.limiting
    open_ends = [
        side
        for side, b in (("lower", fi.lower), ("upper", fi.upper))
        if b is not None and b.outside is None
    ]
    ends = f" (no boundary found beyond the search grid at the {'/'.join(open_ends)} end)"
    limited = (
        f" (ends set by {'/'.join(lim.lower or ['-'])} and {'/'.join(lim.upper or ['-'])})"
        if fi.interval is not None
        else ""
    )
    paper_d = PAPER["x0_line_feasible_d"][case]
    return (
        f"{case}: gamma_rel feasible {_f(fi.interval)} g{limited}"
        f"{ends if open_ends else ''} "
        f"(paper {_f(PAPER['gamma_rel_feasible_g'][case])} g, ends set by q3 and tau1); "
        f"v0 feasible up to {_f(fx.v0_max(case))} m/s, all lower v0 "
        f"{_f(fx.v0_all_below_nominal(case))} (paper: every v0 < 4.2 m/s); "
        f"d in {_f(fx.studies['d'][case].interval.interval)} m "
        f"(paper {_f(paper_d)})"
    )


def table_lines(run: PaddleRun) -> list[str]:
    """The printed table, the status and the notes of a run."""
    lines = _case_lines(run) + [_study_line(run, case) for case in STUDY_CASES]
    ex = run.experiment
    lines.append(
        f"experiment ({ex.case}, {ex.trials.error.shape[0]} trials): worst workspace error "
        f"{1e3 * ex.trials.worst_workspace_error:.3f} mm (paper: < 2 mm)"
    )
    pl = run.planner
    lines.append(
        f"RK4 at 1 ms: planner {pl.rk4_vs_free_flight_m:.2g} m from free flight; workspace "
        f"error {ex.workspace_error.coupled_rk4_m:.2g} m coupled, "
        f"{ex.workspace_error.decoupled_rk4_m:.2g} m decoupled (paper: ~1e-6 m)"
    )
    cons = run.consistency
    lines.append(
        f"paper's c* vs its published min qdot: RMS {cons.configured.rms_error:.3f} rad/s at "
        f"heading {cons.configured.heading_deg:.1f} deg (configured), "
        f"{cons.best.rms_error:.3f} rad/s at {cons.best.heading_deg:.2f} deg (best of the scan; "
        f"paper's c*_S2a feasible there: {_f(cons.paper_c_at_best['S2a'].feasible)})"
    )
    lines.append(f"status: {run.status}")
    lines.extend(f"note: {note}" for note in run.notes)
    return lines
