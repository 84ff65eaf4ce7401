"""The ``tosscatch`` command.

Each subcommand lives in ``tosscatch.commands.<name>`` and is imported only when used, so
``tosscatch info`` does not pay for matplotlib. A command module defines ``HELP``,
``add_arguments(parser)`` and ``run(args) -> int``.

Exit codes, for every command (README, "Exit codes"): 0 success; 1 a run that ended with a
failure status; 2 misuse (any ``TossCatchError``: one line ``error: <field>: <what>`` on
stderr, never a traceback); 130 / 143 interrupted by SIGINT / SIGTERM (``interrupted`` on
stderr; the command's partial output is removed, see :mod:`tosscatch.interrupt`).
"""

from __future__ import annotations

import argparse
import importlib
import logging
import signal
import sys
from collections.abc import Sequence

from tosscatch.errors import TossCatchError
from tosscatch.interrupt import Interrupted, handle_signals, interrupt_in, requested

COMMANDS: dict[str, str] = {
    "info": "models, dependency versions and where things are",
    "pizza": "the pizza scenario: toss, estimated flight with replanning, catch (main job)",
    "toss": "the toss phase of the pizza scenario alone",
    "plan": "plan a catch trajectory from a JSON problem (file or - for stdin)",
    "paddle": "the virtual nonprehensile joint study with a planar 2R paddle",
    "animate": "rebuild animation.html of a run folder",
    "campaign": "a Monte Carlo campaign of a scenario on Dask: many seeded runs -> Parquet",
    "validate": "replay a finished pizza run in MuJoCo and judge each phase",
    "warmup": "compile the numba kernels of a pizza run into numba's cache (once after install)",
}


def _build_parser(argv: Sequence[str]) -> tuple[argparse.ArgumentParser, object | None]:
    parser = argparse.ArgumentParser(
        prog="tosscatch",
        description="Plan, control and simulate robots that toss and catch.",
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    # Import only the module of the command being run; list the others by their help text.
    chosen = next((a for a in argv if a in COMMANDS), None)
    module = None
    for name, summary in COMMANDS.items():
        sp = sub.add_parser(name, help=summary, description=summary)
        if name == chosen:
            module = importlib.import_module(f"tosscatch.commands.{name}")
            module.add_arguments(sp)
    return parser, module


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``tosscatch`` console script; returns the exit code."""
    args_list = list(sys.argv[1:] if argv is None else argv)
    with handle_signals():
        try:
            code = _run(args_list)
        except BaseException as err:
            interrupt = interrupt_in(err)
            if interrupt is None and requested() is None:
                raise
            return _interrupted(interrupt)
        if requested() is not None:  # the exception was lost (e.g. in a weakref callback)
            return _interrupted(None)
        return code


def _run(args_list: list[str]) -> int:
    try:
        parser, module = _build_parser(args_list)
    except ModuleNotFoundError as err:
        print(f"error: command unavailable: {err}", file=sys.stderr)
        return 2
    args = parser.parse_args(args_list)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    if module is None:
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(module.run(args))  # type: ignore[attr-defined]
    except TossCatchError as err:
        if requested() is not None:
            raise Interrupted(requested() or signal.SIGINT) from err
        print(f"error: {err}", file=sys.stderr)
        return 2


def _interrupted(err: KeyboardInterrupt | None) -> int:
    """Report an interrupt; the exit code is ``128 + signum`` (130 SIGINT, 143 SIGTERM)."""
    print("interrupted", file=sys.stderr)
    signum = err.signum if isinstance(err, Interrupted) else requested()
    return 128 + int(signum if signum is not None else signal.SIGINT)


if __name__ == "__main__":
    sys.exit(main())
