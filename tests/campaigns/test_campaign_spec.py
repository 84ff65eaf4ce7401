"""Campaign specs: every field checked with its name, sampling seeded and reproducible."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest
from campaign_support import short_spec
from scipy import stats

from robot_support import needs_erd
from tosscatch.campaigns import Choice, Normal, Uniform, parse_spec, run_tasks, to_toml
from tosscatch.campaigns.spec import load_spec
from tosscatch.errors import CampaignError


def _spec(**parameters: dict) -> dict:
    return {"scenario": "pizza", "runs": 4, "seed": 3, "parameters": parameters}


def test_short_spec_parses() -> None:
    spec = parse_spec(tomllib.loads(short_spec()))
    assert [p.key for p in spec.parameters] == [
        "dough.mass",
        "toss.twist_perturbation[0]",
        "catch.integrator",
        "fingers.mu",
    ]
    assert spec.parameters[0].distribution == Normal(0.4, 0.05, 0.2, None)  # mean: the default
    assert [p.kind for p in spec.parameters] == ["float", "float", "str", "float"]
    assert [p.key for p in spec.varied] == [p.key for p in spec.parameters[:3]]


@pytest.mark.parametrize(
    ("data", "field", "words"),
    [
        ({"runs": 0}, "runs", "[1, 1,000,000]"),
        ({"runs": 2.5}, "runs", "integer"),
        ({"seed": -1}, "seed", "[0,"),
        ({"retries": 11}, "retries", "[0, 10]"),
        ({"scenario": "paddle"}, "scenario", "valid: 'pizza'"),
        ({"workers": 3}, "workers", "valid keys are"),
        ({"config": {"dough": {"mas": 1.0}}}, "config.dough.mas", "valid keys here are"),
        ({"config": {"dough": {"mass": -1.0}}}, "config.dough.mass", "must be in [0.001, 10] kg"),
        (
            {"parameters": {"dough.mas": {"distribution": "fixed", "value": 1.0}}},
            "parameters.dough.mas",
            "mass, radius",
        ),
        (
            {"parameters": {"dough.mass": {"distribution": "gauss", "sigma": 1.0}}},
            "parameters.dough.mass.distribution",
            "choice, fixed, normal, uniform",
        ),
        (
            {"parameters": {"dough.mass": {"distribution": "normal", "sigma": -0.1}}},
            "parameters.dough.mass.sigma",
            "must be > 0",
        ),
        (
            {"parameters": {"dough.mass": {"distribution": "normal", "sd": 0.1}}},
            "parameters.dough.mass.sd",
            "valid: high, low, mean, sigma",
        ),
        (
            {"parameters": {"dough.mass": {"distribution": "uniform", "low": 0.5, "high": 0.3}}},
            "parameters.dough.mass.high",
            "must be > low",
        ),
        (
            {"parameters": {"dough.mass": {"distribution": "normal", "sigma": 0.1, "low": 5.0}}},
            "parameters.dough.mass.low",
            "no probability",
        ),
        (
            {"parameters": {"fingers.count": {"distribution": "normal", "sigma": 1.0}}},
            "parameters.fingers.count.distribution",
            "use 'choice'",
        ),
        (
            {
                "parameters": {
                    "catch.integrator": {"distribution": "choice", "values": ["rk4", "rk5"]}
                }
            },
            "parameters.catch.integrator.values[1]",
            "'rk4' or 'euler'",
        ),
        (
            {"parameters": {"camera.rate": {"distribution": "choice", "values": ["fast"]}}},
            "parameters.camera.rate.values[0]",
            "must be a number",
        ),
        (
            {"parameters": {"seed": {"distribution": "fixed", "value": 1}}},
            "parameters.seed",
            "campaign seed",
        ),
        (
            {"parameters": {"toss.twist_perturbation": {"distribution": "fixed", "value": 1.0}}},
            "parameters.toss.twist_perturbation",
            "twist_perturbation[0]",
        ),
        (
            {"parameters": {"toss.twist_perturbation[6]": {"distribution": "fixed", "value": 1.0}}},
            "parameters.toss.twist_perturbation[6]",
            "out of range",
        ),
        (
            {"parameters": {"dough": {"distribution": "fixed", "value": 1.0}}},
            "parameters.dough",
            "is a table",
        ),
        (
            {
                "parameters": {
                    "dough.mass": {"distribution": "choice", "values": [0.3], "weights": [-1]}
                }
            },
            "parameters.dough.mass.weights",
            ">= 0",
        ),
    ],
)
def test_bad_spec_names_the_field(data: dict, field: str, words: str) -> None:
    spec = _spec()
    spec.update(data)
    with pytest.raises(CampaignError) as info:
        parse_spec(spec)
    assert info.value.field == field
    assert words in str(info.value)


def test_a_sampled_value_is_checked_like_a_users_value() -> None:
    """A normal dough mass around 0.01 kg draws negative masses: the run and key are named."""
    spec = parse_spec(
        _spec(**{"dough.mass": {"distribution": "normal", "mean": 0.01, "sigma": 0.1}})
    )
    with pytest.raises(CampaignError) as info:
        run_tasks(spec)
    assert info.value.field == "parameters.dough.mass"
    assert "dough.mass: must be in [0.001, 10] kg" in str(info.value)


def test_nested_and_dotted_parameter_tables_agree() -> None:
    dotted = parse_spec(_spec(**{"camera.rate": {"distribution": "choice", "values": [100, 200]}}))
    nested = parse_spec(_spec(camera={"rate": {"distribution": "choice", "values": [100, 200]}}))
    assert dotted == nested
    assert dotted.parameters[0].distribution == Choice((100, 200))
    assert {t.values["camera.rate"] for t in run_tasks(dotted)} <= {100.0, 200.0}
    assert all(isinstance(t.values["camera.rate"], float) for t in run_tasks(dotted))


def test_seeds_come_from_the_campaign_seed_sequence() -> None:
    spec = parse_spec(tomllib.loads(short_spec(runs=6)))
    tasks = run_tasks(spec)
    children = np.random.SeedSequence(11).spawn(6)
    for task, child in zip(tasks, children, strict=True):
        params, run = child.spawn(2)
        assert task.seed == int(run.generate_state(1, dtype=np.uint32)[0])
        rng = np.random.default_rng(params)  # the parameters are drawn in spec order
        assert task.values["dough.mass"] == Normal(0.4, 0.05, low=0.2).sample(rng)
        assert task.values["toss.twist_perturbation[0]"] == Uniform(-0.3, 0.3).sample(rng)
    assert len({t.seed for t in tasks}) == 6


def test_a_run_does_not_depend_on_the_number_of_runs() -> None:
    few = run_tasks(parse_spec(tomllib.loads(short_spec(runs=3))))
    many = run_tasks(parse_spec(tomllib.loads(short_spec(runs=9))))
    assert few == many[:3]
    assert run_tasks(parse_spec(tomllib.loads(short_spec(runs=9))), [7])[0] == many[7]


def test_list_entries_keep_the_other_entries() -> None:
    task = run_tasks(parse_spec(tomllib.loads(short_spec())), [0])[0]
    twist = task.overrides["toss"]["twist_perturbation"]
    assert twist[1:] == [-0.1, 0.0, 0.75, -0.5, 0.0]
    assert twist[0] == task.values["toss.twist_perturbation[0]"]
    assert task.overrides["toss"]["h_d"] == 0.25  # the spec's [config] is kept


def test_distributions_against_scipy() -> None:
    """Truncated normal, uniform and weighted choice: moments and frequencies of 20,000 draws."""
    rng = np.random.default_rng(5)
    n = 20_000
    normal = Normal(0.4, 0.1, low=0.3, high=0.7)
    x = np.array([normal.sample(rng) for _ in range(n)])
    ref = stats.truncnorm((0.3 - 0.4) / 0.1, (0.7 - 0.4) / 0.1, loc=0.4, scale=0.1)
    assert x.min() >= 0.3 and x.max() <= 0.7
    assert abs(x.mean() - ref.mean()) < 4 * ref.std() / math.sqrt(n)
    assert stats.kstest(x, ref.cdf).pvalue > 1e-3
    u = np.array([Uniform(-1.0, 3.0).sample(rng) for _ in range(n)])
    assert stats.kstest(u, stats.uniform(-1.0, 4.0).cdf).pvalue > 1e-3
    c = [Choice(("a", "b"), (1.0, 3.0)).sample(rng) for _ in range(n)]
    share = c.count("b") / n
    assert abs(share - 0.75) < 4 * math.sqrt(0.75 * 0.25 / n)


def test_toml_round_trip_is_exact() -> None:
    data = {
        "seed": 4_000_000_000,
        "toss": {"twist_perturbation": [0.1 + 0.2, -1e-300, 0.0, 1 / 3, -0.5, 49.19912345678901]},
        "catch": {"integrator": "rk4", "replan": False},
        "aero": {"wind": [1.0, 2.0, 3.0]},
    }
    assert tomllib.loads(to_toml(data, ["a header"])) == data


def test_load_spec_reports_missing_file_and_bad_toml(tmp_path) -> None:
    with pytest.raises(CampaignError, match="SPEC: no such file"):
        load_spec(tmp_path / "none.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("runs = = 3\n")
    with pytest.raises(CampaignError, match="not valid TOML"):
        load_spec(bad)


def test_the_example_study_is_valid() -> None:
    """examples/campaign_robustness.toml: 200 runs, every sampled configuration accepted."""
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "examples" / "campaign_robustness.toml"
    spec = load_spec(path)
    assert spec.runs == 200 and len(spec.varied) == 12
    tasks = run_tasks(spec)
    assert len({t.seed for t in tasks}) == 200


def test_print_run_index_is_checked() -> None:
    spec = parse_spec(tomllib.loads(short_spec(runs=3)))
    with pytest.raises(CampaignError) as info:
        run_tasks(spec, [3])
    assert info.value.field == "--print-run" and "[0, 2]" in str(info.value)


@pytest.mark.parametrize(
    ("robot", "speed"),
    [("rodyman", 0.05), pytest.param("talos_left_arm", 0.1, marks=needs_erd)],
)
def test_a_normal_on_an_arm_default_key_is_centred_on_the_arms_value(robot, speed) -> None:  # type: ignore[no-untyped-def]
    """catch.landing_speed is left to the arm (CatalogueArm.scenario): the default mean is
    the value the run resolves (PizzaConfig.validate), not the unresolved None."""
    data = _spec(**{"catch.landing_speed": {"distribution": "normal", "sigma": 0.005}})
    data["config"] = {"robot": robot}
    (parameter,) = parse_spec(data).parameters
    assert parameter.distribution == Normal(speed, 0.005, None, None)
