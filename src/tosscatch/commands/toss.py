"""``tosscatch toss``: the toss phase of the pizza scenario alone (Satici Secs. VI-A, VII).

Runs :func:`tosscatch.scenarios.pizza.toss.run_toss` with the defaults of
:class:`~tosscatch.scenarios.pizza.config.PizzaParams` (overridden by ``--config``, which may
be a ``tosscatch pizza`` configuration: the sections only the full scenario reads are
ignored, named on stderr), lets the
released dough fly back to its release height, and writes a run folder: ``summary.json``
(``status``, the ``toss`` object, the flight, every parameter), ``trajectories.npz``,
``figures/fig2a_toss.png`` (Satici Fig. 2a) and ``animation.html``.

``tosscatch toss --map [--heights H,...] [--revolutions N,...] [--out DIR]``: what can this
arm toss? Plans the toss (:func:`tosscatch.planning.toss.toss_feasibility_map`) over the grid
and writes ``map.json``, ``map.csv``, ``figures/toss_map.png`` and ``summary.json`` (per
revolutions the largest feasible height, the paper's target's verdict) atomically, progress
on stderr; exit 0, or 2 on bad input before any work.

Exit codes: 0 when the dough was released (status ``ok``, or ``friction_exceeded`` /
``pulling_finger`` / ``below_min_normal_force`` / ``limits_exceeded``: released, but the
fingers' friction or the arm's joint limits do not hold, as on the paper's toss with mu =
0.8; said on stderr and in the summary); 1 when the toss failed (``not_released``,
``arm_singular``, ``non_finite``); 2 on bad input, before any work.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np

from tosscatch.commands import add_robot_argument, add_run_arguments, with_robot

HELP = "the toss phase of the pizza scenario alone"


#: Default grids of ``--map`` (they bracket RoDyMan's feasible cells, at most 0.04 m and
#: 1.5 revolutions, and reach the paper's target, 0.5 m and 5 revolutions).
MAP_HEIGHTS = (0.01, 0.02, 0.04, 0.08, 0.2, 0.5)  # [m]
MAP_REVOLUTIONS = (0.5, 1.0, 1.5, 2.0, 3.0, 5.0)  # [-]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_run_arguments(parser, config="PizzaParams", out="runs/toss")
    add_robot_argument(parser)
    parser.add_argument(
        "--map",
        action="store_true",
        help="instead of one toss, plan the toss over a grid of apex heights and revolutions "
        "and write what this arm can toss: map.json, map.csv, figures/toss_map.png "
        "(default --out runs/toss_map)",
    )
    parser.add_argument(
        "--heights",
        default=None,
        metavar="H1,H2,...",
        help=f"--map apex heights h_d [m], 0.01-5 (default {','.join(map(str, MAP_HEIGHTS))})",
    )
    parser.add_argument(
        "--revolutions",
        default=None,
        metavar="N1,N2,...",
        help="--map revolutions n_d, 0-50 (default "
        f"{','.join(map(str, MAP_REVOLUTIONS))}); at most 400 cells",
    )


def _grid(
    text: str | None, default: tuple[float, ...], field: str, lo: float, hi: float
) -> list[float]:
    """A comma-separated grid, each value in [lo, hi], sorted and distinct."""
    from tosscatch.errors import ConfigError

    if text is None:
        return list(default)
    try:
        values = [float(x) for x in text.split(",") if x.strip()]
    except ValueError as err:
        raise ConfigError(field, f"must be comma-separated numbers, got {text!r}") from err
    if not values:
        raise ConfigError(field, f"must hold at least one number, got {text!r}")
    for x in values:
        if not (lo <= x <= hi):  # also NaN
            raise ConfigError(field, f"each value must be in [{lo:g}, {hi:g}], got {x:g}")
    if len(set(values)) != len(values):
        raise ConfigError(field, f"must not repeat a value, got {text!r}")
    return sorted(values)


def run(args: argparse.Namespace) -> int:
    from tosscatch.cli_progress import Progress
    from tosscatch.config import apply_overrides, load_toml
    from tosscatch.io.run_folder import check_writable, write_run
    from tosscatch.scenarios.pizza.config import PizzaParams
    from tosscatch.scenarios.pizza.toss import (
        check_toss_config,
        fly_after_release,
        run_toss,
        toss_trajectories,
    )

    config = PizzaParams()
    if args.config:
        config = apply_overrides(config, toss_keys(load_toml(args.config)))
    config = with_robot(config, args.robot).validate()
    check_toss_config(config)
    if args.print_config:
        from tosscatch.commands import print_config
        from tosscatch.scenarios.pizza.config import RANGES
        from tosscatch.scenarios.pizza.parameters import PIZZA_PARAMETERS

        return print_config(config, PIZZA_PARAMETERS, "toss", RANGES)
    if args.map:
        return _run_map(args, config)
    if args.heights is not None or args.revolutions is not None:
        from tosscatch.errors import ConfigError

        field = "--heights" if args.heights is not None else "--revolutions"
        raise ConfigError(field, "is a grid of --map; add --map")
    out = check_writable(args.out)
    with Progress("toss", total=config.toss.max_duration) as bar:
        result = run_toss(config, progress=bar.update)
    flight = fly_after_release(config, result)
    trajectories, series = toss_trajectories(config, result, flight)

    toss = result.summary()

    # A toss that ends at its first tick (e.g. a singular start) has no curve to draw.
    drawn = ["figures/fig2a_toss.png"] if len(series["t"]) >= 2 else []

    def figures(folder: Path) -> None:
        from tosscatch.viz.pizza_figures import commanded_targets, fig2a_toss

        if not drawn:
            return
        fig2a_toss(
            folder / "fig2a_toss.png",
            series["t"],
            series["v_z"],
            series["z"],
            series["yaw_rate"],
            series["yaw_angle"],
            release_time=toss["release_time"],
            targets=commanded_targets(toss),
        )

    summary: dict[str, Any] = {
        "status": result.status,
        "toss": toss,
        "flight": flight.summary if flight is not None else None,
        "parameters": config.as_dict(),
        "figures": drawn,
    }
    path = write_run(
        out,
        scenario="toss",
        summary=summary,
        trajectories=trajectories,
        figures=figures,
        animation=not args.no_animation,
    )
    _print_table(toss, path)
    if result.status != "ok":
        print(f"toss status: {result.status}", file=sys.stderr)
    return 0 if result.release is not None else 1


def toss_keys(data: dict[str, Any]) -> dict[str, Any]:
    """The keys of a pizza configuration file that the toss reads.

    One TOML file serves ``tosscatch pizza`` and ``tosscatch toss``: the whole file is
    checked as a :class:`~tosscatch.scenarios.pizza.config.PizzaConfig` (so a typo in a
    section the toss does not read is still an error), and the keys only the full scenario
    reads (``camera``, ``catch``, ``seed``) are dropped with a one-line note on stderr.

    Raises:
        ConfigError: an unknown key or a value of the wrong type anywhere in the file.
    """
    import dataclasses

    from tosscatch.config import apply_overrides
    from tosscatch.scenarios.pizza.config import PizzaConfig, PizzaParams

    apply_overrides(PizzaConfig(), data)
    used = {f.name for f in dataclasses.fields(PizzaParams)}
    ignored = [key for key in data if key not in used]
    if ignored:
        print(
            f"toss: ignoring what only `tosscatch pizza` reads: {', '.join(ignored)}",
            file=sys.stderr,
        )
    return {key: value for key, value in data.items() if key in used}


def _run_map(args: argparse.Namespace, config: Any) -> int:
    """``--map``: the feasibility map of the configured arm, grasp and friction."""
    from tosscatch.cli_progress import Progress
    from tosscatch.errors import ConfigError
    from tosscatch.io.run_folder import check_writable, write_run
    from tosscatch.planning.toss import toss_feasibility_map
    from tosscatch.scenarios.pizza.config import make_dough
    from tosscatch.scenarios.pizza.toss import make_toss_grasp
    from tosscatch.viz.toss_map_figures import write_toss_map

    heights = _grid(args.heights, MAP_HEIGHTS, "--heights", 0.01, 5.0)
    revolutions = _grid(args.revolutions, MAP_REVOLUTIONS, "--revolutions", 0.0, 50.0)
    cells = len(heights) * len(revolutions)
    if cells > 400:
        raise ConfigError("--revolutions", f"with --heights gives {cells} cells, at most 400")
    out_arg = args.out if args.out != "runs/toss" else "runs/toss_map"
    out = check_writable(out_arg)
    dough = make_dough(config.dough)
    grasp = make_toss_grasp(config, dough)
    f = config.fingers
    with Progress("toss map", total=float(cells)) as bar:
        rows = toss_feasibility_map(
            config.arm(), heights, revolutions, dough=dough,
            grasp=grasp, q0=config.q0, mu=f.mu, torsional_friction=f.torsional_friction,
            perturbation=config.toss.twist_perturbation, min_normal_force=f.min_normal_force,
            gravity=config.gravity, rate=config.toss.control_rate,
            brake_margin=config.toss.brake_margin,
            finger_opening_time=config.toss.finger_opening_time,
            progress=lambda done, total: bar.update(float(done)),
        )  # fmt: skip
    summary = _map_summary(rows, heights, revolutions, config)

    def files(figures: Path) -> None:  # map.json and map.csv beside figures/
        write_toss_map(rows, figures.parent)

    path = write_run(
        out, scenario="toss_map", summary=summary, trajectories={}, figures=files,
        animation=False,
    )  # fmt: skip
    for line in _map_lines(summary):
        print(line)
    print(f"{'map folder':<26} {path}")
    return 0


def _map_summary(rows: Any, heights: list[float], revolutions: list[float], config: Any) -> dict:
    """The map's key answers (``summary.json``): per revolutions the largest feasible height."""
    import dataclasses

    best: dict[str, float | None] = {}
    for n in revolutions:
        ok = [r.h_d for r in rows if r.n_d == n and r.feasible]
        best[f"{n:g}"] = max(ok) if ok else None
    paper = next((r for r in rows if (r.h_d, r.n_d) == (0.5, 5.0)), None)
    return {
        "status": "ok",
        "heights": heights,
        "revolutions": revolutions,
        "cells": len(rows),
        "feasible_cells": sum(r.feasible for r in rows),
        "largest_feasible_height_by_revolutions": best,
        "paper_target": None if paper is None else dataclasses.asdict(paper),
        "files": ["map.json", "map.csv", "figures/toss_map.png"],
        "parameters": config.as_dict(),
    }


