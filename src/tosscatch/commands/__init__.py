"""Subcommands of the ``tosscatch`` CLI, one module each (imported lazily by ``cli``)."""

from __future__ import annotations

import argparse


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
