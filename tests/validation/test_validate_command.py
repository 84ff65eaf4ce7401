"""``tosscatch validate`` and ``tosscatch pizza --validate``: files, exit codes, misuse.

Exit codes: 0 when MuJoCo agrees with every phase, 1 for a ``disagrees`` or ``unreliable``
verdict, 2 for misuse (one line ``error: <field>: <what>``), 143 on SIGTERM (and no
``validation.json`` is left behind).
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from validation_support import needed_mu, write_run

from tosscatch.cli import main

pytest.importorskip("mujoco")


def test_flat_run_agrees_and_writes_validation_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = write_run(tmp_path / "run", alpha=0.0)
    assert main(["validate", str(folder)]) == 0
    out = capsys.readouterr().out
    assert "MuJoCo validation" in out and "agrees" in out
    data = json.loads((folder / "validation.json").read_text())
    assert data["verdict"] == "agrees"
    assert set(data["phases"]) == {"toss", "flight", "catch"}
    assert data["thresholds"]["twist_relative"] == 0.01
    assert data["run"]["status"] == "caught"
    assert len(data["toss"]["release_twist_mujoco"]) == 6
    assert not list(folder.glob(".validation.*"))


def test_spinning_run_sweep_finds_the_closed_form_mu(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = write_run(tmp_path / "run", mu=2.0)
    code = main(["validate", str(folder), "--sweep-mu"])
    data = json.loads((folder / "validation.json").read_text())
    assert data["phases"]["catch"]["status"] == "unreliable"  # lands sliding at 1.8 m/s
    assert code == 1 and data["verdict"] == "unreliable"
    lowest = data["sweep_toss"]["lowest"]
    assert lowest == pytest.approx(needed_mu(40.0, 400.0), rel=0.05)
    assert data["sweep_catch"] is not None
    assert "lowest mu (toss)" in capsys.readouterr().out


def test_mu_option_replaces_the_runs_mu(tmp_path: Path) -> None:
    folder = write_run(tmp_path / "run", alpha=0.0)
    assert main(["validate", str(folder), "--mu", "0.3"]) == 0
    data = json.loads((folder / "validation.json").read_text())
    assert data["mu"] == 0.3 and data["mu_run"] == 2.0


@pytest.mark.parametrize(
    ("setup", "field"),
    [
        ("empty", "RUN_DIR"),
        ("no_key", "trajectories.npz: contact_index"),
        ("bad_mu", "--mu"),
    ],
)
def test_misuse_is_one_error_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], setup: str, field: str
) -> None:
    folder = tmp_path / "run"
    args = ["validate", str(folder)]
    if setup == "empty":
        folder.mkdir()
    else:
        write_run(folder)
    if setup == "no_key":
        with np.load(folder / "trajectories.npz") as npz:
            arrays = {k: npz[k] for k in npz.files if k != "contact_index"}
        np.savez(folder / "trajectories.npz", **arrays)
    if setup == "bad_mu":
        args += ["--mu", "-1"]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith(f"error: {field}:")
    assert not (folder / "validation.json").exists()


def test_without_mujoco_it_says_how_to_install_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    folder = write_run(tmp_path / "run")
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco raises ImportError
    assert main(["validate", str(folder)]) == 2
    err = capsys.readouterr().err
    assert "error: mujoco:" in err and "pip install 'tosscatch[mujoco]'" in err


def test_sigterm_exits_143_without_a_validation_file(tmp_path: Path) -> None:
    folder = write_run(tmp_path / "run")
    proc = subprocess.Popen(
        [sys.executable, "-m", "tosscatch.cli", "validate", str(folder), "--sweep-mu"],
        stderr=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        text=True,
    )
    assert proc.stderr is not None
    for line in proc.stderr:  # wait until the sweep runs
        if "sweep" in line:
            break
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 143
    assert not (folder / "validation.json").exists()


def test_pizza_validate_on_the_paper_preset_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The paper's toss (mu = 0.8; ours needs about 1.9) fails in MuJoCo as in ours."""
    out = tmp_path / "run"
    code = main(["pizza", "--preset", "paper", "--out", str(out), "--no-animation", "--validate"])
    data = json.loads((out / "validation.json").read_text())
    assert code == (0 if data["verdict"] == "agrees" else 1)
    toss = data["phases"]["toss"]
    assert (toss["ours"], toss["mujoco"], toss["status"]) == ("fails", "fails", "agrees")
    assert data["toss"]["relative_error"] > 0.01
    assert data["phases"]["flight"]["status"] == "agrees"
    assert data["flight"]["position_deviation"] < 0.002
    assert "MuJoCo validation" in capsys.readouterr().out
    with np.load(out / "trajectories.npz") as npz:
        n = npz["t"].size
        assert npz["V_tool_body"].shape == npz["V_dough_body"].shape == (n, 6)
        assert npz["phase"][int(npz["release_index"])] == 0
        assert npz["phase"][int(npz["contact_index"])] == 2
        # the recorded dough twist is the derivative of the recorded poses (flight samples)
        T, V = npz["T_world_dough"], npz["V_dough_body"]
        k = int(npz["release_index"]) + 20
        v_fd = (
            T[k, :3, :3].T
            @ (T[k + 1, :3, 3] - T[k - 1, :3, 3])
            / (npz["t"][k + 1] - npz["t"][k - 1])
        )
        assert np.allclose(v_fd, V[k, :3], atol=0.02)


def test_a_run_without_a_catch_validates_its_toss_only(tmp_path: Path) -> None:
    folder = write_run(tmp_path / "run", status="timeout")
    with np.load(folder / "trajectories.npz") as npz:
        arrays = {k: npz[k] for k in npz.files}
    arrays["contact_index"] = np.array(-1)
    np.savez(folder / "trajectories.npz", **arrays)
    assert main(["validate", str(folder)]) == 0
    data = json.loads((folder / "validation.json").read_text())
    assert set(data["phases"]) == {"toss"}
    assert data["flight"] is None and data["catch"] is None
