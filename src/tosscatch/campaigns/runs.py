"""One campaign run on a worker: a task in, a table row out, never an exception.

:func:`execute` is the function the engine sends to the Dask workers. It builds the run's
configuration from its task, runs the scenario and returns the row: the task's index, seed
and sampled values, the run's ``status`` and ``message``, the metrics of :data:`METRICS`
and the timing columns :data:`TIMING_COLUMNS`. A run that raises is a row with status
``"error"`` and the exception's type and message: the campaign records it and goes on.
"""

from __future__ import annotations

import logging
import math
import os
import socket
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from tosscatch.campaigns.spec import RunTask, scenario_config

if TYPE_CHECKING:
    from tosscatch.scenarios.pizza.catch import CatchResult
    from tosscatch.scenarios.pizza.result import PizzaResult

logger = logging.getLogger(__name__)

__all__ = [
    "METRICS",
    "SCHEMA_VERSION",
    "SUCCESS_STATUS",
    "TIMING_COLUMNS",
    "Runner",
    "error_row",
    "execute",
    "pizza_metrics",
    "warm_up",
]

#: The status of a successful pizza run: the headline, ``"caught"`` only when every phase
#: stayed within its model (:mod:`tosscatch.scenarios.pizza.statuses`); a run whose toss
#: needs more friction than the fingers have is a failure even when the dough is caught
#: (its ``catch_status`` column says so).
SUCCESS_STATUS = "caught"

#: The status of a run that raised or whose worker died ``retries + 1`` times.
ERROR_STATUS = "error"

#: Version of the table's columns (:func:`~tosscatch.campaigns.store.row_schema`), written
#: into every Parquet file's metadata: raised whenever a column is added, removed, renamed
#: or retyped, so that ``--resume`` refuses a table written with other columns instead of
#: mixing them. 1: the columns before the catch's outcome (no version recorded); 2: the
#: outcome, the absorb and the impact columns, ``min_clearance_m`` renamed
#: ``min_clearance_before_contact_m``; 3: the estimate at contact's, the start window's and
#: the first touch's columns.
SCHEMA_VERSION = 3

#: Metrics of a pizza row: column name -> (type, where it comes from, unit/meaning). A value
#: the run does not have (no catch phase, no absorb in ``stop`` mode, a non-finite number)
#: is a null.
METRICS: dict[str, tuple[str, str]] = {
    "outcome": (
        "str",
        "catch.outcome: whether the catch holds the dough (caught | missed | collided | "
        "limits_exceeded | impact_unresolved | not_held, or the flight's failure)",
    ),
    "toss_status": ("str", "toss.status"),
    "catch_status": ("str", "catch.status: the geometric catch at t_f (caught | missed)"),
    "friction_ok": ("bool", "toss.friction_ok"),
    "mu_required": ("float", "toss.mu_required: the least mu of any finger forces [-]"),
    "mu_lower_bound": ("float", "toss.friction_mu_lower_bound: a controller-free bound [-]"),
    "toss_velocity_usage": ("float", "toss.limit_usage.peak.velocity: |qdot| / limit [-]"),
    "toss_torque_usage": ("float", "toss.limit_usage.peak.torque: |tau| / limit [-]"),
    "release_time": ("float", "toss.release_time [s from the toss start]"),
    "peak_joint_torque_toss": ("float", "toss.peak_joint_torque [N m]"),
    "t_f": ("float", "catch.t_f [s from the toss start]"),
    "flight_time": ("float", "catch.flight_time [s]"),
    "position_error_m": ("float", "catch.position_error_m: tool to the catch point at t_f [m]"),
    "z_axis_angle_deg": ("float", "catch.z_axis_angle_deg: tool z to dough normal at t_f [deg]"),
    "torque_norm_max": ("float", "catch.torque_norm_max [N m]"),
    "catch_velocity_usage": ("float", "catch.limit_usage.peak.velocity: |qdot| / limit [-]"),
    "catch_position_usage": ("float", "catch.limit_usage.peak.position [-]"),
    "min_clearance_before_contact_m": (
        "float",
        "catch.min_clearance_before_contact: the hand below the true dough after the "
        "release, until the contact window before t_f [m]",
    ),
    "min_clearance_in_start_window_m": (
        "float",
        "catch.hand_clearance.min_clearance_in_start_window_m: the hand below the true dough "
        "within the separation brake, where it must only stay out of it (< 0: inside) [m]",
    ),
    "first_touch_before_t_f_s": (
        "float",
        "catch.first_touch.before_t_f: > 0 when the hand touched the dough before it was "
        "matched [s]",
    ),
    "first_touch_slip_m_s": (
        "float",
        "catch.first_touch.slip_speed: the touching point's slip against the dough [m/s]",
    ),
    "impact_relative_velocity_m_s": (
        "float",
        "catch.impact.relative_velocity: the dough's centre against the hand at t_f [m/s]",
    ),
    "impact_relative_normal_velocity_m_s": (
        "float",
        "catch.impact.relative_normal_velocity: along the dough's normal, < 0 closing [m/s]",
    ),
    "impact_relative_spin_rad_s": (
        "float",
        "catch.impact.relative_spin: the dough's spin about its normal minus the hand's [rad/s]",
    ),
    "impact_energy_j": ("float", "catch.impact.energy: relative kinetic energy at t_f [J]"),
    "estimate_lateral_error_m": (
        "float",
        "catch.estimate_at_contact.lateral_error_m: the last plan's predicted centre beside "
        "the true one, in the dough's plane [m]",
    ),
    "estimate_spin_slip_m_s": (
        "float",
        "catch.estimate_at_contact.spin_slip_m_s: the dough's spin times that offset, the "
        "sensing's share of the relative velocity [m/s]",
    ),
    "absorb_status": ("str", "catch.absorb.status (at_rest | slip | ...; null: no absorb)"),
    "absorb_mu_required": (
        "float",
        "catch.absorb.mu_required: the least mu of the absorb's executed wrenches [-]",
    ),
    "tool_speed_at_t_f": ("float", "catch.tool_speed_at_t_f [m/s, rad/s]"),
    "revolutions": ("float", "catch.revolutions"),
    "plans": ("int", "catch.plans"),
    "replan_failures": ("int", "catch.replan_failures"),
    "camera_frames_accepted": ("int", "catch.camera_frames_accepted"),
    "simulated_s": ("float", "timing.simulated_s [s]"),
}