def _map_lines(summary: dict[str, Any]) -> list[str]:
    lines = [f"{'feasible cells':<26} {summary['feasible_cells']} of {summary['cells']}"]
    for n, h in summary["largest_feasible_height_by_revolutions"].items():
        shown = "none" if h is None else f"{h:g} m"
        lines.append(f"{'largest h_d at n_d = ' + n:<26} {shown}")
    paper = summary["paper_target"]
    if paper is not None:
        verdict = "feasible" if paper["feasible"] else f"infeasible ({paper['limiting']})"
        lines.append(f"{'paper target (0.5 m, 5)':<26} {verdict}")
    return lines


def _fmt(x: Any) -> str:
    if x is None:
        return "-"
    if isinstance(x, (list, tuple, np.ndarray)):
        return "[" + ", ".join(f"{float(e):.5g}" for e in x) + "]"
    if isinstance(x, float):
        return f"{x:.6g}"
    return str(x)


def _print_table(toss: dict[str, Any], path: Path) -> None:
    rows = (
        ("status", "status", ""),
        ("commanded twist", "commanded_twist", "[m/s, rad/s]"),
        ("release twist", "release_twist", "[m/s, rad/s]"),
        ("release time", "release_time", "[s]"),
        ("release position", "release_position", "[m]"),
        ("max constraint residual", "max_constraint_residual", ""),
        ("min normal force", "min_normal_force", "[N]"),
        ("friction ok (mu)", "friction_ok", f"(mu = {toss['mu']})"),
        ("required |f_t|/f_n", "max_tangential_to_normal_ratio", ""),
        ("mu required (exact)", "mu_required", "(any finger forces; inf: none)"),
        ("mu lower bound", "friction_mu_lower_bound", ""),
        ("peak joint torque", "peak_joint_torque", "[N m]"),
    )
    for label, key, unit in rows:
        print(f"{label:<26} {_fmt(toss[key])} {unit}".rstrip())
    print(f"{'run folder':<26} {path}")
