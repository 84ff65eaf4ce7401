"""The command line: help, info, and misuse reported without a traceback."""

from __future__ import annotations

import json
import subprocess
import sys


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "tosscatch.cli", *args], capture_output=True, text=True, timeout=120
    )


def test_info_reports_versions_and_models() -> None:
    res = _run("info", "--json")
    assert res.returncode == 0, res.stderr
    info = json.loads(res.stdout)
    assert info["dependencies"]["pinocchio"] != "not installed"
    assert info["models"]["rodyman_right_arm"]["joints"] == 7
    assert set(info["models"]["rodyman_right_arm"]["params"]) >= {"l0y", "l0z", "l1", "l2", "l3"}


def test_no_command_prints_help_and_fails() -> None:
    res = _run()
    assert res.returncode == 2
    assert "pizza" in res.stderr and "paddle" in res.stderr


def test_unknown_option_is_a_usage_error() -> None:
    res = _run("info", "--bogus")
    assert res.returncode == 2
    assert "Traceback" not in res.stderr


def test_info_lists_every_model_parameter_with_its_unit() -> None:
    res = _run("info", "--json")
    models = json.loads(res.stdout)["models"]
    for name, model in models.items():
        assert set(model["units"]) == set(model["params"]), name
        assert "?" not in model["units"].values(), (name, model["units"])
    units = models["rodyman_right_arm"]["units"]
    assert units["l1"] == "m" and units["m_hand"] == "kg" and units["gravity"] == "m/s^2"
    assert models["planar_2r"]["units"]["I1"] == "kg m^2"
    text = _run("info").stdout
    assert "--print-config" in text
