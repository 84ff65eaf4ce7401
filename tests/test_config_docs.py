"""``--print-config``: every key documented, the printed TOML reproduces the configuration;
scalar gains; one TOML file for ``tosscatch toss`` and ``tosscatch pizza``."""

from __future__ import annotations

import dataclasses
import inspect
import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

from tosscatch.cli import main
from tosscatch.config import apply_overrides, config_keys, undocumented
from tosscatch.errors import ConfigError
from tosscatch.scenarios.paddle import PaddleConfig, run_paddle
from tosscatch.scenarios.paddle.parameters import PADDLE_PARAMETERS
from tosscatch.scenarios.pizza import PizzaConfig, run_pizza
from tosscatch.scenarios.pizza.config import PizzaParams
from tosscatch.scenarios.pizza.parameters import PIZZA_PARAMETERS


@pytest.mark.parametrize(
    ("config", "docs"),
    [(PizzaConfig(), PIZZA_PARAMETERS), (PaddleConfig(), PADDLE_PARAMETERS)],
)
def test_every_key_has_meaning_unit_and_source(config: object, docs: dict) -> None:
    assert undocumented(config, docs) == []
    assert set(docs) == set(config_keys(config)), "rows for keys that do not exist"
    for key, doc in docs.items():
        assert doc.meaning and doc.source, key
        value = dict(zip(config_keys(config), _leaves(config), strict=True))[key]
        if isinstance(value, (float, tuple)) and not isinstance(value, bool):
            assert doc.unit, f"{key}: a number without a unit (use '-' for a pure number)"


def _leaves(config: object) -> list[object]:
    out: list[object] = []
    for f in dataclasses.fields(config):  # type: ignore[arg-type]
        value = getattr(config, f.name)
        out += _leaves(value) if dataclasses.is_dataclass(value) else [value]
    return out


def _printed(capsys: pytest.CaptureFixture[str], *argv: str) -> str:
    assert main([*argv, "--print-config"]) == 0
    return capsys.readouterr().out


@pytest.mark.parametrize(
    ("command", "defaults"),
    [
        ("pizza", PizzaConfig().validate()),  # printed resolved: q0 is the arm's toss start
        ("toss", PizzaParams().validate()),
        ("paddle", PaddleConfig().validate()),
    ],
)
def test_printed_config_reads_back_to_the_defaults(
    command: str, defaults: object, capsys: pytest.CaptureFixture[str]
) -> None:
    text = _printed(capsys, command)
    data = tomllib.loads(text)
    keys = config_keys(defaults)
    unset = [k for k in keys if _value(defaults, k) is None]  # TOML has no null: commented out
    assert sorted(set(keys) - set(unset)) == sorted(_dotted(data, leaves=set(keys)))
    assert all(f"# {k.rsplit('.', 1)[-1]} = (not set)" in text for k in unset)
    assert apply_overrides(type(defaults)(), data) == defaults
    for key in config_keys(defaults):  # each key preceded by its unit line
        assert f"unit: {(PIZZA_PARAMETERS | PADDLE_PARAMETERS)[key].unit or 'none'}" in text


def _dotted(data: dict, prefix: str = "", leaves: set[str] | None = None) -> list[str]:
    """Dotted keys of a TOML document; a table that is a key's value (a mapping) is a leaf."""
    keys: list[str] = []
    for k, v in data.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and key not in (leaves or set()):
            keys += _dotted(v, f"{key}.", leaves)
        else:
            keys.append(key)
    return keys


def _value(config: object, key: str) -> object:
    for part in key.split("."):
        config = getattr(config, part)
    return config


