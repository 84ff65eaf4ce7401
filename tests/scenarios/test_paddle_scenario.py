"""The paddle scenario: configuration checks and an end-to-end run of ``tosscatch paddle``."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from tosscatch.cli import main
from tosscatch.config import apply_overrides
from tosscatch.errors import ConfigError
from tosscatch.redundancy.resolution import RedundancyParameters, resolve
from tosscatch.scenarios.paddle import (
    PaddleConfig,
    TaskConfig,
    fast_config,
    make_tasks,
    paper_consistency,
    run_paddle,
)
from tosscatch.scenarios.paddle.paper import paper_params, reported_minima

FAST_TOML = """
[optimisation]
starts = 1
[flexibility]
fig5_gamma_g = [-1, 0, 2, 6]
gamma_search_g = [-4, 14, 1]
gamma_tol_g = 0.05
v0_search = [1, 8, 1]
v0_tol = 0.05
d_search = [0, 0.3, 0.02]
d_tol = 0.001
[experiment]
trials = 2
"""


def test_defaults_are_valid_and_match_the_paper() -> None:
    cfg = PaddleConfig()
    cfg.validate()
    fast_config().validate()
    assert cfg.task.x0 == (0.13, 0.56) and cfg.task.v0 == 4.2 and cfg.task.heading_deg == -39.0
    assert cfg.task.q3_max == (0.015, 0.05) and cfg.experiment.kp == 12000.0


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        ({"task": {"q3_max": [0.0, 0.05]}}, "task.q3_max[0]"),
        ({"task": {"q3_max": [0.015, -0.01]}}, "task.q3_max[1]"),
        ({"task": {"qdot_limits": [6.0, -6.0]}}, "task.qdot_limits"),
        ({"task": {"tau_limits": [50.0, 50.0]}}, "task.tau_limits"),
        ({"task": {"x0": [0.9, 0.5]}}, "task.x0"),
        ({"task": {"x0": [0.0, 0.001]}}, "task.x0"),
        ({"experiment": {"case": "S1a"}}, "experiment.case"),
        ({"flexibility": {"v0_search": [0.0, 5.0, 0.5]}}, "flexibility.v0_search"),
    ],
)
def test_bad_config_names_the_field(overrides: dict, field: str) -> None:
    cfg = apply_overrides(PaddleConfig(), overrides)
    with pytest.raises(ConfigError) as info:
        cfg.validate()
    assert info.value.field == field


@pytest.mark.parametrize("wrong", [TaskConfig(), {"task": {}}, "defaults"])
def test_run_paddle_rejects_a_wrong_type_before_any_work(wrong: object) -> None:
    with pytest.raises(ConfigError) as info:
        run_paddle(wrong)  # type: ignore[arg-type]
    assert info.value.field == "config"
    assert "PaddleConfig" in str(info.value) and type(wrong).__name__ in str(info.value)


def test_unknown_key() -> None:
    with pytest.raises(ConfigError) as info:
        apply_overrides(PaddleConfig(), {"task": {"q3max": 0.01}})
    assert info.value.field == "task.q3max"


def test_cli_bad_input_writes_nothing(tmp_path: Path, capsys) -> None:
    cfg = tmp_path / "bad.toml"
    out = tmp_path / "run"
    for text in (
        "[task]\nq3_max = [-0.01, 0.05]\n",
        "[task]\nx0 = [2.0, 0.0]\n",
        "[nope]\na = 1\n",
    ):
        cfg.write_text(text)
        assert main(["paddle", "--config", str(cfg), "--out", str(out)]) == 2
        assert not out.exists()
        assert "error:" in capsys.readouterr().err


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    base = tmp_path_factory.mktemp("paddle")
    cfg = base / "fast.toml"
    cfg.write_text(FAST_TOML)
    out = base / "run"
    assert main(["paddle", "--config", str(cfg), "--out", str(out)]) == 0
    return out


def test_run_folder_contract(run_dir: Path) -> None:
    s = json.loads((run_dir / "summary.json").read_text())
    assert s["scenario"] == "paddle" and "status" in s
    for case in ("S1a", "S1b", "S2a", "S2b", "S3a", "S3b"):
        e = s["cases"][case]
        for key in ("feasible", "min_joint_velocity", "max_abs_torque", "q3_range"):
            assert key in e
        assert len(e["min_joint_velocity"]) == 2 and len(e["max_abs_torque"]) == 2
        if case[:2] != "S1":
            assert len(e["c"]) == (5 if case[:2] == "S3" else 4)
            assert e["weights_normalized"][0] == 1.0 and len(e["q0"]) == 3
    assert not s["cases"]["S1a"]["feasible"] and not s["cases"]["S1b"]["feasible"]
    assert s["cases"]["S2b"]["feasible"]
    assert set(s["gamma_rel_feasible_g"]) == {"S2a", "S2b"}
    assert set(s["v0_feasible_max"]) == {"S2a", "S2b"}
    assert set(s["x0_line_feasible_d"]) == {"S2a", "S2b"}
    assert s["experiment"]["trials"] == 2 and s["experiment"]["worst_workspace_error_m"] > 0
    for name in ("fig4_methods", "fig5_gamma_sweep", "fig8_joint_errors"):
        assert (run_dir / "figures" / f"{name}.png").stat().st_size > 1000
    assert (run_dir / "animation.html").exists()
    with np.load(run_dir / "trajectories.npz") as tr:
        n = tr["t"].shape[0]
        assert tr["arm_points_world"].shape == (n, 3, 3)
        assert tr["paddle_segment_world"].shape == (n, 2, 3)
        assert tr["ball_world"].shape == (n, 3) and tr["ee_world"].shape == (n, 3)
        assert tr["ballistic_path_world"].shape[1] == 3
        assert np.all(tr["arm_points_world"][:, :, 1] == 0.0)  # the x-z plane
        # The paddle segment has the exploitable length of the experiment case.
        seg = np.linalg.norm(np.diff(tr["paddle_segment_world"], axis=1)[:, 0], axis=-1)
        assert np.allclose(seg, 0.015)


def test_summary_intervals_bracket_the_boundary(run_dir: Path) -> None:
    s = json.loads((run_dir / "summary.json").read_text())
    task = make_tasks(PaddleConfig())["b"]
    c = s["cases"]["S2b"]["c"]
    params = RedundancyParameters(c[0], (c[1], c[2], c[3]))
    study = s["gamma_rel_study"]["S2b"]
    assert study["contains_nominal"]
    for side in ("lower_bracket", "upper_bracket"):
        b = study[side]
        assert resolve(task, "S2", params, gamma_rel=b["inside"] * 9.81).feasible
        if b["outside"] is not None:
            assert not resolve(task, "S2", params, gamma_rel=b["outside"] * 9.81).feasible
            assert abs(b["outside"] - b["inside"]) <= 0.05
    lo, hi = s["gamma_rel_feasible_g"]["S2b"]
    assert lo < 0 < hi and math.isfinite(lo)


def test_violations_agree_with_the_reported_ranges(run_dir: Path) -> None:
    s = json.loads((run_dir / "summary.json").read_text())
    for case, e in s["cases"].items():
        assert set(e["violations"]) == set(e["violated"]), case
        q3 = e["violations"].get("q3")
        if q3 is not None:  # the worst q3 is the end of the reported range beyond the limit
            lo, hi = e["q3_range"]
            assert q3["worst"] == (lo if q3["side"] == "lower" else hi)
            assert q3["excess"] == pytest.approx(abs(q3["worst"] - q3["limit"]))
        for name in ("qdot1", "qdot2"):
            r = e["violations"].get(name)
            if r is not None and r["side"] == "lower":
                assert r["worst"] == pytest.approx(e["min_joint_velocity"][int(name[-1]) - 1])
    limiting = s["study_limiting_constraints"]
    assert set(limiting) == {"gamma", "v0", "d"}
    assert set(limiting["gamma"]) == {"S2a", "S2b"}
    cons = s["paper_consistency"]
    # Re-simulate the paper's c*_S2b at the best heading independently of the scan.
    best = cons["best_heading"]["heading_deg"]
    task = make_tasks(apply_overrides(PaddleConfig(), {"task": {"heading_deg": best}}))["b"]
    traj = resolve(task, "S2", RedundancyParameters(0.041, (81.2, 65.7, 163.5)))
    ours = cons["best_heading"]["min_joint_velocity"]
    assert traj.min_joint_velocity[0] == pytest.approx(ours["S2b.qdot1"], abs=1e-9)
    assert traj.min_joint_velocity[1] == pytest.approx(ours["S2b.qdot2"], abs=1e-9)


def _rms_at(heading_deg: float) -> float:
    """RMS distance of the paper's c* minima to the published ones, one resolve per case."""
    tasks = make_tasks(apply_overrides(PaddleConfig(), {"task": {"heading_deg": heading_deg}}))
    errors = []
    for case, joint, value in reported_minima():
        qmin = resolve(tasks[case[2]], case[:2], paper_params(case)).min_joint_velocity
        errors.append(float(qmin[joint]) - value)
    return math.sqrt(float(np.mean(np.square(errors))))