#: Columns that depend on the machine and the schedule, not on the run: excluded when two
#: tables of the same campaign are compared (1 or N workers, in one go or resumed).
TIMING_COLUMNS: tuple[str, ...] = ("wall_s", "attempts", "worker")

Runner = Callable[[RunTask], tuple[str, str, dict[str, Any]]]
"""``runner(task) -> (status, message, metrics)``: runs one task's scenario."""


def _finite(x: Any) -> Any:
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _catch_metrics(catch: CatchResult | None) -> dict[str, Any]:
    """The catch phase's columns (all null when the run ended before t_f)."""
    if catch is None:
        return {}
    peak = catch.limit_usage.peak()
    impact, absorb = catch.impact, catch.absorb
    out: dict[str, Any] = {
        "outcome": catch.outcome,
        "catch_status": catch.status,
        "t_f": catch.t_f,
        "flight_time": catch.flight_time,
        "position_error_m": catch.position_error_m,
        "z_axis_angle_deg": catch.z_axis_angle_deg,
        "torque_norm_max": catch.torque_norm_max,
        "catch_velocity_usage": peak["velocity"],
        "catch_position_usage": peak["position"],
        "min_clearance_before_contact_m": catch.min_clearance_before_contact,
        "min_clearance_in_start_window_m": catch.hand_clearance.min_clearance_in_start_window_m,
        "tool_speed_at_t_f": catch.tool_speed_at_t_f,
        "revolutions": catch.revolutions,
        "plans": catch.plans,
        "replan_failures": catch.replan_failures,
        "camera_frames_accepted": catch.camera_frames_accepted,
    }
    if impact is not None:
        out.update(
            impact_relative_velocity_m_s=impact.relative_velocity,
            impact_relative_normal_velocity_m_s=impact.relative_normal_velocity,
            impact_relative_spin_rad_s=impact.relative_spin,
            impact_energy_j=impact.energy,
        )
    if absorb is not None:
        out.update(absorb_status=absorb.status, absorb_mu_required=absorb.mu_required)
    touch = catch.first_touch
    if touch is not None:
        out.update(first_touch_before_t_f_s=touch.before_t_f, first_touch_slip_m_s=touch.slip_speed)
    estimate = catch.estimate_at_contact
    if estimate is not None:
        out.update(
            estimate_lateral_error_m=estimate.lateral_error_m,
            estimate_spin_slip_m_s=estimate.spin_slip_m_s,
        )
    return out


