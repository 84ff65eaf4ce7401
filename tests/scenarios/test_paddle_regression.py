"""The default paddle run reproduces the summary stored before the scenario became a package.

``tests/data/paddle_default_summary.json`` is the ``summary.json`` of ``tosscatch paddle``
with the defaults, written before the redesign (timing keys ``created_utc`` and
``package_version`` removed). Every numeric leaf must agree to 1e-9 (relative above 1) and
every key must exist; the notes are prose that follows the data and is not compared. The
default run takes about 12-20 s, so it runs once per module.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest

from tosscatch.io.run_folder import to_jsonable
from tosscatch.scenarios.paddle import paddle_summary, run_paddle

STORED = Path(__file__).parent.parent / "data" / "paddle_default_summary.json"
#: Added by ``io.run_folder.write_run`` (the marker and the scenario name), not the scenario.
WRITTEN_BY_RUN_FOLDER = {"scenario", "package"}


def _leaves(value: Any, path: str = "") -> dict[str, Any]:
    if isinstance(value, dict):
        out: dict[str, Any] = {}
        for k, v in value.items():
            out.update(_leaves(v, f"{path}.{k}"))
        return out
    if isinstance(value, list):
        out = {}
        for i, v in enumerate(value):
            out.update(_leaves(v, f"{path}[{i}]"))
        return out or {path: []}
    return {path: value}


@pytest.fixture(scope="module")
def summaries() -> tuple[dict[str, Any], dict[str, Any]]:
    stored = json.loads(STORED.read_text())
    for key in WRITTEN_BY_RUN_FOLDER:
        stored.pop(key)
    return stored, to_jsonable(paddle_summary(run_paddle()))


def test_default_summary_has_the_stored_keys(summaries) -> None:
    stored, new = summaries
    old_keys = {k for k in _leaves(stored) if not k.startswith(".notes")}
    new_keys = {k for k in _leaves(new) if not k.startswith(".notes")}
    assert old_keys == new_keys


def test_default_summary_numbers_are_unchanged(summaries) -> None:
    stored, new = summaries
    old, now = _leaves(stored), _leaves(new)
    compared = 0
    for key, a in old.items():
        if key.startswith(".notes"):
            continue
        b = now[key]
        if isinstance(a, bool) or a is None or isinstance(a, str) or a == []:
            assert a == b, key
        else:
            assert isinstance(b, (int, float)) and not isinstance(b, bool), key
            assert math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-9), (key, a, b)
            compared += 1
    assert compared > 100  # the numeric leaves were reached (747 today), not skipped
