"""What a sweep's table says in summary: the success rate with its 95 % Wilson interval, the
quantiles of every metric, how the samples stopped, and which parameters matter most; and a
metric's mean with its 95 % Student t interval (the band of the metric-vs-parameter figure)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

Z95 = 1.959963984540054  # the standard normal's 97.5 % quantile
QUANTILES = (0.0, 0.05, 0.25, 0.5, 0.75, 0.95, 1.0)


def wilson_interval(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion (Wilson 1927): unlike the normal
    approximation it stays inside [0, 1] and is sound at 0 or n successes."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    denominator = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denominator
    half = z / denominator * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return (max(0.0, centre - half), min(1.0, centre + half))


def mean_interval(values: np.ndarray, confidence: float = 0.95) -> tuple[float, float, float]:
    """(mean, low, high): the mean of the finite `values` and its Student t confidence interval,
    mean -+ t_{(1 + confidence) / 2, n - 1} s / sqrt(n) (s the sample standard deviation).
    Sound for a mean of a few samples, where the normal interval is too narrow; with fewer than
    two values there is no interval (NaN), with none no mean (NaN)."""
    from scipy import stats

    finite = np.asarray(values, dtype=float)
    finite = finite[np.isfinite(finite)]
    if finite.size == 0:
        return (math.nan, math.nan, math.nan)
    mean = float(finite.mean())
    if finite.size < 2:
        return (mean, math.nan, math.nan)
    half = float(stats.t.ppf((1.0 + confidence) / 2.0, finite.size - 1)) * float(
        finite.std(ddof=1) / math.sqrt(finite.size)
    )
    return (mean, mean - half, mean + half)


def metric_columns(table: pd.DataFrame, parameters: tuple[str, ...]) -> list[str]:
    """The numeric outcome columns (not the sample index, the parameters or the seed)."""
    skip = {"sample", "plant_seed", "run_seconds", *parameters}
    return [
        c
        for c in table.columns
        if c not in skip
        and pd.api.types.is_numeric_dtype(table[c])
        and not pd.api.types.is_bool_dtype(table[c])
    ]


def influence(table: pd.DataFrame, parameters: tuple[str, ...], outcome: str = "success") -> dict[str, float]:
    """|Spearman rank correlation| of each numeric parameter with the outcome (0 where either
    is constant), largest first: the parameters that move the outcome most."""
    y = table[outcome].astype(float)
    out = {}
    for key in parameters:
        x = pd.to_numeric(table[key], errors="coerce")
        ok = x.notna() & y.notna()
        if ok.sum() < 3 or x[ok].nunique() < 2 or y[ok].nunique() < 2:
            out[key] = 0.0
            continue
        r = x[ok].rank().corr(y[ok].rank())
        out[key] = 0.0 if not np.isfinite(r) else round(abs(float(r)), 6)
    return dict(sorted(out.items(), key=lambda kv: -kv[1]))


def outcome_of_influence(table: pd.DataFrame, parameters: tuple[str, ...]) -> str:
    """success, or (all samples alike there) the first metric that varies: what to rank by."""
    if table["success"].nunique() > 1:
        return "success"
    for column in metric_columns(table, parameters):
        if table[column].nunique() > 1:
            return column
    return "success"


def summarize(table: pd.DataFrame, parameters: tuple[str, ...]) -> dict[str, Any]:
    n = len(table)
    ok = int(table["success"].sum()) if n else 0
    low, high = wilson_interval(ok, n)
    errors = table[table["error"] != ""]
    quantiles = {}
    for column in metric_columns(table, parameters):
        values = table[column].astype(float).to_numpy()
        values = values[np.isfinite(values)]
        quantiles[column] = {
            "n": int(values.size),
            **{
                f"q{round(q * 100):02d}": (float(np.quantile(values, q)) if values.size else None)
                for q in QUANTILES
            },
        }
    ranked_by = outcome_of_influence(table, parameters) if n else "success"
    return {
        "samples": n,
        "succeeded": ok,
        "success_rate": ok / n if n else None,
        "success_rate_wilson_95": [low, high],
        "errors": len(errors),
        # samples that never finished: every worker that ran them died (their stop is "lost")
        "lost": int((table["stop"] == "lost").sum()) if n else 0,
        "first_errors": [{"sample": int(r.sample), "error": r.error} for r in errors.head(5).itertuples()],
        "stops": {str(k): int(v) for k, v in table["stop"].value_counts().items()},
        # each sample's verdict on its goal (blockbridge.verdict; a sample that failed to run has none)
        "verdicts": (
            {str(k): int(v) for k, v in table["verdict"].value_counts().items()} if "verdict" in table else {}
        ),
        "quantiles": quantiles,
        "influence": {
            "outcome": ranked_by,
            "abs_spearman": influence(table, parameters, ranked_by) if n else {},
        },
    }
