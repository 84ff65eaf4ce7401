"""Campaigns on Dask: the same table on 1 or 2 workers and resumed, rows reproducible alone,
errors and dead workers recorded, clean failures on bad input.

A shared 2-worker LocalCluster (127.0.0.1 only, no worker death allowed per task, like the
campaign's own) serves the ``--scheduler`` tests; the 1-worker campaign starts its own.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
import tomllib
from collections.abc import Iterator
from pathlib import Path
from typing import get_args

import psutil
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from campaign_support import dying_runner, quick_runner, raising_runner, short_spec

from tosscatch.campaigns import (
    METRICS,
    TIMING_COLUMNS,
    CampaignFolder,
    CampaignProgress,
    parse_spec,
    run_campaign,
)
from tosscatch.campaigns.engine import local_cluster
from tosscatch.campaigns.runs import SCHEMA_VERSION
from tosscatch.campaigns.store import SCHEMA_KEY
from tosscatch.cli import main
from tosscatch.errors import CampaignError, OutputError
from tosscatch.scenarios.pizza import RunStatus

RUNS = 4


@pytest.fixture(scope="module")
def scheduler() -> Iterator[str]:
    cluster = local_cluster(2)
    try:
        yield cluster.scheduler_address
    finally:
        cluster.close()


@pytest.fixture(scope="module")
def spec_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("spec") / "short.toml"
    path.write_text(short_spec(runs=RUNS))
    return path


@pytest.fixture(scope="module")
def reference(spec_file: Path, scheduler: str, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The short pizza campaign in one go on the 2-worker cluster."""
    out = tmp_path_factory.mktemp("ref") / "campaign"
    spec = parse_spec(tomllib.loads(spec_file.read_text()))
    run_campaign(spec, out, scheduler=scheduler)
    return out


def _table(folder: Path) -> pa.Table:
    return pq.read_table(folder / "runs.parquet")


def _without_timing(table: pa.Table) -> pa.Table:
    return table.drop_columns(list(TIMING_COLUMNS))


def test_reference_folder(reference: Path) -> None:
    table = _table(reference)
    assert table.column("index").to_pylist() == list(range(RUNS))
    summary = json.loads((reference / "summary.json").read_text())
    assert summary["kind"] == "tosscatch-campaign"
    assert sum(summary["counts"].values()) == RUNS
    statuses = set(table.column("status").to_pylist())
    assert "error" not in statuses
    # success counts the headline, which names a failed toss (the short spec's tosses need
    # more friction than mu = 0.8): the geometric catch is its own column
    assert statuses <= set(get_args(RunStatus))
    assert "caught" in set(table.column("catch_status").to_pylist())
    assert len(summary["figures"]) == 0  # no figures callback given to run_campaign
    assert not (reference.parent / ".campaign.campaign-partial").exists()


