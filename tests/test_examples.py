"""The numbered examples stay runnable (they are documentation; physics is tested elsewhere)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parent.parent / "examples").glob("[0-9][0-9]_*.py"))


@pytest.mark.parametrize("script", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs(script: Path, tmp_path: Path) -> None:
    env = dict(os.environ, MPLBACKEND="Agg")
    res = subprocess.run(
        [sys.executable, str(script)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.strip(), "an example must show its result"


def test_example_03_shows_the_outlier_gates_working(tmp_path: Path) -> None:
    """Every injected gross outlier is rejected and no good frame is (the line it prints)."""
    script = next(p for p in EXAMPLES if p.stem.startswith("03_"))
    res = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    assert res.returncode == 0, res.stderr[-2000:]
    line = next(s for s in res.stdout.splitlines() if s.startswith("outliers injected"))
    injected, rejected = (int(w.strip(",")) for w in line.split() if w.strip(",").isdigit())
    assert injected >= 2 and rejected == injected
