"""Configuration overrides: unknown keys are named, types are coerced, nothing else changes."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from tosscatch.config import apply_overrides, load_toml, to_dict
from tosscatch.errors import ConfigError


@dataclasses.dataclass(frozen=True)
class _Gains:
    k_p: float = 1.0
    k_d: float = 2.0


@dataclasses.dataclass(frozen=True)
class _Config:
    name: str = "demo"
    steps: int = 10
    twist: tuple[float, ...] = (0.0, 0.0, 3.0)
    gains: _Gains = dataclasses.field(default_factory=_Gains)
    limit: float | None = None


def test_overrides_nested_and_coerced(tmp_path: Path) -> None:
    path = tmp_path / "c.toml"
    path.write_text("steps = 3\ntwist = [1, 2, 3]\nlimit = 4\n[gains]\nk_d = 5\n")
    cfg = apply_overrides(_Config(), load_toml(path))
    assert cfg.steps == 3
    assert cfg.twist == (1.0, 2.0, 3.0) and all(isinstance(v, float) for v in cfg.twist)
    assert cfg.gains == _Gains(k_p=1.0, k_d=5.0)
    assert cfg.limit == 4.0
    assert cfg.name == "demo"
    assert to_dict(cfg)["gains"]["k_d"] == 5.0


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        ({"stepz": 3}, "stepz"),
        ({"gains": {"kp": 1.0}}, "gains.kp"),
        ({"steps": 1.5}, "steps"),
        ({"gains": {"k_p": "fast"}}, "gains.k_p"),
        ({"gains": 3}, "gains"),
        ({"twist": "abc"}, "twist"),
    ],
)
def test_bad_overrides_name_the_key(overrides: dict, field: str) -> None:
    with pytest.raises(ConfigError) as info:
        apply_overrides(_Config(), overrides)
    assert info.value.field == field


def test_unknown_key_lists_valid_keys() -> None:
    with pytest.raises(ConfigError, match="valid keys here are: gains, limit, name, steps, twist"):
        apply_overrides(_Config(), {"nope": 1})


def test_missing_or_invalid_toml(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="no such file"):
        load_toml(tmp_path / "absent.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("a = [1,\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_toml(bad)
