"""The command line under hostile and careless input: every case ends as the README says.

Each case asserts the documented exit code (0 success, 1 a failed run, 2 misuse, 130/143
interrupted), no traceback, a misuse reported as one line ``error: <field>: <what>`` naming
the field the user wrote, no user file removed and no partial folder left. The commands run
in-process (``tosscatch.cli.main``) except where a real signal must reach a real process.
"""

from __future__ import annotations

import copy
import dataclasses
import io
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tosscatch.cli import main
from tosscatch.io import write_run
from tosscatch.scenarios.pizza import PizzaConfig

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "catch_problem.json"
FUZZ = settings(
    max_examples=150,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)


def _cli(capsys: pytest.CaptureFixture[str], *argv: str, stdin: bytes | None = None) -> Any:
    """``main(argv)`` in-process; returns (exit code, stdout, stderr)."""
    with pytest.MonkeyPatch.context() as mp:
        if stdin is not None:
            mp.setattr("sys.stdin", io.TextIOWrapper(io.BytesIO(stdin), encoding="utf-8"))
        code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _misuse(code: int, err: str) -> str:
    """Assert a misuse report (exit 2, one line, no traceback); return the field it names."""
    assert "Traceback" not in err, err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    field, _, what = lines[0][len("error: ") :].partition(": ")
    assert field and what, err
    return field


def _tree(root: Path) -> dict[str, bytes | None]:
    """Every path below ``root`` with its content (None for folders)."""
    return {
        str(p.relative_to(root)): (p.read_bytes() if p.is_file() else None)
        for p in sorted(root.rglob("*"))
    }


def _partials(folder: Path) -> list[str]:
    return [p.name for p in folder.iterdir() if ".partial-" in p.name or ".old-" in p.name]


# -- run folders ------------------------------------------------------------------------------


@pytest.mark.parametrize("command", ["pizza", "toss", "paddle"])
def test_a_folder_of_user_files_is_refused_and_kept(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str
) -> None:
    out = tmp_path / "d"
    out.mkdir()
    (out / "thesis.txt").write_text("four years of work")
    before = _tree(tmp_path)
    code, _, err = _cli(capsys, command, "--out", str(out), "--no-animation")
    assert _misuse(code, err) == "--out"
    assert f"{out} is not a tosscatch run folder" in err
    assert _tree(tmp_path) == before


def test_a_run_folder_with_a_user_file_added_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = write_run(tmp_path / "run", scenario="toss", summary={}, trajectories={}, animation=False)
    (out / "notes.md").write_text("my notes on this run")
    before = _tree(tmp_path)
    code, _, err = _cli(capsys, "toss", "--out", str(out), "--no-animation")
    assert _misuse(code, err) == "--out" and "is not a tosscatch run folder" in err
    assert _tree(tmp_path) == before


@pytest.mark.parametrize("where", [".", "", "..", "/", "~", "~/"])
def test_the_current_directory_its_ancestors_root_and_home_are_never_replaced(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], where: str
) -> None:
    home = tmp_path / "home"
    cwd = home / "work"
    cwd.mkdir(parents=True)
    (cwd / "paper.tex").write_text("draft")
    monkeypatch.setenv("HOME", str(home))
    monkeypatch.chdir(cwd)
    before = _tree(tmp_path)
    code, _, err = _cli(capsys, "toss", "--out", where, "--no-animation")
    assert _misuse(code, err) == "--out"
    assert _tree(tmp_path) == before


