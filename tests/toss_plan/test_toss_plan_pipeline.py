"""The pieces the pipeline's planned toss adds: the screened friction requirement, the
kinematic bound on the paper's target, and ``tosscatch toss --map``.

Contracts: the screened requirement equals :func:`~tosscatch.grasp.min_friction_along` on
every sample; the release-speed LP equals a brute-force scan of the arm's one-dimensional
null space (7 joints, a 6-D twist); the map command writes its files, its cells agree with a
direct plan, and bad grids are refused with ``error: <field>: ...`` and exit 2 before any work.
"""

from __future__ import annotations

import csv
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from toss_plan_support import make_problem

from tosscatch.bodies.projectile import desired_release_twist
from tosscatch.cli import main
from tosscatch.grasp import min_friction_along
from tosscatch.lie import adjoint
from tosscatch.planning.toss import TossPlan, TossProblem
from tosscatch.planning.toss.friction_screen import screened_min_friction
from tosscatch.planning.toss.plan import _friction_order
from tosscatch.planning.toss.speed_bound import release_speed_usage


def test_the_screen_changes_the_cost_not_the_requirement(
    problem: TossProblem, plan: TossPlan
) -> None:
    F = plan.toss.F_o[::3]
    full = min_friction_along(problem.grasp, F, problem.torsional_friction)
    order = _friction_order(problem, F)
    screened = screened_min_friction(problem.grasp, F, problem.torsional_friction, 0.0, order)
    assert screened.status == full.status == "ok"
    assert screened.mu == pytest.approx(full.mu, rel=1e-5)
    assert screened.index == full.index or np.isclose(
        min_friction_along(problem.grasp, F[[screened.index]], problem.torsional_friction).mu,
        full.mu, rtol=1e-5,
    )  # fmt: skip
    assert screened.solves < full.solves
    # a random visiting order gives the same number (only the cost depends on it)
    shuffled = np.random.default_rng(3).permutation(len(F))
    again = screened_min_friction(problem.grasp, F, problem.torsional_friction, 0.0, shuffled)
    assert again.mu == pytest.approx(full.mu, rel=1e-5)


@pytest.mark.parametrize(("h_d", "n_d"), [(0.5, 5.0), (0.02, 0.5), (0.1, 2.0)])
def test_release_speed_bound_is_the_null_space_minimum(
    problem: TossProblem, plan: TossPlan, h_d: float, n_d: float
) -> None:
    robot, q = problem.robot, plan.toss.q[-1]
    V = desired_release_twist(h_d, n_d) + np.array([0.1, -0.1, 0.0, 0.75, -0.5, 0.0])
    s = release_speed_usage(robot, q, problem.grasp.g_to, V)
    J = robot.body_jacobian(q)
    V_t = adjoint(problem.grasp.g_to) @ V
    particular = np.linalg.lstsq(J, V_t, rcond=None)[0]
    null = np.linalg.svd(J)[2][-1]
    z = np.linspace(-200.0, 200.0, 400_001)
    rates = particular[None, :] + z[:, None] * null[None, :]
    brute = float(np.min(np.max(np.abs(rates) / robot.velocity_limits, axis=1)))
    assert s == pytest.approx(brute, rel=1e-4)


@pytest.fixture(scope="module")
def map_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("map") / "m"
    assert main(["toss", "--map", "--heights", "0.02", "--revolutions", "0.5,2.5",
                 "--out", str(out)]) == 0  # fmt: skip
    return out


def test_map_command_writes_its_files_and_a_cell_agrees_with_a_direct_plan(
    map_dir: Path,
) -> None:
    from tosscatch.planning.toss import plan_toss
    from tosscatch.scenarios.pizza.config import DEFAULT_Q0

    for name in ("map.json", "map.csv", "summary.json", "figures/toss_map.png"):
        assert (map_dir / name).is_file(), name
    rows = list(csv.DictReader((map_dir / "map.csv").open()))
    assert [(float(r["h_d"]), float(r["n_d"])) for r in rows] == [(0.02, 0.5), (0.02, 2.5)]
    cells = json.loads((map_dir / "map.json").read_text())["rows"]
    assert [c["feasible"] for c in cells] == [r["feasible"] == "True" for r in rows]
    summary = json.loads((map_dir / "summary.json").read_text())
    assert summary["feasible_cells"] == sum(c["feasible"] for c in cells)
    # the first cell planned directly, at the full rate, from the command's start
    direct = plan_toss(dataclasses.replace(make_problem(0.02, 0.5), q0=np.array(DEFAULT_Q0)))
    assert cells[0]["feasible"] == (direct.status == "ok")
    assert cells[0]["duration"] == pytest.approx(direct.duration, rel=0.15)
    # above 1.75 revolutions nothing is feasible for this arm (the release speed alone)
    assert not cells[1]["feasible"]


def test_a_map_replaces_an_earlier_map(map_dir: Path) -> None:
    """A second map to the same --out replaces the first (its map.json and map.csv are a
    run's own files), and its rows are the same."""
    before = (map_dir / "map.csv").read_text()
    assert main(["toss", "--map", "--heights", "0.02", "--revolutions", "0.5,2.5",
                 "--out", str(map_dir)]) == 0  # fmt: skip
    assert (map_dir / "map.csv").read_text() == before


@pytest.mark.parametrize(
    ("args", "field"),
    [
        (["--heights", "0.1,x"], "--heights"),
        (["--heights", "0"], "--heights"),
        (["--heights", "nan"], "--heights"),
        (["--revolutions", "-1"], "--revolutions"),
        (["--revolutions", "1,1"], "--revolutions"),
        (["--heights", ",".join(["0.1"] * 1), "--revolutions",
          ",".join(str(0.1 * i) for i in range(401))], "--revolutions"),
    ],
)  # fmt: skip
def test_bad_map_arguments_fail_before_any_work(
    args: list[str], field: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "never"
    assert main(["toss", "--map", *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith(f"error: {field}: "), err
    assert not out.exists()
