"""The per-arm table: what each catalogue arm can toss, and what happens when it does.

For each arm (default: every name of ``tosscatch.robots.robot_names()``) this script

1. runs ``tosscatch toss --map --robot NAME`` on a coarse grid (``--heights``,
   ``--revolutions``) and reads the map's ``map.csv``;
2. picks the feasible cell nearest to the paper's target (h_d = 0.5 m, n_d = 5), by the
   distance ``hypot(ln(h_d / 0.5), ln(n_d / 5))`` (the grid spans decades, so a ratio is
   what "near" means; cells with n_d = 0 have no spin and are skipped; ties go to the higher
   toss, then the more revolutions);
3. runs ``tosscatch pizza --robot NAME`` with ``[toss] h_d, n_d`` of that cell and every
   other parameter at its default (the default camera and release noise, seed 0; an arm's
   own defaults where its catalogue entry states them, ``CatalogueArm.scenario``: Talos'
   landing);
4. prints one Markdown row per arm, every number read from that run's ``summary.json``.

Run it from the repository (about 5.5 minutes for the four arms on a loaded 2-core machine;
the run folders stay under ``--out``)::

    .venv/bin/python examples/arm_table.py [--arms panda,ur5] [--out runs/arm_table]

It needs the ``robots`` extra (``pip install 'tosscatch[robots]'``) for the URDF arms.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import io
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from tosscatch.cli import main as tosscatch
from tosscatch.robots import robot_names
from tosscatch.scenarios.pizza.planned_toss import PAPER_TARGET

#: The default map grid [m] x [-]: it holds every catalogue arm's feasible cells found so far
#: (Panda 0.05 m / 0.05 rev, UR5 0.1 m / 0.1 rev, Talos 0.02 m / 0.02 rev, RoDyMan
#: 0.02 m / 1 rev and 0.05 m / 0.2 rev) and the paper's target.
HEIGHTS = (0.01, 0.02, 0.05, 0.1, 0.2, 0.5)
REVOLUTIONS = (0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 1.5, 2.0, 5.0)

#: The phase a headline status names (``scenarios.pizza.statuses``): where the run first
#: left its model's assumptions.
PHASE_OF_HEADLINE = {
    "caught": "none",
    "toss_failed": "toss",
    "no_catch": "flight (no catch time)",
    "unreachable": "flight (no reachable catch)",
    "timeout": "flight",
    "non_finite": "flight/catch (non-finite state)",
    "missed": "catch at t_f",
    "collided": "approach (hand in the dough's path)",
    "limits_exceeded": "release to contact (joint limits)",
    "impact_unresolved": "contact (impact)",
    "not_held": "absorb",
}


def first_failed_phase(status: str) -> str:
    """The phase a headline status names (``toss_*``: the toss)."""
    if status.startswith("toss_"):
        return "toss"
    return PHASE_OF_HEADLINE.get(status, status)


def nearest_feasible(cells: Sequence[dict[str, Any]]) -> tuple[float, float] | None:
    """The feasible ``(h_d, n_d)`` nearest to the paper's target (module docstring), or None."""
    h_p, n_p = PAPER_TARGET
    best: tuple[float, float, float] | None = None
    for c in cells:
        h, n = float(c["h_d"]), float(c["n_d"])
        if not c["feasible"] or n <= 0.0:
            continue
        key = (math.hypot(math.log(h / h_p), math.log(n / n_p)), -h, -n)
        if best is None or key < best:
            best = key
    return None if best is None else (-best[1], -best[2])


def read_map(folder: Path) -> list[dict[str, Any]]:
    """The cells of a ``tosscatch toss --map`` folder's ``map.csv``."""
    with (folder / "map.csv").open() as f:
        rows = list(csv.DictReader(f))
    return [
        {"h_d": float(r["h_d"]), "n_d": float(r["n_d"]), "feasible": r["feasible"] == "True"}
        for r in rows
    ]


def _quiet(argv: list[str], log: Path) -> int:
    """``tosscatch ARGV`` with its output in ``log``."""
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer), contextlib.redirect_stderr(buffer):
        code = tosscatch(argv)
    log.write_text(buffer.getvalue())
    return code


def arm_runs(
    name: str, out: Path, heights: Sequence[float], revolutions: Sequence[float]
) -> tuple[tuple[float, float] | None, Path | None]:
    """Map the arm, then run the pizza at its chosen target; (target, run folder)."""
    grid = ["--heights", ",".join(map(str, heights)), "--revolutions"]
    grid.append(",".join(map(str, revolutions)))
    map_dir = out / f"{name}_map"
    code = _quiet(
        ["toss", "--map", "--robot", name, *grid, "--out", str(map_dir)], out / f"{name}_map.log"
    )
    if code != 0:
        raise SystemExit(f"error: {name}: tosscatch toss --map exited {code} (see its log)")
    target = nearest_feasible(read_map(map_dir))
    if target is None:
        return None, None
    config = out / f"{name}.toml"
    config.write_text(f"[toss]\nh_d = {target[0]!r}\nn_d = {target[1]!r}\n")
    run_dir = out / f"{name}_pizza"
    argv = ["pizza", "--robot", name, "--config", str(config), "--out", str(run_dir)]
    code = _quiet([*argv, "--no-animation"], out / f"{name}_pizza.log")
    if code not in (0, 1):  # 1: a run that ended with a failure status, still a row
        raise SystemExit(f"error: {name}: tosscatch pizza exited {code} (see its log)")
    return target, run_dir