@pytest.mark.parametrize(
    "where",
    ["/proc/x", "/sys/x", "/proc/self", "TMP/" + "a" * 300, "TMP/" + "b" * 256 + "/run", "FILE"],
)
def test_an_output_path_that_cannot_be_written_is_refused_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], where: str
) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    where = where.replace("TMP", str(tmp_path)).replace("FILE", str(blocker / "run"))
    start = time.perf_counter()
    code, _, err = _cli(capsys, "pizza", "--out", where, "--no-animation")
    assert _misuse(code, err) == "--out"
    assert time.perf_counter() - start < 5.0  # refused before the run (which takes longer)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_an_empty_folder_and_an_earlier_run_are_replaced_and_leftovers_cleaned(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    out.mkdir()
    stale = tmp_path / ".run.partial-999999999-abcdefgh"  # of a killed process
    stale.mkdir()
    (stale / "trajectories.npz").write_bytes(b"half written")
    cfg = tmp_path / "short.toml"
    cfg.write_text("[toss]\nmax_duration = 0.01\n")  # not released: a short failed run
    code, _, err = _cli(capsys, "toss", "--config", str(cfg), "--out", str(out), "--no-animation")
    assert code == 1 and "Traceback" not in err
    first = json.loads((out / "summary.json").read_text())
    assert first["status"] == "not_released" and first["package"] == "tosscatch"
    code, _, _ = _cli(capsys, "toss", "--config", str(cfg), "--out", str(out), "--no-animation")
    assert code == 1
    assert json.loads((out / "summary.json").read_text())["created_utc"] >= first["created_utc"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run", "short.toml"]


# -- exit codes -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("command", "text", "status"),
    [
        ("toss", "q0 = [0, 0, 0, 0, 0, 0, 0]\n", "arm_singular"),
        ("toss", "[toss]\nmax_duration = 0.01\n", "not_released"),
        ("toss", "[toss]\nK_d = " + str([[9000.0 * (i == j) for j in range(6)] for i in range(6)])
         + "\n", "non_finite"),
        ("pizza", "q0 = [0, 0, 0, 0, 0, 0, 0]\n", "toss_failed"),
    ],
)  # fmt: skip
def test_a_run_that_ends_with_a_failure_status_exits_1(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str, text: str, status: str
) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text(text)
    out = tmp_path / "run"
    code, _, err = _cli(capsys, command, "--config", str(cfg), "--out", str(out), "--no-animation")
    assert code == 1, err
    assert "Traceback" not in err and status in err
    assert json.loads((out / "summary.json").read_text())["status"] == status


# -- configuration files ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ("[camera]\nsigma_radius = 10\n", "camera.sigma_radius"),
        ("gravity = 1e308\n", "gravity"),
        ("[dough]\nmass = 1e308\n", "dough.mass"),
        ("[dough]\nradius = 1000\n", "dough.radius"),
        ("[dough]\nradius = 1e-300\n", "dough.radius"),
        ("[dough]\nradius = 0.012\n", "dough.radius"),  # then sigma_radius > radius / 10
        ("[dough]\nthickness = 0.09\nradius = 0.05\n", "dough.thickness"),
        ("[catch]\nmax_flight_time = 1e-9\n", "catch.max_flight_time"),
        ("[fingers]\nmu = 1e-300\n", "fingers.mu"),
        ("[fingers]\ntorsional_friction = 1e-300\n", "fingers.torsional_friction"),
        ("[toss]\nmax_duration = 1e308\n", "toss.max_duration"),
        ("[toss]\nmax_duration = 1e308\nrelease_tolerance = 1e-300\n", "toss.release_tolerance"),
        ("[catch]\ncontrol_rate = 1e9\n", "catch.control_rate"),
        ("[catch]\ncontrol_rate = 100000\n", "catch.control_rate"),
        ("[catch]\nmax_flight_time = 10\ncontrol_rate = 20000\n", "catch.max_flight_time"),
        ("[toss]\ncontrol_rate = 1e9\n", "toss.control_rate"),
        ("[toss]\nsubsteps = 1000000000\n", "toss.substeps"),
        ("[toss]\nsubsteps = 500\n", "toss.substeps"),  # 500 x 500 ticks > the step budget
        ("[fingers]\ncount = 1000000\n", "fingers.count"),
        ("gravity = 1" + "0" * 400 + "\n", "gravity"),
        ("gravity = 1" + "0" * 4400 + "\n", "--config"),
        ("seed = -1\n", "seed"),
        ("q0 = [0, 0, 0, 0, 0, 0, 1e300]\n", "q0[6]"),
        ("a = " + "[" * 5000 + "]" * 5000 + "\n", "--config"),
        ("[catch\n", "--config"),
        ("[catch]\nk_q = 3\n", "catch.k_q"),
    ],
)
def test_a_bad_pizza_configuration_names_the_key_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, field: str
) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text(text)
    out = tmp_path / "run"
    start = time.perf_counter()
    code, _, err = _cli(capsys, "pizza", "--config", str(cfg), "--out", str(out))
    assert _misuse(code, err) == field
    assert time.perf_counter() - start < 5.0
    assert not out.exists()


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ("[experiment]\ntrials = 1000\nsubsteps = 1000\n", "experiment.trials"),
        ("[experiment]\nsubsteps = 1000\ncontrol_period = 1e-5\n", "experiment.control_period"),
        ("[optimisation]\nmax_iter = 100000000\n", "optimisation.max_iter"),
        ("[flexibility]\nfig5_gamma_g = " + str([0.5] * 1000) + "\n", "flexibility.fig5_gamma_g"),
        ("[task]\nt_f = 1.0\ndt = 1e-5\n", "task.dt"),
        ("[flexibility]\nv0_search = [0.5, 8.0, 1e-9]\n", "flexibility.v0_search"),
    ],
)
def test_a_bad_paddle_configuration_names_the_key_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, field: str
) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text(text)
    out = tmp_path / "run"
    code, _, err = _cli(capsys, "paddle", "--config", str(cfg), "--out", str(out))
    assert _misuse(code, err) == field
    assert not out.exists()


