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
    # exit 1: the paper's toss needs more friction than the fingers have, so the headline
    # is the toss's failure (the catch's own status is in catch.status)
    assert main(["pizza", "--preset", "paper", "--out", str(out), "--seed", "1"]) == 1
    return out


def test_run_folder_contents(run_dir: Path) -> None:
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["scenario"] == "pizza"
    assert summary["status"] == "toss_friction_exceeded"
    assert summary["toss"]["status"] == "friction_exceeded"
    # the paper's toss enforces no limits; its stop catch does not hold the dough either
    assert summary["catch"]["status"] == "caught"  # the geometric catch at t_f
    assert summary["catch"]["outcome"] == "limits_exceeded"
    assert summary["catch"]["mode"] == "stop" and summary["catch"]["impact"]["energy"] > 0.0
    assert summary["seed"] == 1
    assert summary["params"]["seed"] == 1
    assert summary["params"]["preset"] == "paper" and summary["params"]["toss"]["mode"] == "paper"
    assert summary["params"]["toss"]["h_d"] == 0.5 and summary["params"]["toss"]["n_d"] == 5.0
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


def test_a_toml_preset_is_the_cli_preset(tmp_path: Path) -> None:
    """``preset = "paper"`` in the file selects the same defaults as ``--preset paper``; keys
    beside it override them; the CLI's preset wins over the file's."""
    import argparse

    from tosscatch.commands import pizza

    cfg = tmp_path / "p.toml"
    cfg.write_text('preset = "paper"\n[toss]\nn_d = 4.0\n')
    seen: dict[str, object] = {}

    def fake_run(config: object, progress: object = None) -> None:
        seen["config"] = config
        raise KeyboardInterrupt  # stop before any work

    parser = argparse.ArgumentParser()
    pizza.add_arguments(parser)
    import tosscatch.scenarios.pizza as package

    for argv, mode, n_d in (
        (["--config", str(cfg)], "paper", 4.0),
        (["--config", str(cfg), "--preset", "default"], "planned", 4.0),
    ):
        args = parser.parse_args([*argv, "--out", str(tmp_path / "never"), "--no-animation"])
        old = package.run_pizza
        package.run_pizza = fake_run  # type: ignore[assignment]
        try:
            with pytest.raises(KeyboardInterrupt):
                pizza.run(args)
        finally:
            package.run_pizza = old
        config = seen["config"]
        assert config.toss.mode == mode and config.toss.n_d == n_d  # type: ignore[attr-defined]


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


def test_printed_config_reproduces_the_run(
    run_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["pizza", "--preset", "paper", "--print-config"]) == 0  # as run_dir was run
    cfg = tmp_path / "printed.toml"
    cfg.write_text(capsys.readouterr().out)
    out = tmp_path / "again"
    assert main(["pizza", "--config", str(cfg), "--out", str(out), "--seed", "1"]) == 1
    apart_from_timing = ("timing", "created_utc")
    first, again = (json.loads((d / "summary.json").read_text()) for d in (run_dir, out))
    for key in apart_from_timing:
        first.pop(key), again.pop(key)
    assert again == first
    with np.load(run_dir / "trajectories.npz") as a, np.load(out / "trajectories.npz") as b:
        assert a.files == b.files
        for name in a.files:
            assert np.array_equal(a[name], b[name]), name
