"""The map's verdicts against direct plans, and its folder."""

from __future__ import annotations

import csv
import json

from toss_plan_support import GAMMA, MU, PERTURBATION, make_problem

from tosscatch.planning.toss import plan_toss, toss_feasibility_map
from tosscatch.viz.toss_map_figures import write_toss_map


def test_map_cells_agree_with_direct_plans_at_the_full_rate(problem, tmp_path) -> None:
    heights, revolutions = [0.02, 0.2], [0.5]
    rows = toss_feasibility_map(
        problem.robot, heights, revolutions, dough=problem.dough, grasp=problem.grasp,
        q0=problem.q0, mu=MU, torsional_friction=GAMMA, perturbation=PERTURBATION,
    )  # fmt: skip
    assert [(r.h_d, r.n_d) for r in rows] == [(0.02, 0.5), (0.2, 0.5)]
    for row in rows:
        direct = plan_toss(make_problem(row.h_d, row.n_d))
        assert row.feasible == (direct.status == "ok")
        assert row.limiting == direct.limiting
    assert rows[0].feasible and not rows[1].feasible
    paths = write_toss_map(rows, tmp_path)
    data = json.loads(paths["json"].read_text())
    assert data["kind"] == "tosscatch-toss-map" and len(data["rows"]) == 2
    with paths["csv"].open() as f:
        assert [r["feasible"] for r in csv.DictReader(f)] == ["True", "False"]
    assert paths["figure"].stat().st_size > 1000