@pytest.mark.parametrize(
    ("blob", "needle"),
    [
        (b"\xff\xfe[toss]\nh_d = 0.5\n", "not UTF-8"),
        (b"[toss]\nh_d = 0.5 # caf\xe9\n", "not UTF-8"),
        (b"x = 1\n" * 200_000, "larger than"),
        (b"\x00\x01\x02", "not valid TOML"),
    ],
)
def test_a_configuration_file_that_is_not_text_is_a_clean_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], blob: bytes, needle: str
) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_bytes(blob)
    code, _, err = _cli(capsys, "toss", "--config", str(cfg), "--out", str(tmp_path / "run"))
    assert _misuse(code, err) == "--config" and needle in err
    assert not (tmp_path / "run").exists()


def _keys(config: Any, prefix: str = "") -> list[str]:
    keys = []
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if dataclasses.is_dataclass(value):
            keys += _keys(value, f"{prefix}{f.name}.")
        else:
            keys.append(f"{prefix}{f.name}")
    return keys


PIZZA_KEYS = _keys(PizzaConfig())


def _toml_float(x: float) -> str:
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return repr(x)


_TOML_SCALARS = st.one_of(
    st.integers(-(10**30), 10**30).map(str),
    st.sampled_from(["1" + "0" * 400, "-1" + "0" * 400, "1" + "0" * 4400]),
    st.floats(allow_nan=True, allow_infinity=True).map(_toml_float),
    st.booleans().map(lambda b: "true" if b else "false"),
    st.text(max_size=12).map(json.dumps),
)
_TOML_VALUES = st.recursive(
    _TOML_SCALARS,
    lambda inner: st.one_of(
        st.lists(inner, max_size=7).map(lambda xs: "[" + ", ".join(xs) + "]"),
        st.dictionaries(st.from_regex(r"[a-z_]{1,6}", fullmatch=True), inner, max_size=2).map(
            lambda d: "{" + ", ".join(f"{k} = {v}" for k, v in d.items()) + "}"
        ),
    ),
    max_leaves=12,
)
_KEYS = st.one_of(
    st.sampled_from(PIZZA_KEYS),
    st.from_regex(r"([a-z_]{1,8}\.)?[a-z_]{1,8}", fullmatch=True),
)


@FUZZ
@given(assignments=st.lists(st.tuples(_KEYS, _TOML_VALUES), min_size=1, max_size=3))
def test_fuzzed_configuration_values_name_the_key_or_pass(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], assignments: list[tuple[str, str]]
) -> None:
    """Random keys and TOML values: an error names the first bad key (or the file)."""
    blocker = tmp_path / "file"
    blocker.write_text("x")
    lines, seen = [], set()
    for key, value in assignments:
        if key in seen:
            continue
        seen.add(key)
        table, _, leaf = key.rpartition(".")
        lines.append(f"{table + '.' if table else ''}{leaf} = {value}")
    cfg = tmp_path / "fuzz.toml"
    cfg.write_text("\n".join(lines) + "\n")
    # A configuration that passes reaches the --out check, which refuses: no run is started.
    code, _, err = _cli(capsys, "pizza", "--config", str(cfg), "--out", str(blocker / "run"))
    field = _misuse(code, err)
    tops = {key.split(".")[0] for key in seen}
    assert field in ("--config", "--out") or field.split(".")[0].split("[")[0] in tops, err
    assert blocker.read_text() == "x"