def pizza_metrics(result: PizzaResult) -> dict[str, Any]:
    """The :data:`METRICS` of a pizza run, read from its typed result (missing: ``None``).

    Each value is the one ``summary.json`` holds under the key :data:`METRICS` names; a
    non-finite number (a mu no finger forces can meet, a diverged run) is a null.
    """
    report = result.toss.report
    peak = report.limit_usage.peak()
    out: dict[str, Any] = dict.fromkeys(METRICS)
    out.update(
        toss_status=report.status,
        friction_ok=report.friction_ok,
        mu_required=report.mu_required,
        mu_lower_bound=report.friction_mu_lower_bound,
        toss_velocity_usage=peak["velocity"],
        toss_torque_usage=peak["torque"],
        release_time=report.release_time,
        peak_joint_torque_toss=report.peak_joint_torque,
        simulated_s=result.timing.simulated_s,
    )
    out.update(_catch_metrics(result.catch))
    types = {"float": float, "int": int, "bool": bool, "str": str}
    for name, (kind, _) in METRICS.items():
        value = out[name]
        if value is not None:
            out[name] = _finite(types[kind](value))
    return out


def run_pizza_task(task: RunTask) -> tuple[str, str, dict[str, Any]]:
    """The pizza scenario of ``task``: ``(status, reason, metrics)``."""
    from tosscatch.scenarios.pizza import run_pizza

    result = run_pizza(scenario_config(task))
    return result.status, result.reason, pizza_metrics(result)


RUNNERS: dict[str, Runner] = {"pizza": run_pizza_task}


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return str(get_worker().name)
    except (ImportError, ValueError):
        return f"{socket.gethostname()}:{os.getpid()}"


def error_row(task: RunTask, message: str, attempts: int, wall_s: float | None) -> dict[str, Any]:
    """The row of a run that produced no result (it raised, or its workers died)."""
    row = _base_row(task)
    row.update(status=ERROR_STATUS, message=message)
    row.update(dict.fromkeys(METRICS))
    row.update(wall_s=wall_s, attempts=attempts, worker=None)
    return row


def _base_row(task: RunTask) -> dict[str, Any]:
    row: dict[str, Any] = {"index": task.index, "seed": task.seed}
    row.update(task.values)
    return row


def execute(task: RunTask, runner: Runner | None = None) -> dict[str, Any]:
    """Run ``task`` and return its row (module docstring); exceptions become ``"error"`` rows.

    Args:
        task: the run.
        runner: the scenario function (default: the task's scenario from :data:`RUNNERS`);
            injected by tests.
    """
    run = runner if runner is not None else RUNNERS[task.scenario]
    t0 = time.perf_counter()
    try:
        # a diverging run overflows on its way to status "non_finite": that is its result
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            status, message, metrics = run(task)
    except Exception as err:  # recorded in the table, never lost
        logger.info("run %d raised %s: %s", task.index, type(err).__name__, err)
        row = error_row(task, f"{type(err).__name__}: {err}", task.attempt, None)
    else:
        row = _base_row(task)
        row.update(status=status, message=message)
        row.update({name: metrics.get(name) for name in METRICS})
    row.update(wall_s=time.perf_counter() - t0, attempts=task.attempt, worker=_worker_name())
    return row


def warm_up() -> float:
    """Load the planner's compiled kernels in this process; returns the time taken [s].

    A short pizza run (a 0.25 m toss by the paper's law, a 250 Hz loop) calls every numba
    kernel once: they are loaded from numba's on-disk cache (compiled into it by the first
    process that needs them), so later runs in this worker pay nothing for them.
    """
    from tosscatch.config import apply_overrides
    from tosscatch.scenarios.pizza import PizzaConfig, run_pizza

    t0 = time.perf_counter()
    short = {
        "toss": {"h_d": 0.25, "n_d": 5.0, "mode": "paper", "substeps": 2},
        "catch": {"control_rate": 250.0},
        "camera": {"rate": 125.0},
    }
    run_pizza(apply_overrides(PizzaConfig(), short))
    return time.perf_counter() - t0
