"""The plots a user looks for first in a pizza run: where the tool and the dough went, and
how well the flight estimator knew where the dough was.

Each function builds and returns a matplotlib ``Figure`` (so that it can be inspected or
shown), and :func:`write_motion_figures` saves them into a run folder's ``figures/``.
matplotlib is imported inside the functions (Agg back end), never at module import.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from tosscatch._validate import Array
from tosscatch.errors import VizError
from tosscatch.viz._figures import pyplot, save

__all__ = [
    "MOTION_FIGURES",
    "estimator_error_figure",
    "paths_3d_figure",
    "positions_figure",
    "write_motion_figures",
]

#: File names under ``figures/`` (positions, 3D paths, estimator error).
MOTION_FIGURES = ("positions.png", "paths_3d.png", "estimator_error.png")

_AXES = ("x", "y", "z")


def _points(x: Any, n: int, field: str) -> Array:
    arr = np.asarray(x, dtype=float)
    if arr.shape != (n, 3) or not np.all(np.isfinite(arr)):
        raise VizError(field, f"must be a finite array of shape ({n}, 3), got {arr.shape}")
    return arr


def _mark_events(ax: Any, release_time: float | None, catch_time: float | None) -> None:
    for when, label, style in ((release_time, "release", ":"), (catch_time, "catch", "--")):
        if when is not None and np.isfinite(when):
            ax.axvline(when, color="0.4", linestyle=style, linewidth=0.9, label=label)


def positions_figure(
    t: Any,
    p_tool_world: Any,
    p_dough_world: Any,
    *,
    release_time: float | None = None,
    catch_time: float | None = None,
) -> Any:
    """Tool origin and dough centre, world x, y and z against time (one panel per axis).

    Args:
        t: scenario time (N,) [s].
        p_tool_world: tool origin (N, 3) [m], world.
        p_dough_world: dough centre of mass (N, 3) [m], world.
        release_time, catch_time: marked with vertical lines [s].
    """
    t = np.asarray(t, dtype=float)
    p_tool = _points(p_tool_world, t.shape[0], "p_tool_world")
    p_dough = _points(p_dough_world, t.shape[0], "p_dough_world")
    fig, axes = pyplot().subplots(3, 1, figsize=(7.5, 7.0), sharex=True)
    for i, ax in enumerate(axes):
        ax.plot(t, p_tool[:, i], color="tab:blue", label="tool")
        ax.plot(t, p_dough[:, i], color="tab:orange", label="dough")
        _mark_events(ax, release_time, catch_time)
        ax.set_ylabel(f"{_AXES[i]} world [m]")
        ax.grid(True, alpha=0.3)
    axes[0].set_title("Tool and dough positions")
    axes[0].legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("time [s]")
    return fig


def paths_3d_figure(p_tool_world: Any, p_dough_world: Any) -> Any:
    """The 3D paths of the tool origin and the dough centre [m], world (equal axes)."""
    p_tool = np.asarray(p_tool_world, dtype=float)
    p_tool = _points(p_tool, p_tool.shape[0], "p_tool_world")
    p_dough = _points(p_dough_world, p_tool.shape[0], "p_dough_world")
    fig = pyplot().figure(figsize=(6.5, 6.0))
    ax = fig.add_subplot(projection="3d")
    ax.plot(*p_tool.T, color="tab:blue", label="tool")
    ax.plot(*p_dough.T, color="tab:orange", label="dough")
    ax.scatter(*p_tool[0], color="tab:blue", marker="o", label="tool start")
    ax.scatter(*p_dough[-1], color="tab:orange", marker="x", label="dough end")
    both = np.vstack([p_tool, p_dough])
    centre, half = both.mean(axis=0), 0.5 * float(np.ptp(both, axis=0).max()) or 0.1
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre, strict=True):
        setter(c - half, c + half)
    ax.set_xlabel("x world [m]")
    ax.set_ylabel("y world [m]")
    ax.set_zlabel("z world [m]")
    ax.set_title("Tool and dough paths")
    ax.legend(loc="upper left", fontsize="small")
    return fig


def estimator_error_figure(t: Any, p_error_world: Any, sigma_p_world: Any) -> Any:
    """The flight estimator's position error per world axis with its +-3 sigma band.

    Args:
        t: camera frame times (F,) [s].
        p_error_world: estimated minus true dough position (F, 3) [m].
        sigma_p_world: the estimator's standard deviation per axis (F, 3) [m].
    """
    t = np.asarray(t, dtype=float)
    err = 1e3 * _points(p_error_world, t.shape[0], "p_error_world")
    sigma = 1e3 * _points(sigma_p_world, t.shape[0], "sigma_p_world")
    fig, axes = pyplot().subplots(3, 1, figsize=(7.5, 7.0), sharex=True)
    for i, ax in enumerate(axes):
        ax.fill_between(
            t, -3.0 * sigma[:, i], 3.0 * sigma[:, i], color="tab:green", alpha=0.25,
            label="+-3 sigma (estimator)",
        )  # fmt: skip
        ax.plot(t, err[:, i], color="tab:red", marker=".", markersize=3, label="error")
        ax.axhline(0.0, color="0.5", linewidth=0.6)
        ax.set_ylabel(f"{_AXES[i]} error [mm]")
        ax.grid(True, alpha=0.3)
    inside = float(np.mean(np.all(np.abs(err) <= 3.0 * sigma, axis=1)))
    axes[0].set_title(
        f"Flight estimator: position error, estimate - truth\n({100 * inside:.0f} % of frames "
        "inside 3 sigma on every axis)"
    )
    axes[0].legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("time [s]")
    return fig


def write_motion_figures(
    folder: str | Path,
    trajectories: dict[str, Any],
    estimates: Any | None,
    *,
    release_time: float | None = None,
    catch_time: float | None = None,
) -> list[str]:
    """Save the figures of this module into ``folder``; returns the file names written.

    Args:
        folder: the run folder's ``figures/``.
        trajectories: the run's arrays (``t``, ``T_world_tool``, ``T_world_dough``).
        estimates: a :class:`~tosscatch.scenarios.pizza.flight.EstimateLog` (or None: no
            estimator figure).
    """
    out = Path(folder)
    t = np.asarray(trajectories["t"], dtype=float)
    p_tool = np.asarray(trajectories["T_world_tool"], dtype=float)[:, :3, 3]
    p_dough = np.asarray(trajectories["T_world_dough"], dtype=float)[:, :3, 3]
    names = []
    if t.shape[0] >= 2:
        events = {"release_time": release_time, "catch_time": catch_time}
        save(positions_figure(t, p_tool, p_dough, **events), out / MOTION_FIGURES[0])
        save(paths_3d_figure(p_tool, p_dough), out / MOTION_FIGURES[1])
        names += list(MOTION_FIGURES[:2])
    if estimates is not None and len(estimates.t) >= 2:
        fig = estimator_error_figure(estimates.t, estimates.p_error_world, estimates.sigma_p_world)
        save(fig, out / MOTION_FIGURES[2])
        names.append(MOTION_FIGURES[2])
    return names
