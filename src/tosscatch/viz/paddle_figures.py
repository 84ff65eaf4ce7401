"""Figures of the paddle paper (Schill and Buss Figs. 4, 5 and 8) from ``trajectories.npz``.

Each ``*_figure`` function takes the mapping written by
:func:`tosscatch.scenarios.paddle.paddle_trajectories` (or the loaded ``trajectories.npz``)
and returns a matplotlib Figure whose series carry labels (so that a test, or a user, can find
them); the functions without the suffix write it as one PNG. matplotlib is imported inside
the functions (Agg back end).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from tosscatch._validate import Array
from tosscatch.errors import VizError
from tosscatch.viz._figures import pyplot, save

__all__ = [
    "fig4_methods",
    "fig4_methods_figure",
    "fig5_gamma_sweep",
    "fig5_gamma_sweep_figure",
    "fig8_joint_errors",
    "fig8_joint_errors_figure",
    "write_paddle_figures",
]


def _get(traj: Mapping[str, Any], key: str) -> Array:
    if key not in traj:
        raise VizError(key, "missing from the paddle trajectories (run `tosscatch paddle` again)")
    return np.asarray(traj[key], dtype=float)


def _case(traj: Mapping[str, Any]) -> str:
    """The tracked case of the experiment (``"S2a"`` ...), from the ``case`` entry."""
    if "case" not in traj:
        raise VizError(
            "case", "missing from the paddle trajectories (run `tosscatch paddle` again)"
        )
    return str(np.asarray(traj["case"]))


def fig4_methods_figure(traj: Mapping[str, Any]) -> Any:
    """Schill Fig. 4: joint velocities, torques and the virtual joint ``q3(t)`` of S1, S2, S3.

    Solid lines: case a (``Q3 = q3_max_cases[0]``); dashed: case b. Joint 1 blue, joint 2
    orange, ``q3`` green; black lines mark the velocity and torque limits, grey ones the
    range ``[0, Q3]`` of ``q3`` of each case. Labels: ``"S2a qdot1"``, ``"S2a tau1"``,
    ``"S2a q3"``, ...
    """
    plt = pyplot()
    t = 1e3 * _get(traj, "fig4_t")
    vlim, tlim = _get(traj, "limits_qdot"), _get(traj, "limits_tau")
    q3m = _get(traj, "q3_max_cases")
    fig, axes = plt.subplots(3, 3, figsize=(12, 8), sharex=True, sharey="row")
    colors = ("tab:blue", "tab:orange")
    for col, method in enumerate(("S1", "S2", "S3")):
        for case, style in (("a", "-"), ("b", "--")):
            name = f"{method}{case}"
            qd = _get(traj, f"fig4_{name}_qdot")
            tau = _get(traj, f"fig4_{name}_tau")
            q = _get(traj, f"fig4_{name}_q")
            for j in range(2):
                axes[0, col].plot(t, qd[:, j], style, color=colors[j], label=f"{name} qdot{j + 1}")
                axes[1, col].plot(t, tau[:, j], style, color=colors[j], label=f"{name} tau{j + 1}")
            axes[2, col].plot(t, 100 * q[:, 2], style, color="tab:green", label=f"{name} q3")
            axes[2, col].axhline(100 * q3m["ab".index(case)], ls=style, color="0.5", lw=0.8)
        for row, lim in ((0, vlim), (1, tlim)):
            for v in lim:
                axes[row, col].axhline(v, color="k", lw=0.8)
        axes[2, col].axhline(0.0, color="0.5", lw=0.8)
        axes[0, col].set_title(method)
        axes[2, col].set_xlabel("t [ms]")
    axes[0, 0].set_ylabel("joint velocity [rad/s]")
    axes[1, 0].set_ylabel("joint torque [N m]")
    axes[2, 0].set_ylabel("virtual joint q3 [cm]")
    from matplotlib.lines import Line2D  # legend proxies: not series of the axes

    handles = [
        Line2D([], [], ls=style, color=colors[j], label=f"joint {j + 1}, Q3 = {100 * q:.1f} cm")
        for q, style in zip(q3m, ("-", "--"), strict=False)
        for j in range(2)
    ]
    axes[0, 0].legend(handles=handles, fontsize=7, loc="lower left")
    return fig


def fig5_gamma_sweep_figure(traj: Mapping[str, Any]) -> Any:
    """Schill Fig. 5: ``q3`` and ``tau1`` of S2a for constant ``gamma_rel`` in {-g, ..., 6g}."""
    plt = pyplot()
    t = 1e3 * _get(traj, "fig5_t")
    gam = _get(traj, "fig5_gamma_g")
    q3, tau1 = _get(traj, "fig5_q3"), _get(traj, "fig5_tau1")
    q3max = _get(traj, "q3_max_cases")[0]
    tlim = _get(traj, "limits_tau")
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    cmap = plt.get_cmap("viridis")
    for i, gg in enumerate(gam):
        c = cmap(i / max(1, len(gam) - 1))
        ax1.plot(t, 100 * q3[i], color=c, label=f"{gg:g} g")
        ax2.plot(t, tau1[i], color=c)
    for v in (0.0, 100 * q3max):
        ax1.axhline(v, color="k", lw=0.8)
    for v in tlim:
        ax2.axhline(v, color="k", lw=0.8)
    ax1.set_ylabel("q3 [cm]")
    ax2.set_ylabel("tau1 [N m]")
    ax2.set_xlabel("t [ms]")
    ax1.legend(title="gamma_rel", fontsize=7, ncol=4)
    ax1.set_title("S2a: relative acceleration gamma_rel (Schill Fig. 5)")
    return fig


def fig8_joint_errors_figure(traj: Mapping[str, Any]) -> Any:
    """Schill Fig. 8: mean joint errors over the trials, shaded +-2 sample standard deviations.

    The title names the tracked case; the series are labelled ``"e1 mean"`` and
    ``"e1 mean +- 2 std (N trials)"`` (the shaded band), and likewise for joint 2.
    """
    plt = pyplot()
    t = 1e3 * _get(traj, "fig8_t")
    mean, std = _get(traj, "fig8_mean"), _get(traj, "fig8_std")
    n_trials = _get(traj, "fig8_error").shape[0]
    fig, ax = plt.subplots(figsize=(7, 4))
    for j, c in enumerate(("tab:blue", "tab:orange")):
        ax.plot(t, 1e3 * mean[:, j], color=c, label=f"e{j + 1} mean")
        ax.fill_between(
            t,
            1e3 * (mean[:, j] - 2 * std[:, j]),
            1e3 * (mean[:, j] + 2 * std[:, j]),
            color=c,
            alpha=0.25,
            label=f"e{j + 1} mean +- 2 std ({n_trials} trials)",
        )
    ws = _get(traj, "fig8_workspace_error")
    ax.set_title(
        f"{_case(traj)} tracked, {n_trials} trials: joint error e = q_ref - q; worst "
        f"workspace error {1e3 * float(np.max(ws)):.2f} mm",
        fontsize=10,
    )
    ax.set_xlabel("t [ms]")
    ax.set_ylabel("joint error [mrad]")
    ax.legend(fontsize=8)
    return fig


def fig4_methods(path: str | Path, traj: Mapping[str, Any]) -> Path:
    """Write :func:`fig4_methods_figure` as a PNG."""
    return save(fig4_methods_figure(traj), path)


def fig5_gamma_sweep(path: str | Path, traj: Mapping[str, Any]) -> Path:
    """Write :func:`fig5_gamma_sweep_figure` as a PNG."""
    return save(fig5_gamma_sweep_figure(traj), path)


def fig8_joint_errors(path: str | Path, traj: Mapping[str, Any]) -> Path:
    """Write :func:`fig8_joint_errors_figure` as a PNG."""
    return save(fig8_joint_errors_figure(traj), path)


def write_paddle_figures(folder: str | Path, traj: Mapping[str, Any]) -> list[Path]:
    """Write Figs. 4, 5 and 8 into ``folder``; returns the paths."""
    folder = Path(folder)
    return [
        fig4_methods(folder / "fig4_methods.png", traj),
        fig5_gamma_sweep(folder / "fig5_gamma_sweep.png", traj),
        fig8_joint_errors(folder / "fig8_joint_errors.png", traj),
    ]
