"""``tosscatch pizza``: the full pizza scenario of Satici et al. (Sec. VII) in one run.

The arm tosses the dough, a simulated camera tracks it, the catch is replanned from every
new estimate and the arm catches it. Writes the run folder ``--out`` (default
``runs/pizza``): ``summary.json`` (``status``, ``toss``, ``catch``, ``params``, ``seed``,
``paper``, ``timing``), ``trajectories.npz``, ``figures/fig2a_toss.png``,
``figures/fig2b_catch.png``, ``figures/positions.png`` (tool and dough against time),
``figures/paths_3d.png``, ``figures/estimator_error.png`` (the flight estimator's error with
its 3-sigma band) and ``animation.html``; prints our key numbers beside the paper's.
``--print-config`` prints every parameter as commented TOML instead (nothing is run).
With an empty numba cache (no ``tosscatch warmup`` yet), the catch planner's kernels compile
in a child process while the toss runs, and the planner's calls before the child ends run the
kernels interpreted instead of waiting (:class:`tosscatch._warmup.BackgroundCompile` with
``interpreted``); a child still compiling when the run ends is left to fill the cache
(stopped when the run is interrupted).

Exit codes: 0 when every phase succeeded and the dough is caught within the tolerances, 1
when the run completed with a failure status (a toss outside its model, e.g.
``toss_friction_exceeded``, or a dough not caught; the summary says why), 2 on bad input
(unknown config key, value out of range, unwritable ``--out``): then nothing is written.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import textwrap
from typing import Any

import numpy as np

from tosscatch.commands import add_robot_argument, add_run_arguments, with_robot

HELP = "the full pizza scenario: toss, camera-tracked flight with replanning, catch"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_run_arguments(parser, config="PizzaConfig", out="runs/pizza")
    add_robot_argument(parser)
    parser.add_argument(
        "--seed", type=int, default=None, help="seed of the camera noise (default: config seed, 0)"
    )
    parser.add_argument(
        "--preset",
        default=None,
        metavar="NAME",
        help="defaults to start from: default (the planned toss) or paper (the paper's "
        "idealised toss: its law from rest, bilateral contacts, no limits, h_d 0.5 m, n_d 5); "
        'also TOML preset = "paper"',
    )
    parser.add_argument(
        "--validate",
        action="store_true",
        help="replay the finished run in MuJoCo (tosscatch validate); exit 1 unless it agrees",
    )


def run(args: argparse.Namespace) -> int:
    from tosscatch._warmup import BackgroundCompile
    from tosscatch.cli_progress import Progress
    from tosscatch.config import apply_overrides, load_toml
    from tosscatch.io.run_folder import check_writable
    from tosscatch.scenarios.pizza import run_pizza
    from tosscatch.scenarios.pizza.config import preset_config

    overrides = load_toml(args.config) if args.config else {}
    name = args.preset if args.preset is not None else overrides.get("preset", "default")
    if args.preset is not None:
        overrides = {**overrides, "preset": args.preset}
    config = apply_overrides(preset_config(name), overrides)
    if args.seed is not None:
        config = dataclasses.replace(config, seed=args.seed)
    config = with_robot(config, args.robot).validate()
    if args.print_config:
        from tosscatch.commands import print_config
        from tosscatch.scenarios.pizza.config import RANGES
        from tosscatch.scenarios.pizza.parameters import PIZZA_PARAMETERS

        return print_config(config, PIZZA_PARAMETERS, "pizza", RANGES)
    if args.validate:  # fail before the run when MuJoCo is missing
        from tosscatch.validation.scene import import_mujoco

        import_mujoco()
    out = check_writable(args.out)
    # the planner's kernels the numba cache lacks compile in a child process during the toss;
    # planner calls before it ends run interpreted
    with BackgroundCompile(interpreted=True, detach=True), Progress("pizza", total=1.0) as bar:
        result = run_pizza(config, progress=bar.update)
    path = result.write(out, animation=not args.no_animation)
    print_table(result.summary())
    print(f"{'run folder':<28} {path}")
    if args.validate:
        from tosscatch.validation import validate_run, write_validation

        validation = validate_run(path)
        write_validation(path, validation)
        print(f"{'MuJoCo validation':<28} {validation.summary_line()}")
        if validation.verdict != "agrees":
            return 1
    if not result.ok:
        print(f"pizza: {result.status}: {result.reason}", file=sys.stderr)
        return 1
    return 0


def _fmt(x: Any, digits: int = 4) -> str:
    if x is None:
        return "-"
    if isinstance(x, (list, tuple, np.ndarray)):
        return "[" + ", ".join(f"{float(e):.{digits}g}" for e in np.ravel(x)) + "]"
    if isinstance(x, float):
        return f"{x:.{digits + 1}g}"
    return str(x)


def print_table(summary: dict[str, Any]) -> None:
    """Print the key numbers beside the paper's (stdout), from a run's summary."""
    from tosscatch.scenarios.pizza.serialise import table_rows

    print(f"{'quantity':<28} {'ours':<44} {'paper':<40} unit")
    for label, ours, theirs, unit in table_rows(summary):
        print(f"{label:<28} {_fmt(ours):<44} {_fmt(theirs):<40} {unit}".rstrip())
    if summary.get("reason"):
        print(f"{'reason':<28} {summary['reason']}")
    for note in summary.get("differences_from_paper", []):
        print(textwrap.fill(note, width=100, initial_indent="note: ", subsequent_indent="  "))
