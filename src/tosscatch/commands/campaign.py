"""``tosscatch campaign SPEC.toml``: a Monte Carlo campaign of a scenario on Dask.

Runs every run of the spec (:mod:`tosscatch.campaigns.spec`) on a local cluster, one
process per core (``--workers N``), or on an existing Dask cluster (``--scheduler
tcp://host:port``), and writes the campaign folder ``--out`` (default
``runs/campaigns/<spec name>``): ``runs.parquet`` (one row per run), ``summary.json``
(success rate with its 95 % Wilson interval, counts per status and per catch outcome, the
parameters most associated with failure and with each failing outcome), ``spec.json`` and
``figures/success_vs_<parameter>.png``.
Progress (runs done, rate, time left) and the dashboard's address go to stderr.

``--resume`` continues a campaign that was interrupted or killed and runs only the missing
rows. ``--print-run I`` prints run ``I``'s configuration as a TOML file (nothing is run)
and the ``tosscatch pizza`` command that reproduces that row alone.

Exit codes: 0 when every run is recorded and none raised, 1 when some rows have status
``error`` (their messages are in the table), 2 on bad input (the spec, ``--out``, an
unreachable scheduler), 130/143 when interrupted (the finished rows are kept for
``--resume``).
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import signal
import sys
from collections.abc import Mapping
from pathlib import Path
from types import FrameType
from typing import Any

HELP = "a Monte Carlo campaign of the pizza scenario on Dask (local cores or a cluster)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from tosscatch.campaigns.engine import CONNECT_TIMEOUT_S

    parser.add_argument("spec", metavar="SPEC.toml", help="the campaign spec")
    parser.add_argument(
        "--out", metavar="DIR", help="campaign folder (default: runs/campaigns/<spec name>)"
    )
    where = parser.add_mutually_exclusive_group()
    where.add_argument(
        "--workers", type=int, metavar="N", help="local worker processes (default: one per core)"
    )
    where.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="an existing Dask scheduler, tcp://host:port (see `dask scheduler`, `dask worker`)",
    )
    parser.add_argument(
        "--resume", action="store_true", help="continue an interrupted campaign at --out"
    )
    parser.add_argument(
        "--print-run",
        type=int,
        metavar="I",
        help="print run I's configuration (TOML) and the command reproducing it; run nothing",
    )
    parser.add_argument(
        "--connect-timeout",
        type=float,
        default=CONNECT_TIMEOUT_S,
        metavar="S",
        help=f"seconds to reach --scheduler (default: {CONNECT_TIMEOUT_S:g})",
    )


def _duration(seconds: float | None) -> str:
    if seconds is None:
        return "?"
    s = round(seconds)
    return f"{s // 3600}h{s % 3600 // 60:02d}m" if s >= 3600 else f"{s // 60}m{s % 60:02d}s"


def print_run(spec_path: str, index: int) -> int:
    """Print run ``index``'s TOML configuration and its reproducing command (stdout)."""
    from tosscatch.campaigns.spec import load_spec, run_tasks, to_toml

    spec = load_spec(spec_path)
    task = run_tasks(spec, [index])[0]
    data = dict(task.overrides)
    data["seed"] = task.seed
    header = [
        f"Run {index} of the campaign {spec_path} (seed {spec.seed}, {spec.runs} runs).",
        "Save this as run.toml and reproduce the row alone with",
        f"    tosscatch {spec.scenario} --config run.toml --seed {task.seed}",
        "",
        "sampled: " + ", ".join(f"{k} = {v!r}" for k, v in task.values.items()),
    ]
    sys.stdout.write(to_toml(data, header))
    return 0


