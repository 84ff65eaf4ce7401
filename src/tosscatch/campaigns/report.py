"""What a campaign found: the success rate with its Wilson interval, and what breaks it.

**Success rate.** ``k`` runs with status ``"caught"`` out of the ``n`` runs that finished
(status ``"error"``: the run raised or its workers died, so its outcome is unknown; those
are counted and left out of ``n``). The 95 % interval is Wilson's score interval (Wilson
1927; Newcombe 1998, method 3): the ``p`` with ``|k/n - p| <= z sqrt(p (1 - p) / n)``,
``z = Phi^-1(0.975)``, which keeps its coverage near 95 % for small ``n`` and rates near 0
or 1, where the normal-approximation interval collapses.

**Association with failure**, per varied parameter, over the finished runs:

- numeric parameters: the rank-biserial correlation ``r = 2 AUC - 1``, where ``AUC`` is
  the probability that a failed run's value exceeds a successful run's (ties count a half;
  the Mann-Whitney U statistic over ``n_fail n_success``). ``r = +1``: every failure has a
  higher value than every success; ``0``: no ordering. Its p-value is the two-sided
  Mann-Whitney U test. Rank-based, so it sees a threshold or a monotone effect whatever
  the scale, but not a failure band in the middle of the range (the figures do);
- string and boolean parameters: Cramer's V of the value-by-outcome table, with the
  chi-square test's p-value.

Both effects lie in ``[0, 1]`` in magnitude; parameters are ranked by it, and those whose
Holm-adjusted p-value is below 0.05 are listed as ``most_associated``.

**By outcome.** The headline counts one failure, whatever broke; the catch's ``outcome``
column says how the catch failed (missed, collided, limits_exceeded, ...). The report
counts the finished runs per outcome and, for each failing outcome, ranks the parameters
by their association with that outcome against every other finished run, so that a
parameter that decides collisions is not diluted by the misses it has nothing to do with.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from typing import Any

import numpy as np
import pyarrow as pa
from scipy import stats

from tosscatch.campaigns.runs import ERROR_STATUS, SUCCESS_STATUS
from tosscatch.campaigns.spec import CampaignSpec

__all__ = [
    "NO_OUTCOME",
    "Z95",
    "association",
    "success_by_bin",
    "summarise",
    "wilson_interval",
]

#: ``Phi^-1(0.975)``: the two-sided 95 % normal quantile.
Z95 = 1.959963984540054


def wilson_interval(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson's score interval of a binomial proportion ``k / n`` (module docstring).

    Returns:
        ``(low, high)``; ``(0, 1)`` when ``n == 0``.
    """
    if not 0 <= k <= n:
        raise ValueError(f"need 0 <= k <= n, got k = {k}, n = {n}")
    if n == 0:
        return 0.0, 1.0
    p = k / n
    z2 = z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z / (1 + z2 / n) * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n))
    # the exact ends at k = 0 and k = n (rounding would leave 1e-17 off)
    return (0.0 if k == 0 else centre - half), (1.0 if k == n else centre + half)


def association(values: Sequence[Any], failed: Sequence[bool], kind: str) -> dict[str, Any]:
    """How strongly ``values`` go with failure (module docstring).

    Returns:
        ``measure``, ``effect`` (signed for rank-biserial: > 0 when failures have higher
        values), ``p_value`` and ``direction``; ``effect`` and ``p_value`` are ``None``
        when there are no failures or no successes, or a single value.
    """
    fail = np.asarray(failed, dtype=bool)
    n_fail, n_ok = int(fail.sum()), int((~fail).sum())
    if kind in ("float", "int"):
        x = np.asarray(values, dtype=float)
        out: dict[str, Any] = {"measure": "rank_biserial", "effect": None, "p_value": None}
        if n_fail == 0 or n_ok == 0 or np.ptp(x) == 0.0:
            out["direction"] = "undefined: no failures, no successes or one value"
            return out
        res = stats.mannwhitneyu(x[fail], x[~fail], alternative="two-sided")
        auc = float(res.statistic) / (n_fail * n_ok)
        r = 2.0 * auc - 1.0
        out.update(effect=r, p_value=float(res.pvalue), auc=auc)
        out["direction"] = "failures at higher values" if r > 0 else "failures at lower values"
        return out
    labels = [repr(v) for v in values]
    levels = sorted(set(labels))
    out = {"measure": "cramers_v", "effect": None, "p_value": None}
    if n_fail == 0 or n_ok == 0 or len(levels) < 2:
        out["direction"] = "undefined: no failures, no successes or one value"
        return out
    table = np.array(
        [
            [
                sum(1 for lab, f in zip(labels, fail, strict=True) if lab == lv and f == outcome)
                for outcome in (False, True)
            ]
            for lv in levels
        ],
        dtype=float,
    )
    chi2, p, _, _ = stats.chi2_contingency(table, correction=False)
    n = table.sum()
    v = math.sqrt(chi2 / (n * (min(table.shape) - 1)))
    rates = {lv: float(row[1] / row.sum()) for lv, row in zip(levels, table, strict=True)}
    out.update(effect=v, p_value=float(p))
    out["direction"] = "most failures at " + max(rates, key=lambda lv: rates[lv])
    return out


