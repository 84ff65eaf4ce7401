"""Run folders are written atomically: complete or absent, and an older run survives."""

from __future__ import annotations

import contextlib
import json
import os
import time
from pathlib import Path

import numpy as np
import pytest

from tosscatch.errors import OutputError
from tosscatch.io import check_writable, clean_leftovers, is_run_folder, to_jsonable, write_run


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


# -- what a run may replace -----------------------------------------------------------------


def _earlier_run(path: Path) -> Path:
    return write_run(
        path, scenario="demo", summary={"n": 1}, trajectories={}, figures=_figures, animation=False
    )


def test_a_run_folder_is_recognised_by_its_marker_and_its_contents(tmp_path: Path) -> None:
    run = _earlier_run(tmp_path / "run")
    assert is_run_folder(run)
    assert json.loads((run / "summary.json").read_text())["package"] == "tosscatch"
    (run / "figures" / "notes.txt").write_text("mine")
    assert not is_run_folder(run)  # a user's file inside: no longer only a run
    (run / "figures" / "notes.txt").unlink()
    (run / "thesis.txt").write_text("mine")
    assert not is_run_folder(run)
    (run / "thesis.txt").unlink()
    summary = json.loads((run / "summary.json").read_text())
    del summary["package"]
    (run / "summary.json").write_text(json.dumps(summary))
    assert is_run_folder(run)  # written before the marker: scenario, version and date
    del summary["created_utc"]
    (run / "summary.json").write_text(json.dumps(summary))
    assert not is_run_folder(run)
    (run / "summary.json").write_text("[1, 2]")
    assert not is_run_folder(run)
    (run / "summary.json").write_bytes(b"\xff\xfe")
    assert not is_run_folder(run)


def _tree(root: Path) -> dict[str, bytes | None]:
    return {
        str(p.relative_to(root)): (p.read_bytes() if p.is_file() else None)
        for p in sorted(root.rglob("*"))
    }


def test_a_folder_with_user_files_is_refused_and_kept(tmp_path: Path) -> None:
    out = tmp_path / "d"
    out.mkdir()
    (out / "thesis.txt").write_text("four years")
    before = _tree(tmp_path)
    with pytest.raises(OutputError, match="is not a tosscatch run folder") as info:
        write_run(out, scenario="demo", summary={}, trajectories={}, animation=False)
    assert info.value.field == "--out"
    assert _tree(tmp_path) == before


def test_empty_folder_and_earlier_run_are_replaced(tmp_path: Path) -> None:
    empty = tmp_path / "empty"
    empty.mkdir()
    write_run(empty, scenario="demo", summary={"n": 2}, trajectories={}, animation=False)
    assert json.loads((empty / "summary.json").read_text())["n"] == 2
    run = _earlier_run(tmp_path / "run")
    write_run(run, scenario="demo", summary={"n": 3}, trajectories={}, animation=False)
    assert json.loads((run / "summary.json").read_text())["n"] == 3
    assert sorted(p.name for p in tmp_path.iterdir()) == ["empty", "run"]


@pytest.mark.parametrize("where", [".", "", "..", "/", "~"])
def test_the_current_directory_its_ancestors_root_and_home_are_never_replaced(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, where: str
) -> None:
    home = tmp_path / "home"
    cwd = home / "work"
    cwd.mkdir(parents=True)
    monkeypatch.setenv("HOME", str(home))
    monkeypatch.chdir(cwd)
    before = _tree(tmp_path)
    with pytest.raises(OutputError) as info:
        check_writable(where)
    assert info.value.field == "--out"
    assert _tree(tmp_path) == before


def test_paths_that_cannot_be_written_are_refused_before_any_work(tmp_path: Path) -> None:
    for bad in ("/proc/x", "/sys/x", str(tmp_path / ("a" * 300)), str(tmp_path / ("b" * 240))):
        with pytest.raises(OutputError) as info:
            check_writable(bad)
        assert info.value.field == "--out"
    assert list(tmp_path.iterdir()) == []  # the probe leaves nothing behind
    assert check_writable(tmp_path / ("c" * 200)) == tmp_path / ("c" * 200)


def test_leftovers_of_killed_runs_are_cleaned_by_the_next_run(tmp_path: Path) -> None:
    out = tmp_path / "run"
    _earlier_run(out)
    dead = tmp_path / ".run.partial-999999999-abcdefgh"  # no such process
    legacy = tmp_path / ".run.partial-x1y2z3"  # written before the PID was in the name
    alive = tmp_path / f".run.partial-{os.getppid()}-abcdefgh"  # a live writer's: kept
    other = tmp_path / ".other.partial-999999999-abcdefgh"  # another destination's: kept
    for folder in (dead, legacy, alive, other):
        folder.mkdir()
        (folder / "trajectories.npz").write_bytes(b"half")
    write_run(out, scenario="demo", summary={"n": 2}, trajectories={}, animation=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([alive.name, other.name, "run"])


def test_an_old_run_parked_by_a_killed_swap_is_restored(tmp_path: Path) -> None:
    out = tmp_path / "run"
    parked = _earlier_run(tmp_path / "parked")
    os.replace(parked, tmp_path / ".run.old-999999999-abcdefgh")  # killed between renames
    assert clean_leftovers(out) == []
    assert json.loads((out / "summary.json").read_text())["n"] == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_a_swallowed_interrupt_does_not_commit(tmp_path: Path) -> None:
    import signal

    from tosscatch.interrupt import Interrupted, handle_signals

    out = _earlier_run(tmp_path / "run")

    swallowed = []

    def figures(folder: Path) -> None:
        # as in a weakref callback: the exception is lost, the request is not
        with contextlib.suppress(Interrupted):
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.01)
        swallowed.append(True)

    with handle_signals(), pytest.raises(Interrupted) as info:
        write_run(out, scenario="demo", summary={"n": 2}, trajectories={}, figures=figures)
    assert swallowed and info.value.exit_code == 143
    assert json.loads((out / "summary.json").read_text())["n"] == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


@pytest.mark.parametrize("mask", [0o022, 0o077, 0o002])
def test_run_folders_get_the_permissions_of_the_users_umask(tmp_path: Path, mask: int) -> None:
    old = os.umask(mask)
    try:
        out = write_run(
            tmp_path / "run",
            scenario="demo",
            summary={"status": "ok"},
            trajectories={"t": np.zeros(2)},
            figures=_figures,
            animation=False,
        )
        plain = tmp_path / "plain"
        plain.mkdir()  # what the user's own mkdir gives
    finally:
        os.umask(old)
    assert out.stat().st_mode & 0o777 == plain.stat().st_mode & 0o777 == 0o777 & ~mask
    assert (out / "figures").stat().st_mode & 0o777 == 0o777 & ~mask
