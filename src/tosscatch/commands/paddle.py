"""``tosscatch paddle``: the virtual nonprehensile joint study (Schill and Buss, Secs. IV-V).

Runs :func:`tosscatch.scenarios.paddle.run_paddle` with the defaults of
:class:`~tosscatch.scenarios.paddle.PaddleConfig` (overridden by ``--config``), prints our
numbers beside the paper's, and writes a run folder: ``summary.json``, ``trajectories.npz``,
``figures/fig4_methods.png``, ``figures/fig5_gamma_sweep.png``,
``figures/fig8_joint_errors.png`` and ``animation.html``.

Exit codes: 0 when the study completed (status ``ok``, or ``partial``: some optimised case
has no feasible parameters on our model, a finding the summary explains); 1 when the
simulated experiment diverged (``experiment_diverged``); 2 on bad input, before any work.
"""

from __future__ import annotations

import argparse
import sys

from tosscatch.commands import add_run_arguments

HELP = "the virtual nonprehensile joint study with a planar 2R paddle"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_run_arguments(parser, config="PaddleConfig", out="runs/paddle")


def run(args: argparse.Namespace) -> int:
    from tosscatch.cli_progress import Progress
    from tosscatch.config import apply_overrides, load_toml
    from tosscatch.io.run_folder import check_writable
    from tosscatch.scenarios.paddle import PaddleConfig, check_config, run_paddle
    from tosscatch.scenarios.paddle.table import table_lines

    config = PaddleConfig()
    if args.config:
        config = apply_overrides(config, load_toml(args.config))
    config = check_config(config)
    if args.print_config:
        from tosscatch.commands import print_config
        from tosscatch.scenarios.paddle.parameters import PADDLE_PARAMETERS

        return print_config(config, PADDLE_PARAMETERS, "paddle")
    out = check_writable(args.out)
    with Progress("paddle", total=1.0) as bar:
        result = run_paddle(config, progress=bar.update)
    path = result.write(out, animation=not args.no_animation)
    for line in table_lines(result):
        print(line)
    print(f"{'run folder':<28} {path}")
    if not result.ok:
        print(f"paddle: {result.status}", file=sys.stderr)
        return 1
    return 0