def test_consistency_best_heading_is_the_minimum_of_an_independent_search() -> None:
    """The scan's best heading must be where an off-grid search finds the least RMS error.

    The scan's headings lie on a 0.05 deg grid; these lie between its points (a different
    grid, one resolution per heading instead of the batch), so a wrong argmin, a misaligned
    grid or a mislabelled heading fails: the coarse search must land within one of its steps
    of the scan's best, the fine one within one scan step.
    """
    cons = paper_consistency(PaddleConfig())
    best, step = cons.best.heading_deg, cons.scan_deg[2]
    assert _rms_at(best) == pytest.approx(cons.best.rms_error, abs=1e-12)
    coarse = np.arange(cons.scan_deg[0] + 0.17, cons.scan_deg[1], 0.5)
    coarse_rms = [_rms_at(float(h)) for h in coarse]
    assert abs(coarse[int(np.argmin(coarse_rms))] - best) <= 0.5
    fine = best + step * (np.arange(-20, 21) / 10 + 0.037)
    fine_rms = [_rms_at(float(h)) for h in fine]
    assert abs(fine[int(np.argmin(fine_rms))] - best) <= step


def test_consistency_scan_recovers_a_planted_heading(monkeypatch: pytest.MonkeyPatch) -> None:
    """Velocity minima simulated at a known heading must lead the scan back to it."""
    import copy

    from tosscatch.scenarios.paddle import paper

    planted = -37.5
    task = make_tasks(apply_overrides(PaddleConfig(), {"task": {"heading_deg": planted}}))
    fake = copy.deepcopy(paper.PAPER)
    for case, joints in fake["min_joint_velocity"].items():
        c = fake["c"][case]
        params = RedundancyParameters(c[0], (c[1], c[2], c[3]), c[4] if len(c) > 4 else 0.0)
        qmin = resolve(task[case[2]], case[:2], params).min_joint_velocity
        for name in joints:
            joints[name] = float(qmin[int(name[-1]) - 1])
    monkeypatch.setattr(paper, "PAPER", fake)
    out = paper_consistency(PaddleConfig())
    assert out.best.heading_deg == pytest.approx(planted, abs=1e-9)
    assert out.best.rms_error < 1e-9
    assert out.configured.heading_deg == -39.0
    assert out.configured.rms_error > 0.01


