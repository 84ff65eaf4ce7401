"""``tosscatch plan``: JSON in, a verified plan out; user errors name the JSON field."""

from __future__ import annotations

import copy
import io
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tosscatch.cli import main

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "catch_problem.json"


def _problem() -> dict[str, Any]:
    return json.loads(EXAMPLE.read_text())


def _plan(
    data: dict[str, Any], capsys: pytest.CaptureFixture[str], *extra: str
) -> tuple[int, Any, str]:
    """Run ``tosscatch plan -`` on ``data``; returns (exit code, decoded stdout, stderr)."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr("sys.stdin", io.StringIO(json.dumps(data)))
        code = main(["plan", "-", *extra])
    out, err = capsys.readouterr()
    return code, (json.loads(out) if out.strip() else None), err


def test_example_file_gives_a_catch_under_the_dough(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plan", str(EXAMPLE)]) == 0
    plan = json.loads(capsys.readouterr().out)
    assert plan["status"] == "ok"
    lo, hi = plan["window"][0]
    assert lo <= plan["t_f"] <= hi
    p_dough, R_dough = np.array(plan["dough_pose_f"]["p"]), np.array(plan["dough_pose_f"]["R"])
    p_tool, R_tool = np.array(plan["tool_pose_f"]["p"]), np.array(plan["tool_pose_f"]["R"])
    # The dough's centre follows the ballistic flight from the stated start.
    data = _problem()
    t = plan["t_f"]
    ballistic = np.array(data["dough"]["p"]) + np.array(data["dough"]["v"]) * t
    ballistic[2] -= 0.5 * data["gravity"] * t * t
    assert np.allclose(p_dough, ballistic, atol=1e-12)
    # The tool is l_h below the dough along its normal, with its z-axis on the normal.
    normal = R_dough[:, 2]
    assert np.allclose(p_tool, p_dough - data["l_h"] * normal, atol=1e-9)
    assert np.degrees(np.arccos(min(1.0, R_tool[:, 2] @ normal))) < 1e-6
    assert max(plan["residuals"].values()) < 1e-6


def test_stdin_and_samples_start_at_the_tool_state(capsys: pytest.CaptureFixture[str]) -> None:
    code, plan, _ = _plan(_problem(), capsys, "--samples", "5")
    assert code == 0
    first, last = plan["samples"][0], plan["samples"][-1]
    tool = _problem()["tool"]
    assert np.allclose(first["p"], tool["p"], atol=1e-12)
    assert np.allclose(first["V_body"][3:], tool["omega"], atol=1e-9)
    assert last["t"] == pytest.approx(plan["t_f"])
    assert np.allclose(last["V_body"], 0.0, atol=1e-8)


def test_an_unreachable_catch_is_a_status_not_an_error(
    capsys: pytest.CaptureFixture[str],
) -> None:
    data = _problem()
    data["workspace"]["radius"] = 0.05
    code, plan, err = _plan(data, capsys)
    assert code == 1
    assert plan["status"] == "unreachable" and plan["t_f"] is None
    assert err == ""


def _set(data: dict[str, Any], path: str, value: Any) -> dict[str, Any]:
    out = copy.deepcopy(data)
    *parents, leaf = path.split(".")
    node = out
    for key in parents:
        node = node[key]
    node[leaf] = value
    return out


@pytest.mark.parametrize(
    ("path", "value", "field"),
    [
        ("alpha", 0.0, "alpha"),
        ("alpha", -0.5, "alpha"),
        ("beta", 0.5, "beta"),
        ("l_h", -0.01, "l_h"),
        ("l_h", "x", "l_h"),
        ("tool.p", [1.0, 2.0], "tool.p"),
        ("tool.v", [0.0, float("nan"), 0.0], "tool.v"),
        ("tool.R", [[1.2, 0, 0], [0, 1, 0], [0, 0, 1]], "tool.R"),
        ("dough.omega", ["a", 0, 0], "dough.omega"),
        ("dough.mass", 0.0, "dough.mass"),
        ("dough.radius", -1.0, "dough.radius"),
        ("foo", 1, "foo"),
        ("tool.jerk", [0, 0, 0], "tool.jerk"),
    ],
)
def test_bad_input_names_the_field(
    path: str, value: Any, field: str, capsys: pytest.CaptureFixture[str]
) -> None:
    code, plan, err = _plan(_set(_problem(), path, value), capsys)
    assert code == 2 and plan is None
    assert err.startswith(f"error: {field}"), err
    assert "Traceback" not in err and err.count("\n") == 1


def test_missing_field_and_bad_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = _problem()
    del data["dough"]["mass"]
    code, _, err = _plan(data, capsys)
    assert code == 2 and "dough" in err and "mass" in err
    bad = tmp_path / "bad.json"
    bad.write_text("{ not json")
    assert main(["plan", str(bad)]) == 2
    assert "invalid JSON" in capsys.readouterr().err
    assert main(["plan", str(tmp_path / "missing.json")]) == 2
    assert "cannot read" in capsys.readouterr().err


def test_beta_may_be_left_out_and_a_failure_carries_its_reason(
    capsys: pytest.CaptureFixture[str],
) -> None:
    data = _problem()
    code, full, _ = _plan(data, capsys)
    del data["beta"]
    code2, short, _ = _plan(data, capsys)
    assert code == code2 == 0 and short["t_f"] == full["t_f"] and short["beta"] == full["beta"]
    assert full["reason"] is None and full["t_f_bound"]["side"] in ("none", "lower", "upper")
    data["t_max"] = 0.01  # before the dough descends
    code, failed, _ = _plan(data, capsys)
    assert code == 1 and failed["status"] == "no_admissible_time"
    assert failed["reason"]["check"] == "descends"
    assert failed["reason"]["value"] > failed["reason"]["tolerance"] == 0.01


def test_the_matched_mode_from_json(capsys: pytest.CaptureFixture[str]) -> None:
    data = _problem()
    data["mode"] = "matched"
    code, plan, _ = _plan(data, capsys)
    assert code == 0 and plan["mode"] == "matched"
    assert np.linalg.norm(plan["end_relative_velocity"]) <= 1e-9
    assert abs(plan["end_relative_spin"]) <= 1e-9
    data["mode"] = "soft"
    code, out, err = _plan(data, capsys)
    assert code == 2 and out is None and err.startswith("error: mode: must be 'stop' or 'matched'")
