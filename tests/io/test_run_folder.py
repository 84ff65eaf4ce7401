"""Run folders are written atomically: complete or absent, and an older run survives."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from tosscatch.errors import OutputError
from tosscatch.io import check_writable, to_jsonable, write_run


def _figures(folder: Path) -> None:
    (folder / "fig.png").write_bytes(b"\x89PNG")


def test_complete_run_folder(tmp_path: Path) -> None:
    out = write_run(
        tmp_path / "run",
        scenario="demo",
        summary={"status": "ok", "x": np.float64(1.5), "v": np.arange(3)},
        trajectories={"t": np.linspace(0, 1, 5)},
        figures=_figures,
        animation=False,
    )
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["x"] == 1.5 and summary["v"] == [0, 1, 2]
    assert summary["scenario"] == "demo" and "package_version" in summary
    assert np.allclose(np.load(out / "trajectories.npz")["t"], np.linspace(0, 1, 5))
    assert (out / "figures" / "fig.png").is_file()
    assert [p.name for p in tmp_path.iterdir()] == ["run"]  # no temporary folder left


def test_failure_keeps_the_old_run_and_leaves_nothing_half_written(tmp_path: Path) -> None:
    out = tmp_path / "run"
    summary = {"status": "ok", "n": 1}
    write_run(out, scenario="demo", summary=summary, trajectories={}, animation=False)

    def broken(folder: Path) -> None:
        (folder / "half.png").write_bytes(b"")
        raise RuntimeError("figure failed")

    with pytest.raises(RuntimeError, match="figure failed"):
        write_run(out, scenario="demo", summary={"n": 2}, trajectories={}, figures=broken)
    assert json.loads((out / "summary.json").read_text())["n"] == 1
    assert not (out / "figures").exists()
    assert [p.name for p in tmp_path.iterdir()] == ["run"]


def test_replacing_a_run_replaces_it_whole(tmp_path: Path) -> None:
    out = tmp_path / "run"
    write_run(out, scenario="a", summary={}, trajectories={}, figures=_figures, animation=False)
    write_run(out, scenario="b", summary={}, trajectories={}, animation=False)
    assert json.loads((out / "summary.json").read_text())["scenario"] == "b"
    assert not (out / "figures").exists()


def test_unwritable_destinations_are_refused(tmp_path: Path) -> None:
    afile = tmp_path / "file"
    afile.write_text("x")
    with pytest.raises(OutputError) as info:
        check_writable(afile)
    assert info.value.field == "--out"
    if os.geteuid() != 0:  # root can write anywhere; the permission case needs a normal user
        locked = tmp_path / "locked"
        locked.mkdir(mode=0o500)
        with pytest.raises(OutputError):
            check_writable(locked / "run")


def test_to_jsonable_handles_numpy_and_non_finite() -> None:
    value = {"a": np.array([[1.0, np.nan]]), "b": np.int64(3), "c": (np.bool_(True), np.inf)}
    assert to_jsonable(value) == {"a": [[1.0, None]], "b": 3, "c": [True, None]}
