"""``tosscatch pizza``: the run folder, the printed table, and clean failures on bad input."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from tosscatch.cli import main


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("pizza") / "run"
    # exit 1: the default (planned toss, matched catch) does not hold the dough yet: the
    # headline is the catch's failure (issue 14's checks: clearance, limits, absorb)
    assert main(["pizza", "--out", str(out), "--seed", "1"]) == 1
    return out


def test_run_folder_contents(run_dir: Path) -> None:
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["scenario"] == "pizza"
    assert summary["toss"]["status"] == "ok"
    assert summary["status"] == summary["catch"]["status"]
    assert summary["status"] in ("collided", "limits_exceeded", "not_held")
    assert summary["catch"]["mode"] == "matched"
    assert summary["seed"] == 1
    assert summary["params"]["seed"] == 1
    for name in ("fig2a_toss.png", "fig2b_catch.png"):
        assert (run_dir / "figures" / name).stat().st_size > 10_000
    with np.load(run_dir / "trajectories.npz") as npz:
        assert {"t", "q", "T_world_tool", "T_world_dough", "phase"} <= set(npz.files)
    assert (run_dir / "animation.html").is_file()
    assert "animation_error" not in summary


def test_table_is_printed(run_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from tosscatch.commands.pizza import print_table

    print_table(json.loads((run_dir / "summary.json").read_text()))
    out = capsys.readouterr().out
    assert "t_f (from toss start)" in out and "0.729" in out


def _no_summary(path: Path) -> bool:
    return not (path / "summary.json").exists()


def test_unknown_config_key_fails_cleanly(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[catch]\nk_q = 3.0\n")
    out = tmp_path / "run"
    assert main(["pizza", "--config", str(cfg), "--out", str(out)]) == 2
    assert "catch.k_q" in capsys.readouterr().err
    assert _no_summary(out)


def test_out_of_range_value_fails_cleanly(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[camera]\nsigma_p = -0.002\n")
    out = tmp_path / "run"
    assert main(["pizza", "--config", str(cfg), "--out", str(out)]) == 2
    assert "camera.sigma_p" in capsys.readouterr().err
    assert _no_summary(out)


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write anywhere")
def test_unwritable_output_fails_cleanly(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        assert main(["pizza", "--out", str(locked / "run")]) == 2
        assert "--out" in capsys.readouterr().err
        assert _no_summary(locked / "run")
    finally:
        locked.chmod(0o700)


def test_output_path_that_is_a_file_fails_cleanly(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    target = tmp_path / "file"
    target.write_text("x")
    assert main(["pizza", "--out", str(target)]) == 2
    assert "--out" in capsys.readouterr().err