@FUZZ
@given(blob=st.binary(max_size=300) | st.text(max_size=300).map(str.encode))
def test_fuzzed_configuration_files_are_errors_never_tracebacks(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], blob: bytes
) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    cfg = tmp_path / "fuzz.toml"
    cfg.write_bytes(blob)
    code, _, err = _cli(capsys, "toss", "--config", str(cfg), "--out", str(blocker / "run"))
    _misuse(code, err)


# -- plan problems ----------------------------------------------------------------------------


def _problem() -> dict[str, Any]:
    return json.loads(EXAMPLE.read_text())


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ("REPLACE_ALPHA_" + "1" + "0" * 400, "alpha"),
        ("REPLACE_ALPHA_" + "1" * 4400, "FILE"),
        ("[" * 100_000 + "]" * 100_000, "FILE"),
        ('{"tool": ' * 100_000 + "1" + "}" * 100_000, "FILE"),
        ("REPLACE_RADIUS_1e308", "dough.radius"),
        ("REPLACE_RADIUS_1e-300", "dough.radius"),
        ("REPLACE_RADIUS_1" + "0" * 400, "dough.radius"),
        ("REPLACE_MASS_1e308", "dough.mass"),
        ("REPLACE_GRAVITY_1e308", "gravity"),
        ("", "FILE"),
        ("NaN", "problem"),
        ('"just a string"', "problem"),
    ],
)
def test_bad_plan_json_names_the_field(
    capsys: pytest.CaptureFixture[str], text: str, field: str
) -> None:
    if text.startswith("REPLACE_"):
        _, name, value = text.split("_", 2)
        data = json.dumps(_problem())
        key = {"ALPHA": '"alpha": 0.01', "RADIUS": '"radius": 0.15', "MASS": '"mass": 0.4',
               "GRAVITY": '"gravity": 9.81'}[name]  # fmt: skip
        assert key in data
        text = data.replace(key, key.split(":")[0] + ": " + value)
    code, out, err = _cli(capsys, "plan", "-", stdin=text.encode())
    assert _misuse(code, err) == field
    assert out == ""


@pytest.mark.parametrize(
    ("blob", "needle"),
    [(b"\xff\xfe{}", "not UTF-8"), (b" " * (2**20 + 1), "larger than")],
)
def test_a_plan_file_that_is_not_json_text_is_a_clean_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], blob: bytes, needle: str
) -> None:
    path = tmp_path / "p.json"
    path.write_bytes(blob)
    code, _, err = _cli(capsys, "plan", str(path))
    assert _misuse(code, err) == "FILE" and needle in err


@pytest.mark.parametrize(
    ("option", "value"),
    [
        ("--samples", "100000000"),
        ("--samples", "10001"),
        ("--samples", "1"),
        ("--samples", "-5"),
        ("--indent", "1000000000"),
        ("--indent", "-1"),
    ],
)
def test_plan_output_size_is_bounded_before_any_work(
    capsys: pytest.CaptureFixture[str], option: str, value: str
) -> None:
    start = time.perf_counter()
    code, out, err = _cli(capsys, "plan", str(EXAMPLE), option, value)
    assert _misuse(code, err) == option and out == ""
    assert time.perf_counter() - start < 2.0


def _paths(node: Any, prefix: str = "") -> list[str]:
    """Dotted paths of every value in the problem (list entries as ``key[i]``)."""
    found = []
    if isinstance(node, dict):
        for key, value in node.items():
            path = f"{prefix}.{key}" if prefix else key
            found += [path, *_paths(value, path)]
    elif isinstance(node, list):
        for i, value in enumerate(node):
            path = f"{prefix}[{i}]"
            found += [path, *_paths(value, path)]
    return found


def _set(data: Any, path: str, value: Any, delete: bool = False) -> None:
    parts: list[Any] = []
    for piece in path.split("."):
        name, *indices = piece.replace("]", "").split("[")
        parts.append(name)
        parts += [int(i) for i in indices]
    node = data
    for part in parts[:-1]:
        node = node[part]
    if delete:
        del node[parts[-1]]
    else:
        node[parts[-1]] = value


PROBLEM_PATHS = _paths(_problem())
_COUPLED = {"alpha": ("beta",), "beta": ("alpha",)}  # alpha + beta = 1, reported at beta
_JSON_VALUES = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(10**500), 10**500)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=10),
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=5), inner, max_size=3)
    ),
    max_leaves=10,
)  # fmt: skip


