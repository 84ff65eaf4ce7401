"""Subcommands of the ``tosscatch`` CLI, one module each (imported lazily by ``cli``)."""

from __future__ import annotations

import argparse
import dataclasses
from typing import Any


def add_run_arguments(parser: argparse.ArgumentParser, *, config: str, out: str) -> None:
    """The options every scenario command shares: ``--config``, ``--out``, ``--no-animation``.

    Args:
        parser: the subcommand's parser.
        config: name of the scenario's config dataclass (shown in the help).
        out: default run folder.
    """
    parser.add_argument(
        "--config", metavar="FILE.toml", help=f"override the default parameters ({config})"
    )
    parser.add_argument("--out", metavar="DIR", default=out, help=f"run folder (default: {out})")
    parser.add_argument("--no-animation", action="store_true", help="do not build animation.html")


def add_robot_argument(parser: argparse.ArgumentParser) -> None:
    """``--robot NAME|FILE.urdf``: the arm of a pizza or toss run (the config's ``robot``)."""
    parser.add_argument(
        "--robot",
        metavar="NAME|FILE.urdf",
        default=None,
        help="the arm: rodyman (default), panda, ur5, talos_left_arm or a URDF file (whose "
        "[robot] table in --config names its ee_frame); replaces the config's robot",
    )


def with_robot(config: Any, robot: str | None) -> Any:
    """``config`` with ``robot.name`` set from ``--robot`` (unchanged when it is None)."""
    if robot is None:
        return config
    return dataclasses.replace(config, robot=dataclasses.replace(config.robot, name=robot))