def _figures(folder: Path, summary: Mapping[str, Any]) -> list[str]:
    from tosscatch.viz.campaign_figures import figure_name, success_rate_figure

    success = summary["success"]
    overall = None
    if success["rate"] is not None:
        overall = (success["rate"], *success["ci95_wilson"])
    names = []
    for key, bins in summary["success_by_parameter"].items():
        if bins:
            name = figure_name(key)
            success_rate_figure(folder / name, key, bins, overall=overall)
            names.append(name)
    return names


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised from the progress callback so that the finished rows are written."""


class _Stop:
    """SIGINT/SIGTERM handler: the first signal asks the campaign to stop at its next
    finished run (raised from the progress callback, in the engine's own loop, where the
    rows are flushed and the cluster closed in order; an exception raised by the handler
    itself could land inside Dask's shutdown and leave it waiting); a second one stops now.
    """

    def __init__(self) -> None:
        self.signum: int | None = None

    def __call__(self, signum: int, frame: FrameType | None) -> None:
        if self.signum is not None:
            raise _Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()
        self.signum = signum
        print("campaign: stopping at the next finished run (again to stop now)", file=sys.stderr)

    def check(self) -> None:
        if self.signum is not None:
            raise _Terminated() if self.signum == signal.SIGTERM else KeyboardInterrupt()


def run(args: argparse.Namespace) -> int:
    from tosscatch.campaigns.engine import CampaignProgress, run_campaign
    from tosscatch.campaigns.spec import load_spec
    from tosscatch.cli_progress import Progress

    if args.print_run is not None:
        return print_run(args.spec, args.print_run)
    if not getattr(args, "verbose", False):
        import distributed  # noqa: F401  (it sets its loggers' levels when imported)

        # Dask's INFO lines (the scheduler and workers starting and stopping) are noise here
        logging.getLogger("distributed").setLevel(logging.WARNING)
    spec = load_spec(args.spec)
    out = args.out or str(Path("runs") / "campaigns" / Path(args.spec).stem)
    stop = _Stop()
    previous = {sig: signal.signal(sig, stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        # the progress line starts once the cluster is up: bad input stays one line
        with contextlib.ExitStack() as stack:
            bars: list[Progress] = []

            def progress(p: CampaignProgress) -> None:
                stop.check()
                if not bars:
                    where = args.scheduler or f"local cluster, {p.workers} worker processes"
                    print(f"campaign: {where}", file=sys.stderr)
                    if p.dashboard:
                        print(f"campaign: dashboard {p.dashboard}", file=sys.stderr)
                    if p.done:
                        print(
                            f"campaign: resuming, {p.done} of {p.total} rows recorded",
                            file=sys.stderr,
                        )
                    bars.append(stack.enter_context(Progress("campaign", total=float(p.total))))
                bars[0].update(
                    float(p.done),
                    f"{p.done}/{p.total} runs, {p.rate:.2f} runs/s, {_duration(p.eta_s)} left",
                )

            result = run_campaign(
                spec,
                out,
                workers=args.workers,
                scheduler=args.scheduler,
                resume=args.resume,
                progress=progress,
                figures=_figures,
                connect_timeout=args.connect_timeout,
            )
    except KeyboardInterrupt as err:
        code = 143 if isinstance(err, _Terminated) else 130
        print(
            "campaign interrupted; finished rows are kept: continue with "
            f"`tosscatch campaign {args.spec} --out {out} --resume`",
            file=sys.stderr,
        )
        return code
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    _print_summary(result.summary, result.path)
    return 1 if result.errors else 0


def _print_association(label: str, a: Mapping[str, Any]) -> None:
    if a["effect"] is None:
        return
    print(
        f"{label:<24} {a['parameter']}: {a['measure']} {a['effect']:+.2f}, "
        f"p = {a['p_value']:.2g} (Holm {a.get('p_value_holm', 1.0):.2g}), {a['direction']}"
    )


def _print_summary(summary: Mapping[str, Any], path: Path) -> None:
    """The campaign's headline numbers (stdout)."""
    s = summary["success"]
    lo, hi = s["ci95_wilson"]
    rate = "-" if s["rate"] is None else f"{100 * s['rate']:.1f} %"
    print(
        f"{'success rate':<24} {rate} ({s['successes']} of {s['finished']} finished runs), "
        f"95 % Wilson interval [{100 * lo:.1f}, {100 * hi:.1f}] %"
    )
    print(f"{'runs per status':<24} " + ", ".join(f"{k} {v}" for k, v in summary["counts"].items()))
    by_outcome = summary["counts_by_outcome"]
    print(f"{'runs per outcome':<24} " + ", ".join(f"{k} {v}" for k, v in by_outcome.items()))
    for a in summary["failure_association"][:5]:
        _print_association("failure association", a)
    for outcome, family in summary["failure_association_by_outcome"].items():
        for a in family[:2]:
            _print_association(f"{outcome} association", a)
    if summary.get("first_error"):
        print(f"{'first error':<24} {summary['first_error']}")
    session = summary["session"]
    print(
        f"{'this session':<24} {session['ran']} runs in {session['wall_s']:.1f} s on "
        f"{session['workers']} workers ({session['resumed_rows']} rows from before)"
    )
    print(f"{'campaign folder':<24} {path}")
