"""``tosscatch toss``: the toss phase of the pizza scenario alone (Satici Secs. VI-A, VII).

Runs :func:`tosscatch.scenarios.pizza.toss.run_toss` with the defaults of
:class:`~tosscatch.scenarios.pizza.config.PizzaParams` (overridden by ``--config``, which may
be a ``tosscatch pizza`` configuration: the sections only the full scenario reads are
ignored, named on stderr), lets the
released dough fly back to its release height, and writes a run folder: ``summary.json``
(``status``, the ``toss`` object, the flight, every parameter), ``trajectories.npz``,
``figures/fig2a_toss.png`` (Satici Fig. 2a) and ``animation.html``.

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


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_run_arguments(parser, config="PizzaParams", out="runs/toss")
    add_robot_argument(parser)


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
