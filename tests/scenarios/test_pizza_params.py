"""The pizza parameters' ranges: documented once, enforced under the key, defaults inside."""

from __future__ import annotations

import dataclasses
import math

import pytest

from tosscatch.errors import ConfigError
from tosscatch.scenarios.pizza import PizzaConfig
from tosscatch.scenarios.pizza import config as pizza_params
from tosscatch.scenarios.pizza.config import MAX_CATCH_STEPS, MAX_TOSS_STEPS, RANGES


def _replace(config: object, key: str, value: object) -> object:
    head, _, rest = key.partition(".")
    if not rest:
        return dataclasses.replace(config, **{head: value})  # type: ignore[type-var]
    return dataclasses.replace(config, **{head: _replace(getattr(config, head), rest, value)})  # type: ignore[type-var]


def _default(key: str) -> object:
    value: object = PizzaConfig()
    for part in key.split("."):
        value = getattr(value, part)
    return value


def test_every_range_is_stated_in_the_parameter_docs() -> None:
    doc = pizza_params.__doc__ or ""
    rows = {line.split()[0]: line for line in doc.splitlines() if line and line.split()}
    for key, (lo, hi, _) in RANGES.items():
        assert key in rows, key
        if key in ("q0", "seed"):
            continue
        if isinstance(lo, int) and isinstance(hi, int):
            assert f"{lo} ... {hi}" in rows[key], key
        else:
            assert f"[{lo:g}, {hi:g}]" in rows[key], key


@pytest.mark.parametrize("key", sorted(RANGES))
def test_defaults_lie_inside_and_values_outside_are_refused_naming_the_key(key: str) -> None:
    lo, hi, _ = RANGES[key]
    default = _default(key)
    values = default if isinstance(default, tuple) else (default,)
    assert all(lo <= x <= hi for x in values), key  # type: ignore[operator]
    integer = isinstance(lo, int) and isinstance(hi, int)
    outside = [hi + 1, lo - 1] if integer else [hi * 1.5 + 1.0, lo - 0.5 * abs(lo) - 1e-3]
    for bad in outside:
        value = tuple([bad] * len(default)) if isinstance(default, tuple) else bad
        with pytest.raises(ConfigError) as info:
            _replace(PizzaConfig(), key, value).validate()  # type: ignore[attr-defined]
        assert info.value.field.split("[")[0] == key


def test_the_step_budgets_of_the_defaults_and_beyond() -> None:
    from tosscatch.scenarios.pizza import paper_preset

    # the paper's toss law (the budget bounds its loop; the planned default is 500 x 1 steps)
    planned = PizzaConfig().toss
    assert math.ceil(planned.max_duration * planned.control_rate) * planned.substeps == 500
    cfg = paper_preset().validate()
    toss, catch = cfg.toss, cfg.catch
    assert math.ceil(toss.max_duration * toss.control_rate) * toss.substeps == 1000
    assert math.ceil(catch.max_flight_time * catch.control_rate) == 2000
    assert MAX_TOSS_STEPS == MAX_CATCH_STEPS == 100_000
    # exactly at the budget is accepted, one tick more is refused under the changed key
    at = _replace(cfg, "toss.substeps", 200)
    assert at.validate() is at  # type: ignore[attr-defined]
    over = _replace(cfg, "toss.max_duration", 0.501)
    with pytest.raises(ConfigError) as info:
        _replace(over, "toss.substeps", 200).validate()  # type: ignore[attr-defined]
    assert info.value.field == "toss.max_duration"
    with pytest.raises(ConfigError, match="100000") as info:
        _replace(cfg, "catch.control_rate", 50_001.0).validate()  # type: ignore[attr-defined]
    assert info.value.field == "catch.control_rate"


def test_the_camera_radius_noise_is_checked_against_the_dough_it_measures() -> None:
    small = _replace(PizzaConfig(), "dough.radius", 0.015)
    with pytest.raises(ConfigError) as info:
        small.validate()  # type: ignore[attr-defined]
    assert info.value.field == "dough.radius"  # the key the user changed
    noisy = _replace(PizzaConfig(), "camera.sigma_radius", 0.02)
    with pytest.raises(ConfigError) as info:
        noisy.validate()  # type: ignore[attr-defined]
    assert info.value.field == "camera.sigma_radius"
    assert _replace(PizzaConfig(), "camera.sigma_radius", 0.015).validate()  # type: ignore[attr-defined]