def _trajectories(run_dir: Path) -> dict[str, np.ndarray]:
    with np.load(run_dir / "trajectories.npz", allow_pickle=False) as npz:
        return {k: npz[k] for k in npz.files}


def test_fig4_shows_q3_of_every_case(run_dir: Path) -> None:
    from tosscatch.viz.paddle_figures import fig4_methods_figure

    traj = _trajectories(run_dir)
    fig = fig4_methods_figure(traj)
    lines = {line.get_label(): line for ax in fig.axes for line in ax.get_lines()}
    for case in ("S1a", "S1b", "S2a", "S2b", "S3a", "S3b"):
        q3 = lines[f"{case} q3"]  # the series exists, in cm, and is the case's q3(t)
        np.testing.assert_allclose(q3.get_ydata(), 100 * traj[f"fig4_{case}_q"][:, 2])
        np.testing.assert_allclose(q3.get_xdata(), 1e3 * traj["fig4_t"])
        for name in ("qdot1", "qdot2", "tau1", "tau2"):
            assert f"{case} {name}" in lines
    assert any("q3" in ax.get_ylabel() for ax in fig.axes)


def test_fig8_names_its_case_and_its_band(run_dir: Path) -> None:
    from matplotlib.collections import PolyCollection

    from tosscatch.viz.paddle_figures import fig8_joint_errors_figure

    s = json.loads((run_dir / "summary.json").read_text())
    traj = _trajectories(run_dir)
    fig = fig8_joint_errors_figure(traj)
    (ax,) = fig.axes
    assert s["experiment"]["case"] in ax.get_title()
    bands = [c for c in ax.collections if isinstance(c, PolyCollection)]
    assert len(bands) == 2
    for j, band in enumerate(bands):
        assert band.get_label() == f"e{j + 1} mean +- 2 std (2 trials)"
        y = band.get_paths()[0].vertices[:, 1]
        mean, std = traj["fig8_mean"][:, j], traj["fig8_std"][:, j]
        assert y.min() == pytest.approx(1e3 * np.min(mean - 2 * std))
        assert y.max() == pytest.approx(1e3 * np.max(mean + 2 * std))
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend == [
        "e1 mean",
        "e1 mean +- 2 std (2 trials)",
        "e2 mean",
        "e2 mean +- 2 std (2 trials)",
    ]


def test_animation_legend_names_its_case(run_dir: Path) -> None:
    s = json.loads((run_dir / "summary.json").read_text())
    page = (run_dir / "animation.html").read_text()
    assert f"arm links: case {s['experiment']['case']}, experiment trial 1" in page
