"""``examples/arm_table.py``: every number of a row is the run's, at the map's chosen cell."""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path

import pytest

_SCRIPT = Path(__file__).resolve().parents[2] / "examples" / "arm_table.py"


@pytest.fixture(scope="module")
def arm_table():
    spec = importlib.util.spec_from_file_location("arm_table", _SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_nearest_feasible_cell_is_the_stated_rule(arm_table) -> None:
    cells = [
        {"h_d": 0.5, "n_d": 5.0, "feasible": False},
        {"h_d": 0.2, "n_d": 0.02, "feasible": True},  # high, almost no spin
        {"h_d": 0.05, "n_d": 0.5, "feasible": True},  # lower, a tenth of the spin: nearer
        {"h_d": 0.5, "n_d": 0.0, "feasible": True},  # no spin: skipped
    ]
    # ln distances: (0.2, 0.02): hypot(ln 0.4, ln 0.004) = 5.54; (0.05, 0.5): 3.26.
    assert arm_table.nearest_feasible(cells) == (0.05, 0.5)
    assert arm_table.nearest_feasible([cells[0], cells[3]]) is None
    # A tie goes to the higher toss.
    tie = [{"h_d": 0.05, "n_d": 5.0, "feasible": True}, {"h_d": 0.5, "n_d": 0.5, "feasible": True}]
    assert arm_table.nearest_feasible(tie) == (0.5, 0.5)


def test_a_row_is_the_runs_summary_at_the_maps_nearest_cell(arm_table, tmp_path: Path) -> None:
    heights, revolutions = (0.02, 0.05), (0.5, 1.5)
    (row,) = arm_table.arm_table(["rodyman"], tmp_path, heights, revolutions)
    cells = json.loads((tmp_path / "rodyman_map" / "map.json").read_text())["rows"]
    assert len(cells) == 4
    feasible = [(c["h_d"], c["n_d"]) for c in cells if c["feasible"]]
    assert row["target"] in feasible

    def distance(cell):
        return math.hypot(math.log(cell[0] / 0.5), math.log(cell[1] / 5.0))

    assert all(distance(row["target"]) <= distance(c) for c in feasible)
    summary = json.loads((tmp_path / "rodyman_pizza" / "summary.json").read_text())
    params = summary["params"]
    assert (params["toss"]["h_d"], params["toss"]["n_d"]) == row["target"]  # the run's target
    toss, catch = summary["toss"], summary["catch"]
    peak = toss["limit_usage"]["peak"]
    assert row["toss_status"] == toss["status"]
    assert row["mu_required"] == toss["mu_required"]
    assert row["toss_usage"] == (peak["position"], peak["velocity"], peak["torque"])
    assert row["toss_duration"] == toss["duration"]["executed"]
    assert row["catch_status"] == catch["status"]
    assert row["position_error_m"] == catch["position_error_m"]
    assert row["z_axis_angle_deg"] == catch["z_axis_angle_deg"]
    c_peak = catch["limit_usage"]["peak"]
    assert row["catch_usage"] == (c_peak["position"], c_peak["velocity"], c_peak["torque"])
    assert row["outcome"] == catch["outcome"]
    assert row["clearance_m"] == catch["min_clearance_before_contact"]
    assert row["headline"] == summary["status"]
    # The first failed phase agrees with the phases' own statuses.
    if row["headline"].startswith("toss_"):
        assert row["first_failed_phase"] == "toss" and toss["status"] != "ok"
    elif row["headline"] == "caught":
        assert row["first_failed_phase"] == "none" and catch["outcome"] == "caught"
    else:
        assert toss["status"] == "ok" and row["first_failed_phase"] != "none"
    line = arm_table.markdown_line(row)
    assert f"{toss['mu_required']:.3f}" in line and f"`{summary['status']}`" in line
    assert line.count("|") == arm_table.HEADER.count("|")