def _holm(p_values: Sequence[float]) -> list[float]:
    """Holm's step-down adjustment of ``p_values`` (same order)."""
    m = len(p_values)
    order = sorted(range(m), key=lambda i: p_values[i])
    adjusted = [1.0] * m
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * p_values[i]))
        adjusted[i] = running
    return adjusted


def success_by_bin(
    values: Sequence[Any], success: Sequence[bool], kind: str, bins: int = 8
) -> list[dict[str, Any]]:
    """Success rate with its Wilson interval per value (few values) or per quantile bin.

    Numeric parameters with more than ``bins`` distinct values are cut at their quantiles
    into at most ``bins`` bins of about equal counts; each bin reports its range, the mean
    value inside it, ``n``, ``k``, the rate and the interval.
    """
    ok = np.asarray(success, dtype=bool)
    rows: list[dict[str, Any]] = []
    distinct = sorted(set(values), key=repr) if kind not in ("float", "int") else None
    if distinct is None:
        x = np.asarray(values, dtype=float)
        levels = np.unique(x)
        if levels.size <= bins:
            groups = [(float(v), float(v), x == v) for v in levels]
        else:
            edges = np.unique(np.quantile(x, np.linspace(0.0, 1.0, bins + 1)))
            idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, edges.size - 2)
            groups = [
                (float(edges[b]), float(edges[b + 1]), idx == b) for b in range(edges.size - 1)
            ]
        for lo, hi, mask in groups:
            n, k = int(mask.sum()), int(ok[mask].sum())
            if n == 0:
                continue
            ci = wilson_interval(k, n)
            rows.append(
                {
                    "low": lo,
                    "high": hi,
                    "value": float(x[mask].mean()),
                    "n": n,
                    "k": k,
                    "rate": k / n,
                    "ci95": list(ci),
                }
            )
        return rows
    for level in distinct:
        mask = np.array([v == level for v in values], dtype=bool)
        n, k = int(mask.sum()), int(ok[mask].sum())
        ci = wilson_interval(k, n)
        rows.append({"value": level, "n": n, "k": k, "rate": k / n, "ci95": list(ci)})
    return rows


def _quantiles(x: np.ndarray) -> dict[str, float] | None:
    x = x[np.isfinite(x)]
    if x.size == 0:
        return None
    p05, p50, p95 = np.quantile(x, [0.05, 0.5, 0.95])
    return {"p05": float(p05), "median": float(p50), "p95": float(p95), "max": float(x.max())}


def _column(table: pa.Table, name: str) -> list[Any]:
    return table.column(name).to_pylist()


#: ``counts_by_outcome``'s key for finished runs without a catch outcome (the run ended
#: before the catch: its headline status says why).
NO_OUTCOME = "none"


def _associations(
    spec: CampaignSpec, table: pa.Table, finished: np.ndarray, failed: np.ndarray
) -> list[dict[str, Any]]:
    """:func:`association` of every varied parameter with ``failed`` over the finished runs,
    unranked and without the Holm adjustment."""
    out = []
    for p in spec.varied:
        vals = [v for v, f in zip(_column(table, p.key), finished, strict=True) if f]
        entry = {"parameter": p.key, "distribution": p.distribution.as_dict()["distribution"]}
        entry.update(association(vals, failed[finished], p.kind))
        out.append(entry)
    return out