@FUZZ
@given(
    path=st.sampled_from(PROBLEM_PATHS),
    value=_JSON_VALUES | st.floats(-1e3, 1e3),
    delete=st.booleans(),
)
def test_fuzzed_plan_problems_are_plans_or_errors_naming_the_field(
    capsys: pytest.CaptureFixture[str], path: str, value: Any, delete: bool
) -> None:
    """One value of the example replaced (or removed): a plan (0/1) or an error at that field."""
    data = copy.deepcopy(_problem())
    _set(data, path, value, delete=delete and not path.endswith("]"))
    code, out, err = _cli(capsys, "plan", "-", stdin=json.dumps(data).encode())
    assert "Traceback" not in err
    if code == 2:
        field = _misuse(code, err)
        top = path.split(".")[0].split("[")[0]
        named = field.split(".")[0].split("[")[0]
        assert named == top or named in _COUPLED.get(top, ()), (path, err)
    else:
        assert code in (0, 1), err
        plan = json.loads(out)
        assert (plan["status"] == "ok") == (code == 0)


@FUZZ
@given(blob=st.binary(max_size=300) | st.text(max_size=300).map(str.encode))
def test_fuzzed_plan_files_are_errors_never_tracebacks(
    capsys: pytest.CaptureFixture[str], blob: bytes
) -> None:
    code, _, err = _cli(capsys, "plan", "-", stdin=blob)
    _misuse(code, err)


# -- animate on damaged run folders -----------------------------------------------------------


@pytest.fixture(scope="module")
def small_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("animate") / "run"
    assert main(["toss", "--out", str(out), "--no-animation"]) == 0
    return out


def _damage(data: bytes, how: str) -> bytes:
    if how == "empty":
        return b""
    if how == "truncated":
        return data[: len(data) // 2]
    if how == "npy":
        buf = io.BytesIO()
        import numpy as np

        np.save(buf, np.arange(10.0))
        return buf.getvalue()
    damaged = bytearray(data)  # "crc": flip bytes inside the compressed members
    for i in range(len(damaged) // 4, len(damaged) // 4 + 8):
        damaged[i] ^= 0xFF
    return bytes(damaged)


@pytest.mark.parametrize("fps", ["1e9", "0", "-3", "nan"])
def test_animate_frame_rate_is_bounded(
    small_run: Path, capsys: pytest.CaptureFixture[str], fps: str
) -> None:
    before = _tree(small_run)
    code, _, err = _cli(capsys, "animate", str(small_run), "--fps", fps)
    assert _misuse(code, err) == "--fps"
    assert _tree(small_run) == before


@pytest.mark.parametrize("how", ["empty", "truncated", "npy", "crc"])
def test_animate_on_a_damaged_trajectories_file_is_a_clean_error(
    small_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], how: str
) -> None:
    import shutil

    run = Path(shutil.copytree(small_run, tmp_path / "run"))
    npz = run / "trajectories.npz"
    npz.write_bytes(_damage(npz.read_bytes(), how))
    before = _tree(tmp_path)
    code, _, err = _cli(capsys, "animate", str(run))
    assert _misuse(code, err) == "trajectories.npz"
    assert _tree(tmp_path) == before


# -- signals ----------------------------------------------------------------------------------


def _spawn(*args: str) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # a terminal's Ctrl-C must not reach it
    )


def _wait_for(proc: subprocess.Popen[str], needle: str, timeout: float = 120.0) -> list[str]:
    """Read stderr lines until one contains ``needle``; returns the lines read."""
    assert proc.stderr is not None
    lines: list[str] = []
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        if not line:
            break
        lines.append(line)
        if needle in line:
            return lines
    proc.kill()
    raise AssertionError(f"never saw {needle!r}: {''.join(lines)}")


def _finish(proc: subprocess.Popen[str], seen: list[str]) -> tuple[int, str]:
    _, rest = proc.communicate(timeout=120)
    return proc.returncode, "".join(seen) + rest


@pytest.fixture
def earlier_run(tmp_path: Path) -> Path:
    return write_run(
        tmp_path / "run", scenario="pizza", summary={"earlier": True}, trajectories={},
        animation=False,
    )  # fmt: skip


