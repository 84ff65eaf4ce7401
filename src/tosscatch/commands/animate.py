"""``tosscatch animate RUN_DIR``: rebuild a run folder's ``animation.html``."""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = "rebuild animation.html of a run folder"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "run_dir",
        metavar="RUN_DIR",
        type=Path,
        help="a run folder written by a scenario (holds summary.json and trajectories.npz)",
    )
    parser.add_argument(
        "--fps",
        type=float,
        default=None,
        help="animation frames per second of simulated time, at most 1000, kept as given "
        "(default: 60, raised for a run shorter than 2 s so that it has 120 frames)",
    )


MAX_FPS = 1000.0  # [1/s] frames per second of simulated time (the frame count is capped too)


def run(args: argparse.Namespace) -> int:
    from tosscatch.errors import InputError
    from tosscatch.viz.animation import write_animation

    if args.fps is not None and not 0.0 < args.fps <= MAX_FPS:  # also refuses NaN
        raise InputError("--fps", f"must be in (0, {MAX_FPS:g}], got {args.fps}")

    path = write_animation(args.run_dir, fps=args.fps)
    print(path)
    return 0
