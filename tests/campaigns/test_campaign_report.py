"""The campaign report: Wilson's interval, association with failure, the summary's ranking."""

from __future__ import annotations

import itertools
import math
import tomllib

import numpy as np
import pyarrow as pa
import pytest
from campaign_support import short_spec
from scipy import optimize, stats

from tosscatch.campaigns import association, parse_spec, success_by_bin, summarise, wilson_interval
from tosscatch.campaigns.report import NO_OUTCOME, _holm
from tosscatch.campaigns.store import row_schema


def _score_inversion(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Reference: the p where the score statistic |k/n - p| / sqrt(p (1 - p) / n) equals z."""
    p_hat = k / n

    def g(p: float) -> float:
        return abs(p_hat - p) - z * math.sqrt(p * (1.0 - p) / n)

    lo = 0.0 if k == 0 else optimize.brentq(g, 1e-15, p_hat - 1e-12, xtol=1e-15)
    hi = 1.0 if k == n else optimize.brentq(g, p_hat + 1e-12, 1.0 - 1e-15, xtol=1e-15)
    return lo, hi


@pytest.mark.parametrize(
    ("k", "n"),
    [
        (0, 1),
        (1, 1),
        (0, 20),
        (1, 29),
        (15, 148),
        (81, 263),
        (199, 200),
        (100, 200),
        (3, 7),
        (5000, 10000),
    ],
)
def test_wilson_against_score_test_inversion(k: int, n: int) -> None:
    lo, hi = wilson_interval(k, n)
    ref_lo, ref_hi = _score_inversion(k, n)
    assert lo == pytest.approx(ref_lo, abs=1e-10)
    assert hi == pytest.approx(ref_hi, abs=1e-10)


@pytest.mark.parametrize(
    ("k", "n", "expected"),
    # Newcombe (1998), Statistics in Medicine 17, 857-872, Table I, method 3 (score)
    [
        (81, 263, (0.2553, 0.3662)),
        (15, 148, (0.0624, 0.1605)),
        (0, 20, (0.0, 0.1611)),
        (1, 29, (0.0061, 0.1718)),
    ],
)
def test_wilson_against_published_values(k: int, n: int, expected: tuple[float, float]) -> None:
    lo, hi = wilson_interval(k, n)
    assert (round(lo, 4), round(hi, 4)) == expected


def test_wilson_rejects_impossible_counts() -> None:
    with pytest.raises(ValueError):
        wilson_interval(3, 2)
    assert wilson_interval(0, 0) == (0.0, 1.0)


def test_rank_biserial_against_brute_force_pairs() -> None:
    rng = np.random.default_rng(2)
    x = np.round(rng.normal(size=60), 1)  # rounded: ties happen
    failed = rng.random(60) < 0.3 + 0.4 * (x > 0)
    pairs = list(itertools.product(x[failed], x[~failed]))
    auc = sum(1.0 if a > b else 0.5 if a == b else 0.0 for a, b in pairs) / len(pairs)
    res = association(x.tolist(), failed.tolist(), "float")
    assert res["measure"] == "rank_biserial"
    assert res["effect"] == pytest.approx(2.0 * auc - 1.0, abs=1e-12)
    assert res["p_value"] == pytest.approx(
        stats.mannwhitneyu(x[failed], x[~failed]).pvalue, rel=1e-12
    )
    assert res["direction"] == "failures at higher values"


def test_cramers_v_of_two_values_is_the_phi_coefficient() -> None:
    values = ["rk4"] * 30 + ["euler"] * 20
    failed = [False] * 25 + [True] * 5 + [False] * 8 + [True] * 12
    a, b, c, d = 25, 5, 8, 12  # rk4 ok/fail, euler ok/fail
    phi = (a * d - b * c) / math.sqrt((a + b) * (c + d) * (a + c) * (b + d))
    res = association(values, failed, "str")
    assert res["measure"] == "cramers_v"
    assert res["effect"] == pytest.approx(abs(phi), rel=1e-12)
    assert res["direction"] == "most failures at 'euler'"


def test_association_is_undefined_without_failures() -> None:
    res = association([1.0, 2.0, 3.0], [False, False, False], "float")
    assert res["effect"] is None and res["p_value"] is None


def test_holm_adjustment() -> None:
    # Holm (1979): sorted p times (m - rank), made monotone, capped at 1
    assert _holm([0.01, 0.04, 0.03, 0.5]) == pytest.approx([0.04, 0.09, 0.09, 0.5])


def test_bins_hold_every_run_and_their_intervals() -> None:
    rng = np.random.default_rng(4)
    x = rng.uniform(0.0, 1.0, 200)
    ok = x < 0.6
    bins = success_by_bin(x.tolist(), ok.tolist(), "float", bins=8)
    assert len(bins) == 8 and sum(b["n"] for b in bins) == 200
    for b in bins:
        assert b["low"] <= b["value"] <= b["high"]
        assert b["ci95"] == pytest.approx(list(wilson_interval(b["k"], b["n"])))
    assert bins[0]["rate"] == 1.0 and bins[-1]["rate"] == 0.0
    few = success_by_bin([100.0, 200.0, 100.0], [True, False, False], "float")
    assert [(b["value"], b["n"], b["k"]) for b in few] == [(100.0, 2, 1), (200.0, 1, 0)]


def test_summary_ranks_the_parameter_that_decides_failure_first() -> None:
    """Failure iff the twist entry exceeds 0.1: it leads; the mass (independent) is not listed."""
    spec = parse_spec(tomllib.loads(short_spec(runs=120)))
    rng = np.random.default_rng(8)
    n = spec.runs
    twist = rng.uniform(-0.3, 0.3, n)
    status = np.where(twist > 0.1, "missed", "caught").astype(object)
    status[:3] = "error"
    rows = [
        {
            "index": i,
            "seed": i,
            "dough.mass": float(rng.normal(0.4, 0.05)),
            "toss.twist_perturbation[0]": float(twist[i]),
            "catch.integrator": str(rng.choice(["rk4", "euler"])),
            "fingers.mu": 2.0,
            "status": str(status[i]),
            "message": "",
            "t_f": 0.5,
            "wall_s": 0.1,
        }
        for i in range(n)
    ]
    table = pa.Table.from_pylist(rows, schema=row_schema(spec))
    summary = summarise(spec, table)
    k = int(np.sum(status == "caught"))
    assert summary["success"]["successes"] == k
    assert summary["success"]["finished"] == n - 3 and summary["success"]["errors"] == 3
    assert summary["success"]["ci95_wilson"] == pytest.approx(list(wilson_interval(k, n - 3)))
    assert summary["counts"] == {"caught": k, "error": 3, "missed": n - 3 - k}
    first = summary["failure_association"][0]
    assert first["parameter"] == "toss.twist_perturbation[0]" and first["effect"] > 0.9
    assert summary["most_associated"] == ["toss.twist_perturbation[0]"]
    assert set(summary["success_by_parameter"]) == {
        "dough.mass",
        "toss.twist_perturbation[0]",
        "catch.integrator",
    }


def test_each_failing_outcome_is_associated_with_its_own_cause() -> None:
    """Collided iff the twist entry exceeds 0.1, else missed iff the mass exceeds 0.45: each
    outcome's ranking leads with its own cause, the counts are those of the table."""
    spec = parse_spec(tomllib.loads(short_spec(runs=300)))
    rng = np.random.default_rng(21)
    n = spec.runs
    twist = rng.uniform(-0.3, 0.3, n)
    mass = rng.normal(0.4, 0.05, n)
    outcome = np.where(twist > 0.1, "collided", np.where(mass > 0.45, "missed", "caught"))
    outcome = outcome.astype(object)
    status = outcome.copy()
    status[:4] = "toss_failed"  # ended before the catch: no outcome
    outcome[:4] = None
    status[4:6] = "error"
    outcome[4:6] = None
    rows = [
        {
            "index": i,
            "seed": i,
            "dough.mass": float(mass[i]),
            "toss.twist_perturbation[0]": float(twist[i]),
            "catch.integrator": str(rng.choice(["rk4", "euler"])),
            "fingers.mu": 2.0,
            "status": str(status[i]),
            "outcome": outcome[i],
            "message": "",
        }
        for i in range(n)
    ]
    summary = summarise(spec, pa.Table.from_pylist(rows, schema=row_schema(spec)))
    finished = [o for o, s in zip(outcome, status, strict=True) if s != "error"]
    expected = {o: finished.count(o) for o in ("caught", "collided", "missed")}
    assert summary["counts_by_outcome"] == {**expected, NO_OUTCOME: 4}
    by_outcome = summary["failure_association_by_outcome"]
    assert set(by_outcome) == {"collided", "missed"}
    assert by_outcome["collided"][0]["parameter"] == "toss.twist_perturbation[0]"
    assert by_outcome["collided"][0]["effect"] > 0.9
    assert by_outcome["missed"][0]["parameter"] == "dough.mass"
    assert by_outcome["missed"][0]["effect"] > 0.5
    assert summary["most_associated_by_outcome"]["missed"][0] == "dough.mass"
    # one Holm family over both outcomes: 2 outcomes x 3 parameters
    p = [a["p_value"] for family in by_outcome.values() for a in family]
    holm = [a["p_value_holm"] for family in by_outcome.values() for a in family]
    assert holm == pytest.approx(_holm(p))
