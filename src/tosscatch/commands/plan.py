"""``tosscatch plan FILE``: plan a catch from a JSON problem and print the plan as JSON.

The format is documented in ``docs/plan_format.md``. Exit codes: 0 a verified plan, 1 a
valid problem without a plan (the ``status`` says why), 2 an input error (one line on stderr
naming the JSON field, e.g. ``error: tool.R: must be orthonormal ...``).

With an empty numba cache the first plan does not wait for a compile: the planner's kernels
run interpreted while a child process compiles them, and that child is left running after
the plan is printed, to fill the cache for the next run
(:class:`tosscatch._warmup.BackgroundCompile` with ``interpreted`` and ``detach``).

Every number has a physical range (:data:`LIMITS`, the table of ``docs/plan_format.md``), so
that a problem the planner accepts is one it can solve in bounded time: a value outside it,
an integer too large for a float, a file over :data:`MAX_INPUT_BYTES` or JSON nested too
deeply is an input error.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

HELP = "plan a catch trajectory from a JSON problem (file or - for stdin)"

_TOP_KEYS = (
    "tool", "dough", "alpha", "beta", "l_h", "gravity", "workspace", "t_min", "t_max", "mode",
)  # fmt: skip
_REQUIRED = ("tool", "dough", "alpha", "l_h", "gravity")  # beta: 1 - alpha by default
_TOOL_KEYS = ("p", "v", "a", "R", "omega", "omega_dot")
_DOUGH_KEYS = ("p", "v", "R", "omega", "radius", "thickness", "mass")
_WORKSPACE_KEYS = ("center", "radius")

#: Largest accepted problem file [bytes]; a catch problem is under a kilobyte.
MAX_INPUT_BYTES = 2**20
#: Most samples ``--samples`` prints (about 1.3 kB of JSON each).
MAX_SAMPLES = 10_000
#: Valid ranges ``(lo, hi, unit)`` of the numbers of a problem, by field: positions and
#: speeds of a robot's workspace, a disc between a coin and a table top.
LIMITS: dict[str, tuple[float, float, str]] = {
    "tool.p": (-1e3, 1e3, "m"),
    "tool.v": (-1e3, 1e3, "m/s"),
    "tool.a": (-1e4, 1e4, "m/s^2"),
    "tool.omega": (-1e3, 1e3, "rad/s"),
    "tool.omega_dot": (-1e5, 1e5, "rad/s^2"),
    "dough.p": (-1e3, 1e3, "m"),
    "dough.v": (-1e3, 1e3, "m/s"),
    "dough.omega": (-1e3, 1e3, "rad/s"),
    "dough.radius": (1e-3, 10.0, "m"),
    "dough.thickness": (1e-4, 1.0, "m"),
    "dough.mass": (1e-4, 1e3, "kg"),
    "l_h": (0.0, 10.0, "m"),
    "gravity": (0.0, 100.0, "m/s^2"),
    "workspace.center": (-1e3, 1e3, "m"),
    "workspace.radius": (1e-3, 1e3, "m"),
    "t_min": (1e-6, 60.0, "s"),
    "t_max": (1e-6, 60.0, "s"),
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", metavar="FILE", help="catch problem as JSON, or - for stdin")
    parser.add_argument(
        "--samples",
        type=int,
        default=0,
        metavar="N",
        help=f"also print N samples (2 <= N <= {MAX_SAMPLES}) of the planned tool motion "
        "(default: none)",
    )
    parser.add_argument(
        "--indent", type=int, default=2, help="JSON indentation, 0 to 16 (default 2)"
    )


def _error(field: str, message: str) -> Exception:
    from tosscatch.errors import PlanningError

    return PlanningError(field, message)


def _read(path: str) -> Any:
    from tosscatch.errors import InputError
    from tosscatch.io.text import read_utf8, read_utf8_file

    name, field = repr(path), "FILE"
    if path != "-":
        text = read_utf8_file(path, limit=MAX_INPUT_BYTES, name=name, field=field, error=InputError)
    else:
        stdin = getattr(sys.stdin, "buffer", None)  # a text stream when replaced
        read = (
            stdin.read
            if stdin is not None
            else lambda n: sys.stdin.read(n).encode("utf-8", "surrogatepass")
        )
        text = read_utf8(read, limit=MAX_INPUT_BYTES, name=name, field=field, error=InputError)
    try:
        return json.loads(text)
    except json.JSONDecodeError as err:
        raise InputError(
            "FILE", f"invalid JSON at line {err.lineno} column {err.colno}: {err.msg}"
        ) from err
    except RecursionError as err:
        raise InputError("FILE", "JSON nested too deeply to be a catch problem") from err
    except ValueError as err:  # an integer beyond Python's 4300-digit conversion limit
        raise InputError("FILE", f"invalid JSON: {err}") from err


def _object(data: Any, field: str, keys: tuple[str, ...], required: tuple[str, ...]) -> dict:
    if not isinstance(data, dict):
        raise _error(field or "problem", f"must be a JSON object, got {type(data).__name__}")
    prefix = f"{field}." if field else ""
    for key in data:
        if key not in keys:
            raise _error(f"{prefix}{key}", f"unknown key; valid keys: {', '.join(keys)}")
    for key in required:
        if key not in data:
            raise _error(f"{prefix}{key}", "is required")
    return data


def _numeric(x: Any, field: str) -> Any:
    """Reject strings, booleans and nulls anywhere in a (nested) list of numbers."""
    if isinstance(x, list):
        for i, item in enumerate(x):
            _numeric(item, f"{field}[{i}]")
        return x
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise _error(field, f"must be a number, got {_short(x)}")
    try:
        value = float(x)
    except OverflowError as err:
        raise _error(field, "is too large for a float") from err
    if not math.isfinite(value):
        raise _error(field, "must be finite")
    return value


def _short(x: Any) -> str:
    text = json.dumps(x)
    return text if len(text) <= 60 else text[:57] + "..."


def _in_limits(value: Any, field: str) -> Any:
    """``value`` (a number or an array), every entry inside ``LIMITS[field]``."""
    import numpy as np

    lo, hi, unit = LIMITS[field]
    arr = np.asarray(value, dtype=float)
    if arr.size and not (float(arr.min()) >= lo and float(arr.max()) <= hi):
        bad = float(arr.ravel()[np.argmax((arr.ravel() < lo) | (arr.ravel() > hi))])
        what = "must be" if arr.ndim == 0 else "entries must be"
        raise _error(field, f"{what} in [{lo:g}, {hi:g}] {unit}, got {bad:g}")
    return value


def _vector(data: dict, key: str, field: str) -> Any:
    from tosscatch._validate import vector
    from tosscatch.errors import PlanningError

    return _in_limits(vector(_numeric(data[key], field), 3, field, PlanningError), field)


def _rotation(data: dict, key: str, field: str) -> Any:
    from tosscatch._validate import matrix, rotation
    from tosscatch.errors import PlanningError

    value = _numeric(data[key], field)
    matrix(value, (3, 3), field, PlanningError)
    return rotation(value, field, PlanningError)


def _number(data: dict, key: str, field: str) -> float:
    if isinstance(data[key], list):
        raise _error(field, f"must be a number, got {_short(data[key])}")
    value = float(_numeric(data[key], field))
    return float(_in_limits(value, field)) if field in LIMITS else value


def build_problem(data: Any) -> Any:
    """A :class:`~tosscatch.planning.CatchProblem` from the decoded JSON (docs/plan_format.md).

    Raises:
        PlanningError: naming the JSON field path of the first bad value.
    """
    from tosscatch._validate import nonnegative, positive
    from tosscatch.bodies import Dough, DoughState
    from tosscatch.errors import PlanningError
    from tosscatch.planning import CatchProblem, FlightPrediction, ToolState, Workspace

    top = _object(data, "", _TOP_KEYS, _REQUIRED)
    tool_d = _object(top["tool"], "tool", _TOOL_KEYS, _TOOL_KEYS)
    tool = ToolState(
        _vector(tool_d, "p", "tool.p"),
        _vector(tool_d, "v", "tool.v"),
        _vector(tool_d, "a", "tool.a"),
        _rotation(tool_d, "R", "tool.R"),
        _vector(tool_d, "omega", "tool.omega"),
        _vector(tool_d, "omega_dot", "tool.omega_dot"),
    )
    dough_d = _object(top["dough"], "dough", _DOUGH_KEYS, _DOUGH_KEYS)
    mass = positive(_number(dough_d, "mass", "dough.mass"), "dough.mass", PlanningError)
    radius = positive(_number(dough_d, "radius", "dough.radius"), "dough.radius", PlanningError)
    thickness = positive(
        _number(dough_d, "thickness", "dough.thickness"), "dough.thickness", PlanningError
    )
    state = DoughState(
        _vector(dough_d, "p", "dough.p"),
        _vector(dough_d, "v", "dough.v"),
        _rotation(dough_d, "R", "dough.R"),
        _vector(dough_d, "omega", "dough.omega"),
    )
    gravity = nonnegative(_number(top, "gravity", "gravity"), "gravity", PlanningError)
    flight = FlightPrediction.from_dough(Dough(mass, radius, thickness), state, gravity)
    workspace = None
    if top.get("workspace") is not None:
        ws = _object(top["workspace"], "workspace", _WORKSPACE_KEYS, _WORKSPACE_KEYS)
        workspace = Workspace(
            _vector(ws, "center", "workspace.center"),
            _number(ws, "radius", "workspace.radius"),
        )
    mode = top.get("mode", "stop")
    if mode not in ("stop", "matched"):
        raise PlanningError("mode", f"must be 'stop' or 'matched', got {_short(mode)}")
    return CatchProblem(
        tool,
        flight,
        _number(top, "alpha", "alpha"),
        _number(top, "beta", "beta") if top.get("beta") is not None else None,
        _number(top, "l_h", "l_h"),
        workspace,
        t_min=_number(top, "t_min", "t_min") if "t_min" in top else CatchProblem.t_min,
        t_max=_number(top, "t_max", "t_max") if "t_max" in top else CatchProblem.t_max,
        mode=mode,
    )


def run(args: argparse.Namespace) -> int:
    from tosscatch._warmup import BackgroundCompile
    from tosscatch.errors import InputError
    from tosscatch.planning import plan_catch

    if args.samples != 0 and not 2 <= args.samples <= MAX_SAMPLES:
        raise InputError("--samples", f"must be 0 or in [2, {MAX_SAMPLES}], got {args.samples}")
    if not 0 <= args.indent <= 16:
        raise InputError("--indent", f"must be in [0, 16], got {args.indent}")
    problem = build_problem(_read(args.file))
    # an empty numba cache: the planner runs interpreted (a plan in ~0.1 s, not a 17 s
    # compile) while a child compiles its kernels, left running to fill the cache
    with BackgroundCompile(interpreted=True, detach=True):
        plan = plan_catch(problem)
        out = _output(plan, args.samples)
    sys.stdout.write(json.dumps(out, indent=args.indent) + "\n")
    return 0 if plan.ok else 1


def _output(plan: Any, samples: int) -> dict[str, Any]:
    """The plan as JSON data, with ``samples`` samples of the tool motion when it is ok."""
    import numpy as np

    out: dict[str, Any] = plan.to_dict()
    if samples and plan.ok:
        s = plan.sample_many(np.linspace(0.0, plan.t_f, samples))
        out["samples"] = [
            {
                "t": float(s.t[i]),
                "p": s.p_world[i].tolist(),
                "R": s.R_world_tool[i].tolist(),
                "V_body": s.V_body[i].tolist(),
                "dV_body": s.dV_body[i].tolist(),
            }
            for i in range(len(s.t))
        ]
    return out