def _rank(family: list[dict[str, Any]]) -> list[str]:
    """Holm-adjust ``family``'s p-values in place, sort it by ``|effect|``; the significant."""
    tested = [a for a in family if a["p_value"] is not None]
    for a, adj in zip(tested, _holm([a["p_value"] for a in tested]), strict=True):
        a["p_value_holm"] = adj
    family.sort(key=lambda a: -1.0 if a["effect"] is None else abs(a["effect"]), reverse=True)
    return [a["parameter"] for a in family if a.get("p_value_holm", 1.0) < 0.05]


def _by_outcome(
    spec: CampaignSpec, table: pa.Table, finished: np.ndarray
) -> tuple[dict[str, int], dict[str, list[dict[str, Any]]], dict[str, list[str]]]:
    """Counts per catch outcome over the finished runs, and per failing outcome the
    association of each parameter with it (that outcome against every other finished run;
    one Holm family over all outcomes and parameters)."""
    outcome = [NO_OUTCOME if o is None else o for o in _column(table, "outcome")]
    done = [o for o, f in zip(outcome, finished, strict=True) if f]
    counts = dict(sorted(Counter(done).items()))
    failing = [o for o in counts if o not in (SUCCESS_STATUS, NO_OUTCOME)]
    families = {
        o: _associations(spec, table, finished, np.array([x == o for x in outcome], dtype=bool))
        for o in failing
    }
    every = [a for family in families.values() for a in family]
    _rank(every)  # the adjustment over all outcomes at once
    most = {}
    for o, family in families.items():
        family.sort(key=lambda a: -1.0 if a["effect"] is None else abs(a["effect"]), reverse=True)
        most[o] = [a["parameter"] for a in family if a.get("p_value_holm", 1.0) < 0.05]
    return counts, families, most


def summarise(spec: CampaignSpec, table: pa.Table) -> dict[str, Any]:
    """The report of a finished table (``summary.json`` without the folder's own keys)."""
    status = _column(table, "status")
    counts = dict(sorted(Counter(status).items()))
    finished = np.array([s != ERROR_STATUS for s in status], dtype=bool)
    success = np.array([s == SUCCESS_STATUS for s in status], dtype=bool)
    n, k = int(finished.sum()), int(success.sum())
    low, high = wilson_interval(k, n)
    assoc = _associations(spec, table, finished, ~success)
    most = _rank(assoc)
    by_parameter = {
        p.key: success_by_bin(
            [v for v, f in zip(_column(table, p.key), finished, strict=True) if f],
            success[finished],
            p.kind,
        )
        for p in spec.varied
    }
    by_outcome, assoc_by_outcome, most_by_outcome = _by_outcome(spec, table, finished)
    metrics = {}
    for name in ("t_f", "position_error_m", "z_axis_angle_deg", "mu_required", "torque_norm_max"):
        col = np.array([np.nan if v is None else v for v in _column(table, name)], dtype=float)
        metrics[name] = _quantiles(col[finished])
    wall = np.array([np.nan if v is None else v for v in _column(table, "wall_s")], dtype=float)
    first_error = next(
        (m for s, m in zip(status, _column(table, "message"), strict=True) if s == ERROR_STATUS),
        None,
    )
    return {
        "scenario": spec.scenario,
        "runs": spec.runs,
        "seed": spec.seed,
        "spec": spec.as_dict(),
        "counts": counts,
        "success": {
            "status": SUCCESS_STATUS,
            "successes": k,
            "finished": n,
            "errors": int((~finished).sum()),
            "rate": k / n if n else None,
            "ci95_wilson": [low, high],
            "note": "rate over finished runs; status 'error' (the run raised or its worker "
            "died) is counted but not in the denominator",
        },
        "failure_association": assoc,
        "most_associated": most,
        "association_method": "rank-biserial correlation 2 AUC - 1 (Mann-Whitney U) for "
        "numbers, Cramer's V (chi-square) for strings and booleans; ranked by |effect|; "
        "most_associated: Holm-adjusted p < 0.05",
        "counts_by_outcome": by_outcome,
        "failure_association_by_outcome": assoc_by_outcome,
        "most_associated_by_outcome": most_by_outcome,
        "outcome_note": "the catch's outcome (whether the catch holds the dough) over the "
        f"finished runs, {NO_OUTCOME!r} when the run ended before the catch; each failing "
        "outcome's association compares its runs with every other finished run, one Holm "
        "family over all outcomes",
        "success_by_parameter": by_parameter,
        "metrics_finished_runs": metrics,
        "first_error": first_error,
        "run_wall_s": _quantiles(wall),
    }
