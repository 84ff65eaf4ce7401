"""Figures of the pizza paper (Satici Fig. 2), as plain functions writing PNG files.

matplotlib is imported inside the functions (Agg back end), never at module import.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from tosscatch._validate import Array
from tosscatch.errors import VizError
from tosscatch.viz._figures import pyplot, save

__all__ = ["commanded_targets", "fig2a_toss", "fig2b_catch", "fig2b_figure"]


def _series(x: Any, n: int, field: str) -> Array:
    """``x`` as a float array of shape (n,); non-finite samples (a run that diverged) are
    drawn as gaps, so that a failed run still gets its figures."""
    arr = np.asarray(x, dtype=float)
    if arr.shape != (n,):
        raise VizError(field, f"must be an array of shape ({n},), got {arr.shape}")
    return np.where(np.isfinite(arr), arr, np.nan)


def commanded_targets(toss: dict[str, Any]) -> tuple[float, float] | None:
    """The commanded ``(v_z, yaw_rate)`` of a toss summary, drawn dashed in Fig. 2a."""
    twist = toss.get("commanded_twist")
    if twist is None:
        return None
    return float(twist[2]), float(twist[5])


def fig2a_toss(
    path: str | Path,
    t: Any,
    v_z: Any,
    z: Any,
    yaw_rate: Any,
    yaw_angle: Any,
    *,
    release_time: float | None = None,
    targets: tuple[float, float] | None = None,
    usage: dict[str, Any] | None = None,
    mu_ratio: float | None = None,
) -> Path:
    """Satici Fig. 2a: vertical velocity and position, yaw velocity and angle against time.

    Layout as in the paper: top-left vertical velocity, top-right vertical position,
    bottom-left yaw velocity, bottom-right yaw angle (in revolutions on the right axis).

    Args:
        path: PNG file to write.
        t: time (N,) [s] from the start of the toss.
        v_z: world-z velocity of the dough's centre of mass (N,) [m/s].
        z: world-z position of the centre of mass (N,) [m].
        yaw_rate: body angular velocity about the dough normal (N,) [rad/s].
        yaw_angle: accumulated rotation about the normal (N,) [rad].
        release_time: marked with a vertical line [s].
        targets: commanded ``(v_z, yaw_rate)`` at release, drawn dashed.
        usage: a third row beyond the paper: ``friction_t``, ``friction_use`` (per tick the
            distributed forces' largest tangential-to-normal ratio over mu [-]) and
            ``usage_t``, ``usage_position``, ``usage_velocity``, ``usage_torque`` (per tick
            the largest joint-limit ratio of each kind [-]); 1 is the limit.
        mu_ratio: the exact ``mu_required / mu`` of the toss, drawn dashed on the friction
            panel (the distributed forces' ratio is an upper bound on it).

    Returns:
        The written path.

    Raises:
        VizError: arrays of different lengths or non-finite values.
    """
    plt = pyplot()

    tt = np.asarray(t, dtype=float)
    if tt.ndim != 1 or tt.size < 2:
        raise VizError("t", f"must be a 1-D array of at least 2 times, got shape {tt.shape}")
    n = tt.size
    series = {
        "v_z": _series(v_z, n, "v_z"),
        "z": _series(z, n, "z"),
        "yaw_rate": _series(yaw_rate, n, "yaw_rate"),
        "yaw_angle": _series(yaw_angle, n, "yaw_angle"),
    }
    rows = 2 if usage is None else 3
    fig, axes = plt.subplots(rows, 2, figsize=(10, 3.25 * rows), sharex=True)
    panels = (
        (axes[0, 0], "v_z", "vertical velocity [m/s]", 0),
        (axes[0, 1], "z", "vertical position [m]", None),
        (axes[1, 0], "yaw_rate", "yaw velocity [rad/s]", 1),
        (axes[1, 1], "yaw_angle", "yaw angle [rad]", None),
    )
    for ax, key, label, target_index in panels:
        ax.plot(tt, series[key], color="C0", lw=1.6)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        if release_time is not None:
            ax.axvline(release_time, color="0.4", ls=":", lw=1.0, label="release")
        if targets is not None and target_index is not None:
            ax.axhline(targets[target_index], color="C3", ls="--", lw=1.0, label="commanded")
    rev = axes[1, 1].twinx()
    lo, hi = axes[1, 1].get_ylim()
    rev.set_ylim(lo / (2.0 * np.pi), hi / (2.0 * np.pi))
    rev.set_ylabel("revolutions")
    if usage is not None:
        _usage_panels(axes[2], usage, mu_ratio, release_time)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    axes[0, 0].legend(loc="lower right", fontsize=8)
    fig.suptitle("Toss and flight of the dough (Satici et al., Fig. 2a)")
    return save(fig, path)


def _usage_panels(
    axes: Any, usage: dict[str, Any], mu_ratio: float | None, release_time: float | None
) -> None:
    """Friction use (left) and joint-limit usage (right) over time; 1 is the limit."""
    left, right = axes
    t_f = np.asarray(usage["friction_t"], dtype=float)
    use = np.asarray(usage["friction_use"], dtype=float)
    left.plot(t_f, np.where(np.isfinite(use), use, np.nan), color="C0", lw=1.2,
              label="distributed forces")  # fmt: skip
    if mu_ratio is not None:
        left.axhline(mu_ratio, color="C2", ls="--", lw=1.0, label="exact mu_required / mu")
    left.set_ylabel("friction use |f_t| / (mu f_n)")
    t_u = np.asarray(usage["usage_t"], dtype=float)
    for i, kind in enumerate(("position", "velocity", "torque")):
        right.plot(t_u, np.asarray(usage[f"usage_{kind}"], float), color=f"C{i}", lw=1.2,
                   label=kind)  # fmt: skip
    right.set_ylabel("joint-limit usage [-]")
    for ax in axes:
        ax.axhline(1.0, color="C3", lw=1.0)
        ax.grid(True, alpha=0.3)
        ax.set_xlim(left=0.0)
        if release_time is not None:
            ax.axvline(release_time, color="0.4", ls=":", lw=1.0)
        ax.legend(loc="upper left", fontsize=8)


def fig2b_catch(
    path: str | Path,
    t: Any,
    rotation_error: Any,
    position_error: Any,
    torque_norm: Any,
    manipulability: Any,
    *,
    release_time: float | None = None,
    catch_time: float | None = None,
    catch_point_error: float | None = None,
    absorb_span: tuple[float, float] | None = None,
) -> Path:
    """Satici Fig. 2b: tracking errors, torque norm and dynamic manipulability against time.

    Layout as in the paper: top-left the rotation error ``|(I - R*^T R) e3|`` and top-right
    the position error ``|p - p*|`` of the tool against the current catch plan (their sum
    bounds the potential Psi of Satici eq. (17) from above and below); bottom-left the
    Euclidean norm of the joint torques; bottom-right the dynamic manipulability index
    ``sqrt(det(J M^-1 (J M^-1)^T))``.

    Args:
        path: PNG file to write.
        t: time (N,) [s] from the start of the toss.
        rotation_error: (N,) [-]; NaN where no plan exists (the toss), not drawn.
        position_error: (N,) [m]; NaN where no plan exists.
        torque_norm: (N,) [N m].
        manipulability: (N,) [-].
        release_time: marked with a vertical line [s].
        catch_time: marked with a vertical line [s].
        catch_point_error: the tool's distance at ``catch_time`` from the TRUE catch point
            [m] (the summary's ``position_error_m``), drawn as a labelled marker beside the
            curve, which is against the plan the controller tracks.
        absorb_span: the absorb's first and last time [s], shaded on every panel (there the
            errors are against the absorb's plan, the contact to rest on the hand).

    Returns:
        The written path.

    Raises:
        VizError: arrays of different lengths, or non-finite torque/manipulability values.
    """
    fig = fig2b_figure(
        t, rotation_error, position_error, torque_norm, manipulability,
        release_time=release_time, catch_time=catch_time, catch_point_error=catch_point_error,
        absorb_span=absorb_span,
    )  # fmt: skip
    return save(fig, path)


def fig2b_figure(
    t: Any,
    rotation_error: Any,
    position_error: Any,
    torque_norm: Any,
    manipulability: Any,
    *,
    release_time: float | None = None,
    catch_time: float | None = None,
    catch_point_error: float | None = None,
    absorb_span: tuple[float, float] | None = None,
) -> Any:
    """The Figure of :func:`fig2b_catch` (same arguments but the path), not saved."""
    plt = pyplot()

    tt = np.asarray(t, dtype=float)
    if tt.ndim != 1 or tt.size < 2:
        raise VizError("t", f"must be a 1-D array of at least 2 times, got shape {tt.shape}")
    n = tt.size
    rot = np.asarray(rotation_error, dtype=float)
    pos = np.asarray(position_error, dtype=float)
    for name, arr in (("rotation_error", rot), ("position_error", pos)):
        if arr.shape != (n,):
            raise VizError(name, f"must have shape ({n},), got {arr.shape}")
    tau = _series(torque_norm, n, "torque_norm")
    w = _series(manipulability, n, "manipulability")
    fig, axes = plt.subplots(2, 2, figsize=(10, 6.5), sharex=True)
    panels = (
        (axes[0, 0], rot, "rotation error |(I - R*ᵀR) e3|"),
        (axes[0, 1], 1e3 * pos, "position error [mm]"),
        (axes[1, 0], tau, "torque norm |τ| [N m]"),
        (axes[1, 1], w, "dynamic manipulability"),
    )
    for ax, data, label in panels:
        curve = "|p - p*|, against the current plan" if ax is axes[0, 1] else None
        ax.plot(tt, data, color="C0", lw=1.4, label=curve)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        if release_time is not None:
            ax.axvline(release_time, color="0.4", ls=":", lw=1.0, label="release")
        if catch_time is not None:
            ax.axvline(catch_time, color="C3", ls="--", lw=1.0, label="catch")
        if absorb_span is not None:
            ax.axvspan(*absorb_span, color="C2", alpha=0.12, lw=0, label="absorb (vs its plan)")
    if catch_time is not None and catch_point_error is not None:
        axes[0, 1].plot(
            [catch_time], [1e3 * catch_point_error], "o", color="C3", ms=6,
            label=f"at t_f, against the true catch point: {1e3 * catch_point_error:.2f} mm",
        )  # fmt: skip
    for ax in axes[1]:
        ax.set_xlabel("time [s]")
    axes[0, 1].legend(loc="upper right", fontsize=8)
    fig.suptitle("Catching: tracking errors, torque and manipulability (Satici et al., Fig. 2b)")
    return fig