def test_command_on_one_worker_gives_the_same_table(
    spec_file: Path, reference: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``tosscatch campaign --workers 1``: its own LocalCluster, figures, no process left."""
    before = {p.pid for p in psutil.Process().children(recursive=True)}
    out = tmp_path / "one"
    assert main(["campaign", str(spec_file), "--out", str(out), "--workers", "1"]) == 0
    assert _without_timing(_table(out)).equals(_without_timing(_table(reference)))
    summary = json.loads((out / "summary.json").read_text())
    assert summary["session"]["workers"] == 1
    assert summary["figures"] == [
        "figures/success_vs_dough.mass.png",
        "figures/success_vs_toss.twist_perturbation_0.png",
        "figures/success_vs_catch.integrator.png",
    ]
    for name in summary["figures"]:
        assert (out / name).stat().st_size > 10_000
    captured = capsys.readouterr()
    assert "campaign: local cluster, 1 worker processes" in captured.err
    assert f"/{RUNS} runs" in captured.err and "runs/s" in captured.err and " left" in captured.err
    rate = summary["success"]
    assert f"({rate['successes']} of {rate['finished']} finished runs)" in captured.out
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline:
        left = {p.pid for p in psutil.Process().children(recursive=True)} - before
        if not left:
            break
        time.sleep(0.2)
    assert not left, "the command left Dask processes running"


def test_an_interrupted_campaign_resumes_to_the_same_table(
    spec_file: Path, reference: Path, scheduler: str, tmp_path: Path
) -> None:
    spec = parse_spec(tomllib.loads(spec_file.read_text()))
    out = tmp_path / "resumed"

    def interrupt(p: CampaignProgress) -> None:
        if p.ran >= 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_campaign(spec, out, scheduler=scheduler, progress=interrupt)
    assert not out.exists()
    partial = tmp_path / ".resumed.campaign-partial"
    kept = pa.concat_tables([pq.read_table(p) for p in (partial / "parts").glob("part-*")])
    assert 2 <= kept.num_rows < RUNS
    with pytest.raises(CampaignError, match="--resume"):  # not without --resume
        run_campaign(spec, out, scheduler=scheduler)
    seen: list[int] = []
    result = run_campaign(
        spec, out, scheduler=scheduler, resume=True, progress=lambda p: seen.append(p.done)
    )
    assert result.ran == RUNS - kept.num_rows
    assert seen[0] == kept.num_rows
    assert _without_timing(result.table).equals(_without_timing(_table(reference)))
    assert not partial.exists()


def test_resume_refuses_another_spec(spec_file: Path, reference: Path, scheduler: str) -> None:
    other = parse_spec(tomllib.loads(spec_file.read_text().replace("seed = 11", "seed = 12")))
    with pytest.raises(CampaignError, match="another spec"):
        run_campaign(other, reference, scheduler=scheduler, resume=True)


def test_a_row_is_reproduced_alone_by_the_printed_command(
    spec_file: Path, reference: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    row = _table(reference).to_pylist()[3]
    assert main(["campaign", str(spec_file), "--print-run", "3"]) == 0
    printed = capsys.readouterr().out
    assert f"tosscatch pizza --config run.toml --seed {row['seed']}" in printed
    config = tmp_path / "run.toml"
    config.write_text(printed)
    out = tmp_path / "run"
    code = main(
        [
            "pizza",
            "--config",
            str(config),
            "--seed",
            str(row["seed"]),
            "--out",
            str(out),
            "--no-animation",
        ]
    )
    assert code == (0 if row["status"] == "caught" else 1)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == row["status"] and summary["reason"] == row["message"]
    assert summary["params"]["dough"]["mass"] == row["dough.mass"]
    assert summary["params"]["catch"]["integrator"] == row["catch.integrator"]
    for key in ("t_f", "position_error_m", "z_axis_angle_deg", "torque_norm_max"):
        assert summary["catch"][key] == row[key]
    assert summary["toss"]["mu_required"] == row["mu_required"]
    assert summary["toss"]["friction_mu_lower_bound"] == row["mu_lower_bound"]


#: Where ``summary.json`` keeps each metric column: the test's own reader of the serialised
#: run, independent of :func:`~tosscatch.campaigns.runs.pizza_metrics` (the typed result).
SUMMARY_PATHS: dict[str, tuple[str, ...]] = {
    "outcome": ("catch", "outcome"),
    "toss_status": ("toss", "status"),
    "catch_status": ("catch", "status"),
    "friction_ok": ("toss", "friction_ok"),
    "mu_required": ("toss", "mu_required"),
    "mu_lower_bound": ("toss", "friction_mu_lower_bound"),
    "toss_velocity_usage": ("toss", "limit_usage", "peak", "velocity"),
    "toss_torque_usage": ("toss", "limit_usage", "peak", "torque"),
    "release_time": ("toss", "release_time"),
    "peak_joint_torque_toss": ("toss", "peak_joint_torque"),
    "t_f": ("catch", "t_f"),
    "flight_time": ("catch", "flight_time"),
    "position_error_m": ("catch", "position_error_m"),
    "z_axis_angle_deg": ("catch", "z_axis_angle_deg"),
    "torque_norm_max": ("catch", "torque_norm_max"),
    "catch_velocity_usage": ("catch", "limit_usage", "peak", "velocity"),
    "catch_position_usage": ("catch", "limit_usage", "peak", "position"),
    "min_clearance_before_contact_m": ("catch", "min_clearance_before_contact"),
    "min_clearance_in_start_window_m": (
        "catch",
        "hand_clearance",
        "min_clearance_in_start_window_m",
    ),
    "first_touch_before_t_f_s": ("catch", "first_touch", "before_t_f"),
    "first_touch_slip_m_s": ("catch", "first_touch", "slip_speed"),
    "impact_relative_velocity_m_s": ("catch", "impact", "relative_velocity"),
    "impact_relative_normal_velocity_m_s": ("catch", "impact", "relative_normal_velocity"),
    "impact_relative_spin_rad_s": ("catch", "impact", "relative_spin"),
    "impact_energy_j": ("catch", "impact", "energy"),
    "estimate_lateral_error_m": ("catch", "estimate_at_contact", "lateral_error_m"),
    "estimate_spin_slip_m_s": ("catch", "estimate_at_contact", "spin_slip_m_s"),
    "absorb_status": ("catch", "absorb", "status"),
    "absorb_mu_required": ("catch", "absorb", "mu_required"),
    "tool_speed_at_t_f": ("catch", "tool_speed_at_t_f"),
    "revolutions": ("catch", "revolutions"),
    "plans": ("catch", "plans"),
    "replan_failures": ("catch", "replan_failures"),
    "camera_frames_accepted": ("catch", "camera_frames_accepted"),
    "simulated_s": ("timing", "simulated_s"),
}


def _at(summary: object, path: tuple[str, ...]) -> object:
    """The value at ``path`` in ``summary``; None where a level is missing or null, and for
    a non-finite number (the table's null)."""
    for key in path:
        if not isinstance(summary, dict) or summary.get(key) is None:
            return None
        summary = summary[key]
    if isinstance(summary, float) and not math.isfinite(summary):
        return None
    return summary


def test_every_row_equals_its_runs_summary(
    spec_file: Path, reference: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Each row's metrics (read from the typed result on a worker) equal the ``summary.json``
    of the same run made alone by ``tosscatch pizza`` (read by key here)."""
    assert set(SUMMARY_PATHS) == set(METRICS)
    rows = _table(reference).to_pylist()
    for row in rows:
        assert main(["campaign", str(spec_file), "--print-run", str(row["index"])]) == 0
        config = tmp_path / f"run{row['index']}.toml"
        config.write_text(capsys.readouterr().out)
        out = tmp_path / f"run{row['index']}"
        args = ["--config", str(config), "--seed", str(row["seed"]), "--out", str(out)]
        main(["pizza", *args, "--no-animation"])
        capsys.readouterr()  # the run's own report, not the next row's configuration
        summary = json.loads((out / "summary.json").read_text())
        assert summary["status"] == row["status"]
        for name, path in SUMMARY_PATHS.items():
            assert row[name] == _at(summary, path), name
    # the short spec reaches the catch and its absorb, so these columns were compared
    assert any(row["outcome"] is not None for row in rows)
    assert any(row["impact_relative_velocity_m_s"] is not None for row in rows)
    assert any(row["absorb_status"] is not None for row in rows)


def test_the_table_records_its_schema_version(reference: Path) -> None:
    schema = pq.read_schema(reference / "runs.parquet")
    assert schema.metadata[SCHEMA_KEY] == str(SCHEMA_VERSION).encode()
    assert json.loads((reference / "summary.json").read_text())["table_schema_version"] == (
        SCHEMA_VERSION
    )


def _as_version_1(table: pa.Table) -> pa.Table:
    """The same rows in the columns before the outcome (schema version 1, no metadata)."""
    new = [name for name in table.column_names if name.startswith(("outcome", "impact_"))]
    new += ["absorb_status", "absorb_mu_required"]
    old = table.drop_columns(new).replace_schema_metadata(None)
    names = [
        "min_clearance_m" if n == "min_clearance_before_contact_m" else n for n in old.column_names
    ]
    return old.rename_columns(names)


def test_resume_refuses_a_finished_table_of_another_schema(
    spec_file: Path, reference: Path, tmp_path: Path
) -> None:
    out = tmp_path / "old"
    shutil.copytree(reference, out)
    pq.write_table(_as_version_1(_table(reference)), out / "runs.parquet")
    spec = parse_spec(tomllib.loads(spec_file.read_text()))
    with pytest.raises(CampaignError, match=r"version 1 \(none recorded\).*\+outcome") as err:
        CampaignFolder(out, spec, resume=True)
    assert str(err.value).startswith("--resume: ") and "-min_clearance_m" in str(err.value)


def test_resume_refuses_parts_of_another_schema(
    spec_file: Path, reference: Path, tmp_path: Path
) -> None:
    spec = parse_spec(tomllib.loads(spec_file.read_text()))
    out = tmp_path / "c"
    folder = CampaignFolder(out, spec, resume=False)
    folder.append(_table(reference).slice(0, 2).to_pylist())
    (part,) = folder.parts.glob("part-*.parquet")
    pq.write_table(_as_version_1(pq.read_table(part)), part)
    with pytest.raises(CampaignError, match="campaign table version 1"):
        CampaignFolder(out, spec, resume=True).done()


def test_a_run_that_raises_is_an_error_row(scheduler: str, tmp_path: Path) -> None:
    spec = parse_spec(tomllib.loads(short_spec(runs=4)))
    result = run_campaign(spec, tmp_path / "err", scheduler=scheduler, runner=raising_runner)
    rows = result.table.to_pylist()
    assert [r["status"] == "error" for r in rows] == [False, True, False, True]
    assert rows[1]["message"] == "ValueError: synthetic failure of run 1"
    assert rows[1]["t_f"] is None and rows[0]["t_f"] == 0.5
    assert result.errors == 2
    assert result.summary["success"]["finished"] == 2
    assert result.summary["first_error"] == "ValueError: synthetic failure of run 1"


def test_a_dead_worker_is_retried_then_recorded(scheduler: str, tmp_path: Path) -> None:
    """Run 1 kills its worker once (retried, then fine); run 2 every time (retries = 1)."""
    spec = parse_spec(tomllib.loads(short_spec(runs=4, retries=1)))
    result = run_campaign(spec, tmp_path / "dead", scheduler=scheduler, runner=dying_runner)
    rows = result.table.to_pylist()
    assert [r["index"] for r in rows] == [0, 1, 2, 3]
    assert rows[1]["status"] != "error" and rows[1]["attempts"] == 2
    assert rows[2]["status"] == "error" and "KilledWorker" in rows[2]["message"]
    assert rows[2]["attempts"] == 2
    assert rows[0]["attempts"] == rows[3]["attempts"] == 1
    assert result.retried == 2
    quick = run_campaign(spec, tmp_path / "quick", scheduler=scheduler, runner=quick_runner)
    same = [c for c in rows[0] if c not in (*TIMING_COLUMNS, "status", "message", "t_f")]
    assert quick.table.select(same).equals(result.table.select(same))


def test_unreachable_scheduler_fails_fast(
    spec_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    t0 = time.perf_counter()
    code = main(
        [
            "campaign",
            str(spec_file),
            "--scheduler",
            "tcp://127.0.0.1:9",
            "--connect-timeout",
            "2",
            "--out",
            "/nonexistent-campaign-never-written",
        ]
    )
    assert code == 2
    assert time.perf_counter() - t0 < 15.0
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("error: --scheduler: cannot reach tcp://127.0.0.1:9 within 2 s")


@pytest.mark.parametrize(
    ("args", "field"),
    [(["--scheduler", "127.0.0.1:8786"], "--scheduler"), (["--workers", "0"], "--workers")],
)
def test_bad_cluster_options(
    spec_file: Path,
    tmp_path: Path,
    args: list[str],
    field: str,
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["campaign", str(spec_file), "--out", str(tmp_path / "c"), *args]) == 2
    assert capsys.readouterr().err.startswith(f"error: {field}: ")
    assert not (tmp_path / "c").exists()


def test_bad_spec_is_one_line_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = tmp_path / "bad.toml"
    spec.write_text(short_spec().replace("sigma = 0.05", "sigma = -0.05"))
    assert main(["campaign", str(spec), "--out", str(tmp_path / "c")]) == 2
    assert capsys.readouterr().err == "error: parameters.dough.mass.sigma: must be > 0, got -0.05\n"


def test_out_is_never_a_users_folder(spec_file: Path, scheduler: str, tmp_path: Path) -> None:
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("precious")
    spec = parse_spec(tomllib.loads(spec_file.read_text()))
    with pytest.raises(OutputError, match="not a tosscatch campaign"):
        run_campaign(spec, mine, scheduler=scheduler, runner=quick_runner)
    assert (mine / "thesis.tex").read_text() == "precious"


def test_a_finished_campaign_replaces_an_earlier_one(
    spec_file: Path, scheduler: str, tmp_path: Path
) -> None:
    out = tmp_path / "c"
    spec = parse_spec(tomllib.loads(spec_file.read_text()))
    run_campaign(spec, out, scheduler=scheduler, runner=raising_runner)
    result = run_campaign(spec, out, scheduler=scheduler, runner=quick_runner)
    assert result.errors == 0
    assert json.loads((out / "summary.json").read_text())["counts"].get("error") is None
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c"]


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM], ids=["SIGKILL", "SIGTERM"])
def test_a_killed_campaign_resumes(
    reference: Path, scheduler: str, tmp_path: Path, sig: signal.Signals
) -> None:
    """Kill the command once a part is on disk (SIGTERM: it stops cleanly with 143);
    --resume finishes it. Row i does not depend on the number of runs, so the first rows
    equal the reference's.
    """
    runs = 16
    spec_path = tmp_path / "long.toml"
    spec_path.write_text(short_spec(runs=runs))
    out = tmp_path / "killed"
    parts = tmp_path / ".killed.campaign-partial" / "parts"
    command = [sys.executable, "-m", "tosscatch.cli", "campaign", str(spec_path)]
    proc = subprocess.Popen(
        [*command, "--out", str(out), "--scheduler", scheduler],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 60.0
        while not any(parts.glob("part-*.parquet")) and time.monotonic() < deadline:
            assert proc.poll() is None, "the campaign ended before it could be killed"
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, sig)
        _, err = proc.communicate(timeout=30)
    if sig == signal.SIGTERM:
        assert proc.returncode == 143
        assert "continue with" in err and "--resume" in err
    assert not out.exists()
    spec = parse_spec(tomllib.loads(spec_path.read_text()))
    result = run_campaign(spec, out, scheduler=scheduler, resume=True)
    assert 0 < result.ran < runs
    assert result.table.column("index").to_pylist() == list(range(runs))
    first = _without_timing(result.table.slice(0, RUNS))
    assert first.equals(_without_timing(_table(reference)))


def test_a_scheduler_without_workers_is_an_error_not_a_hang(tmp_path: Path) -> None:
    cluster = local_cluster(0)
    try:
        spec = parse_spec(tomllib.loads(short_spec(runs=2)))
        t0 = time.perf_counter()
        with pytest.raises(CampaignError, match="--scheduler: no worker joined"):
            run_campaign(
                spec, tmp_path / "c", scheduler=cluster.scheduler_address, connect_timeout=1.0
            )
        assert time.perf_counter() - t0 < 10.0
    finally:
        cluster.close()
    assert not (tmp_path / "c").exists() and not (tmp_path / ".c.campaign-partial").exists()