def table_row(name: str, target: tuple[float, float] | None, summary: dict[str, Any] | None):
    """The table's values for one arm, from its run's ``summary.json`` (None: no target)."""
    if target is None or summary is None:
        return {"arm": name, "target": None}
    toss, catch = summary["toss"], summary.get("catch") or {}
    peak = toss["limit_usage"]["peak"]
    catch_peak = (catch.get("limit_usage") or {}).get("peak")
    return {
        "arm": name,
        "target": target,
        "toss_status": toss["status"],
        "mu_required": toss["mu_required"],
        "toss_usage": (peak["position"], peak["velocity"], peak["torque"]),
        "toss_duration": toss["duration"]["executed"],
        "catch_status": catch.get("status"),
        "position_error_m": catch.get("position_error_m"),
        "z_axis_angle_deg": catch.get("z_axis_angle_deg"),
        "catch_usage": None
        if catch_peak is None
        else (catch_peak["position"], catch_peak["velocity"], catch_peak["torque"]),
        "clearance_m": catch.get("min_clearance_before_contact"),
        "outcome": catch.get("outcome"),
        "absorb": (catch.get("absorb") or {}).get("status"),
        "headline": summary["status"],
        "first_failed_phase": first_failed_phase(summary["status"]),
    }


HEADER = (
    "| arm | target (h_d, n_d) | toss status | mu_required | toss peak usage (pos / vel / "
    "torque) | toss duration | catch at t_f | catch usage, release to contact (pos / vel / "
    "torque) | hand clearance before contact | outcome (absorb) | headline | first failed "
    "phase |"
)


def _usage(u: tuple[float, float, float] | None) -> str:
    return "-" if u is None else " / ".join(f"{x:.2f}" for x in u)


def _clearance(c: float | None) -> str:
    """The executed hand clearance below the true dough before contact [mm] (- if none)."""
    return "-" if c is None else f"{1e3 * c:.2f} mm"


def markdown_line(row: dict[str, Any]) -> str:
    """One Markdown row of :func:`table_row`'s values."""
    if row["target"] is None:
        return f"| `{row['arm']}` | no feasible cell on the grid |" + " - |" * 10
    h, n = row["target"]
    catch = "-"
    if row["catch_status"] is not None:
        err_mm, err_deg = 1e3 * row["position_error_m"], row["z_axis_angle_deg"]
        catch = f"{row['catch_status']} ({err_mm:.2f} mm, {err_deg:.2f} deg)"
    cells = [
        f"`{row['arm']}`",
        f"{h:g} m, {n:g} rev",
        f"`{row['toss_status']}`",
        f"{row['mu_required']:.3f}",
        _usage(row["toss_usage"]),
        f"{row['toss_duration']:.3f} s",
        catch,
        _usage(row["catch_usage"]),
        _clearance(row.get("clearance_m")),
        f"`{row['outcome']}` ({row['absorb'] or '-'})" if row["outcome"] else "-",
        f"`{row['headline']}`",
        row["first_failed_phase"],
    ]
    return "| " + " | ".join(cells) + " |"


def arm_table(
    names: Sequence[str], out: Path, heights: Sequence[float], revolutions: Sequence[float]
) -> list[dict[str, Any]]:
    """Map, choose, run and read back every arm of ``names``; one row each."""
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for name in names:
        print(
            f"{name}: mapping {len(heights) * len(revolutions)} cells, then the run",
            file=sys.stderr,
        )
        target, run_dir = arm_runs(name, out, heights, revolutions)
        summary = None if run_dir is None else json.loads((run_dir / "summary.json").read_text())
        rows.append(table_row(name, target, summary))
    return rows


def _floats(text: str) -> tuple[float, ...]:
    return tuple(float(x) for x in text.split(","))


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arms", default=",".join(robot_names()))
    parser.add_argument("--heights", type=_floats, default=HEIGHTS)
    parser.add_argument("--revolutions", type=_floats, default=REVOLUTIONS)
    parser.add_argument("--out", type=Path, default=Path("runs/arm_table"))
    args = parser.parse_args(argv)
    rows = arm_table(args.arms.split(","), args.out, args.heights, args.revolutions)
    print(HEADER)
    print("|" + " --- |" * (HEADER.count("|") - 1))
    for row in rows:
        print(markdown_line(row))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