@pytest.mark.parametrize(
    ("signum", "phase", "delay"),
    [
        (signal.SIGINT, "toss", 0.0),  # mid-simulation, in the toss
        (signal.SIGTERM, "toss", 0.4),  # mid-simulation, about the replanning catch loop
        (signal.SIGINT, "done", 0.0),  # while figures and the animation are written
        (signal.SIGTERM, "done", 0.0),
    ],
)
def test_a_signal_mid_run_removes_the_partial_folder_and_keeps_the_earlier_run(
    earlier_run: Path, signum: int, phase: str, delay: float
) -> None:
    before = _tree(earlier_run.parent)
    proc = _spawn("-m", "tosscatch.cli", "pizza", "--out", str(earlier_run))
    seen = _wait_for(proc, phase)
    time.sleep(delay)
    proc.send_signal(signum)
    code, err = _finish(proc, seen)
    assert code == 128 + signum, err
    assert err.strip().splitlines()[-1] == "interrupted"
    assert "Traceback" not in err and "Exception ignored" not in err
    assert _tree(earlier_run.parent) == before  # the earlier run whole, no partial folder


_KERNEL_DRIVER = """
import sys
import numba
import tosscatch.planning as catch_plan
from tosscatch.cli import main

@numba.njit(cache=False)
def spin(n):
    s = 0.0
    for i in range(n):
        s = s * 0.999999 + (i % 7) * 1e-9
    return s

real = catch_plan.plan_catch

def slow(problem, *args, **kwargs):
    spin(10)  # compiled now; the next call stays in the kernel for a few tenths of a second
    print("kernel", file=sys.stderr, flush=True)
    spin(600_000_000)
    return real(problem, *args, **kwargs)

catch_plan.plan_catch = slow
sys.exit(main(["plan", sys.argv[1]]))
"""


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_inside_a_compiled_kernel_is_an_interrupt(signum: int) -> None:
    proc = _spawn("-c", _KERNEL_DRIVER, str(EXAMPLE))
    seen = _wait_for(proc, "kernel")
    time.sleep(0.05)
    proc.send_signal(signum)
    code, err = _finish(proc, seen)
    assert code == 128 + signum, err
    assert err.strip().splitlines()[-1] == "interrupted"
    assert "Traceback" not in err and "SystemError" not in err


def test_a_dispatcher_system_error_caused_by_an_interrupt_is_an_interrupt(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """What numba raises when the interrupt surfaces as its compiled function returns."""

    def plan_catch(problem: Any, *args: Any, **kwargs: Any) -> Any:
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as err:
            raise SystemError(
                "CPUDispatcher(<function shoot_rotation>) returned a result with an exception set"
            ) from err

    monkeypatch.setattr("tosscatch.planning.plan_catch", plan_catch)
    code, out, err = _cli(capsys, "plan", str(EXAMPLE))
    assert code == 130 and err == "interrupted\n" and out == ""


def test_an_interrupt_swallowed_on_the_way_still_ends_the_command(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """As when the exception surfaces inside a weakref callback ("Exception ignored")."""
    import tosscatch.planning as catch_plan

    real = catch_plan.plan_catch

    swallowed = []

    def plan_catch(problem: Any, *args: Any, **kwargs: Any) -> Any:
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.01)
        except KeyboardInterrupt:
            swallowed.append(True)
        return real(problem, *args, **kwargs)

    monkeypatch.setattr(catch_plan, "plan_catch", plan_catch)
    code, _, err = _cli(capsys, "plan", str(EXAMPLE))
    assert swallowed and code == 143 and err == "interrupted\n"
    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL  # the handlers are restored


def test_the_partial_folder_of_a_killed_run_is_cleaned_by_the_next_run(earlier_run: Path) -> None:
    from tosscatch.io import check_writable

    before = _tree(earlier_run)
    proc = _spawn("-m", "tosscatch.cli", "toss", "--out", str(earlier_run))
    seen = _wait_for(proc, "done")  # the simulation is over; the folder is being written
    time.sleep(0.3)
    proc.kill()
    code, _ = _finish(proc, seen)
    assert code == -signal.SIGKILL
    assert _tree(earlier_run) == before
    check_writable(earlier_run)  # the first step of the next run at this path
    assert _partials(earlier_run.parent) == []
    assert _tree(earlier_run) == before
