"""Subcommands of the ``tosscatch`` CLI, one module each (imported lazily by ``cli``)."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from collections.abc import Mapping
from typing import Any


def add_run_arguments(parser: argparse.ArgumentParser, *, config: str, out: str) -> None:
    """The options every scenario command shares: ``--config``, ``--print-config``, ``--out``,
    ``--no-animation``.

    Args:
        parser: the subcommand's parser.
        config: name of the scenario's config dataclass (shown in the help).
        out: default run folder.
    """
    parser.add_argument(
        "--config", metavar="FILE.toml", help=f"override the default parameters ({config})"
    )
    parser.add_argument(
        "--print-config",
        action="store_true",
        help="print the configuration (defaults, or --config applied) as commented TOML: every "
        "key with its meaning, unit, valid range and source; run nothing",
    )
    parser.add_argument("--out", metavar="DIR", default=out, help=f"run folder (default: {out})")
    parser.add_argument("--no-animation", action="store_true", help="do not build animation.html")


def print_config(config: Any, docs: Mapping[str, Any], scenario: str, ranges: Any = None) -> int:
    """Write ``config`` as commented TOML to stdout (``--print-config``); returns 0.

    Feeding the output back with ``--config`` reproduces the same configuration.
    """
    from tosscatch.config import to_commented_toml

    header = (
        f"The configuration of `tosscatch {scenario}` ({type(config).__name__}).",
        f"Save it, edit it and run `tosscatch {scenario} --config FILE.toml`;",
        "keys left out keep their defaults. Every key: meaning, unit, valid range, and",
        "whether its value comes from the paper or is an assumption (with its source).",
    )
    sys.stdout.write(to_commented_toml(config, docs, header, ranges))
    return 0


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