def test_printed_config_carries_the_overrides(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text("[catch]\nk_p = 31.5\n[dough]\nmass = 0.35\n")
    data = tomllib.loads(_printed(capsys, "pizza", "--config", str(cfg)))
    assert data["catch"]["k_p"] == 31.5 and data["dough"]["mass"] == 0.35
    assert (
        apply_overrides(PizzaConfig(), data)
        == apply_overrides(PizzaConfig(), tomllib.loads(cfg.read_text())).validate()
    )  # printed resolved (q0 is the arm's toss start)


def _toss_summary(tmp_path: Path, name: str, toml: str) -> dict:
    cfg = tmp_path / f"{name}.toml"
    cfg.write_text(toml)
    out = tmp_path / name
    assert main(["toss", "--config", str(cfg), "--out", str(out), "--no-animation"]) == 0
    return json.loads((out / "summary.json").read_text())


def test_scalar_gain_is_that_scalar_times_identity(tmp_path: Path) -> None:
    matrix = "[" + ", ".join(str([80.0 * (i == j) for j in range(6)]) for i in range(6)) + "]"
    scalar = _toss_summary(tmp_path, "scalar", "[toss]\nK_d = 80\n")
    full = _toss_summary(tmp_path, "matrix", f"[toss]\nK_d = {matrix}\n")
    default = _toss_summary(tmp_path, "default", "")
    assert scalar["parameters"]["toss"]["K_d"] == full["parameters"]["toss"]["K_d"]
    assert scalar["toss"] == full["toss"]  # the same run, number for number
    assert scalar["toss"]["release_time"] != default["toss"]["release_time"]  # K_d acts


def test_scalar_gain_where_no_matrix_is_expected_is_still_refused() -> None:
    with pytest.raises(ConfigError, match=r"toss\.twist_perturbation"):
        apply_overrides(PizzaParams(), {"toss": {"twist_perturbation": 1.0}})


def test_toss_reads_a_pizza_config_and_names_what_it_ignores(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pizza = _toss_summary(tmp_path, "pizza", "seed = 4\n[catch]\nk_p = 30\n[toss]\nh_d = 0.45\n")
    note = capsys.readouterr().err
    assert "ignoring" in note and "seed" in note and "catch" in note
    assert len([line for line in note.splitlines() if "ignoring" in line]) == 1
    toss_only = _toss_summary(tmp_path, "toss_only", "[toss]\nh_d = 0.45\n")
    assert pizza["toss"] == toss_only["toss"]
    assert pizza["parameters"]["toss"]["h_d"] == 0.45


def test_toss_refuses_a_typo_in_a_section_it_ignores(tmp_path: Path) -> None:
    cfg = tmp_path / "typo.toml"
    cfg.write_text("[catch]\nk_pp = 30\n")
    assert main(["toss", "--config", str(cfg), "--out", str(tmp_path / "o")]) == 2
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    ("run", "config", "section"),
    [(run_pizza, PizzaConfig(), "toss"), (run_paddle, PaddleConfig(), "experiment")],
)
def test_a_dict_in_a_section_is_a_config_error_naming_it(
    run: object, config: object, section: str
) -> None:
    bad = dataclasses.replace(config, **{section: {"h_d": 0.6}})  # type: ignore[type-var]
    with pytest.raises(ConfigError, match=rf"^{section}: .*apply_overrides"):
        run(bad)  # type: ignore[operator]


def test_apply_overrides_is_the_way_to_change_a_nested_key() -> None:
    config = apply_overrides(PizzaConfig(), {"toss": {"h_d": 0.6}, "catch": {"k_p": 30}})
    assert config.toss.h_d == 0.6 and config.catch.k_p == 30.0
    assert config.toss.K_d == PizzaConfig().toss.K_d
    assert np.array_equal(config.toss.K_d_matrix, 95.0 * np.eye(6))


def test_both_scenario_results_read_alike() -> None:
    from tosscatch.scenarios.paddle.run import PaddleRun
    from tosscatch.scenarios.pizza import PizzaResult

    pizza_fields = {f.name for f in dataclasses.fields(PizzaResult)}
    assert "status" in pizza_fields and isinstance(PizzaResult.ok, property)
    assert isinstance(PaddleRun.status, property) and isinstance(PaddleRun.ok, property)
    for cls in (PizzaResult, PaddleRun):
        assert callable(cls.write)
        assert list(inspect.signature(cls.write).parameters) == ["self", "folder", "animation"]
