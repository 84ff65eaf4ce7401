"""The pizza pipeline's boundary and headline: one validation, no hidden failed phase."""

from __future__ import annotations

from typing import get_args

import pytest

from tosscatch.errors import ConfigError
from tosscatch.scenarios.pizza import PizzaParams, run_pizza
from tosscatch.scenarios.pizza.statuses import (
    TOSS_MODEL_FAILURES,
    CatchStatus,
    RunStatus,
    TossStatus,
    headline_status,
)


@pytest.mark.parametrize("wrong", [PizzaParams(), {"seed": 1}, "pizza.toml", 3])
def test_a_wrong_config_type_is_a_config_error_naming_it(wrong: object) -> None:
    with pytest.raises(ConfigError, match=rf"config.*{type(wrong).__name__}"):
        run_pizza(wrong)


def test_the_headline_is_caught_only_when_every_phase_succeeded() -> None:
    for toss in get_args(TossStatus):
        for catch in get_args(CatchStatus):
            status = headline_status(toss, catch)
            assert status in get_args(RunStatus)
            assert (status == "caught") == (toss == "ok" and catch == "caught")
            if toss in TOSS_MODEL_FAILURES:  # the toss failed first: it is named
                assert status == f"toss_{toss}"
            elif toss != "ok":  # no release: nothing after the toss ran
                assert status == "toss_failed"
            else:
                assert status == catch
        assert headline_status(toss, None) == "toss_failed"
