"""Monte Carlo statistics: mean, standard deviation and Student-t 95% confidence intervals.

For n samples x_1..x_n with mean m and sample standard deviation s (ddof = 1) the two-sided
confidence interval for the mean is m ± t_{1-α/2, n-1} · s / sqrt(n) (scipy.stats.t).

Bounded quantities. The t-interval is symmetric about m, so for a quantity that cannot be
negative (steps, distances, deviation, heading variance, miss distance) and few or skewed runs its
lower end can fall below 0. We clip it at the bound (`summarize(..., lower=0.0)`,
`clip_interval`): the true mean of such a quantity is >= 0, so the clipped interval
[max(0, lo), hi] contains it whenever [lo, hi] does, and keeps the interval's coverage; only
impossible values are removed. The upper end, the mean and the std are unchanged. (A log-scale
or bootstrap interval would also respect the bound, but changes the interval's meaning and, with
2-10 runs, is no better founded.) The tables say so in their notes.

Paired successes. Two arms flown on the same runs (a run reached or not in each) are compared by
McNemar's exact test: of the b runs reached in the first arm only and the c reached in the second
only, b is Binomial(b + c, 1/2) when the arms do not differ (`paired_success`). The path
ratios (km flown over the straight line) of the runs both arms reached are compared by
Wilcoxon's signed-rank test over the runs whose ratio changed (`paired_ratio`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import asdict, dataclass, replace

import numpy as np
from scipy import stats as _st

from geomagnav.core.errors import InputError


@dataclass(frozen=True)
class Summary:
    """Summary of one metric over repeated runs; NaN samples are dropped and counted."""

    n: int
    mean: float
    std: float
    ci_low: float
    ci_high: float
    confidence: float = 0.95
    dropped: int = 0

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def as_float(value) -> float:
    """A result field as a float: JSON null (a NaN written out) and non-numbers become NaN."""
    return float(value) if isinstance(value, (int, float)) else math.nan


def clip_interval(s: Summary, lower: float | None = 0.0) -> Summary:
    """``s`` with its interval's lower end raised to ``lower`` (None: unchanged); see the module
    docstring ("Bounded quantities")."""
    if lower is None or not math.isfinite(s.ci_low) or s.ci_low >= lower:
        return s
    return replace(s, ci_low=float(lower), ci_high=max(s.ci_high, float(lower)))


def summarize(values: Iterable[float], confidence: float = 0.95, lower: float | None = None) -> Summary:
    """Mean, std (ddof = 1) and t-interval of ``values`` at ``confidence``.

    With one sample the std and interval are NaN; with zero samples everything is NaN.
    ``lower``: the quantity's lower bound (0 for one that cannot be negative); the interval is
    clipped at it (`clip_interval`).
    """
    if not 0.0 < confidence < 1.0:
        raise InputError(f"confidence must be in (0, 1), got {confidence}")
    x = np.asarray(list(values), dtype=float)
    finite = x[np.isfinite(x)]
    n, dropped = int(finite.size), int(x.size - finite.size)
    if n == 0:
        nan = math.nan
        return Summary(0, nan, nan, nan, nan, confidence, dropped)
    mean = float(finite.mean())
    if n == 1:
        return Summary(1, mean, math.nan, math.nan, math.nan, confidence, dropped)
    std = float(finite.std(ddof=1))
    if std == 0.0:
        return Summary(n, mean, 0.0, mean, mean, confidence, dropped)
    lo, hi = _st.t.interval(confidence, n - 1, loc=mean, scale=std / math.sqrt(n))
    return clip_interval(Summary(n, mean, std, float(lo), float(hi), confidence, dropped), lower)


def relative_change(ours: float, reference: float) -> float:
    """(ours - reference) / reference: -0.174 means 17.4% fewer than the reference."""
    if reference == 0 or not math.isfinite(reference):
        return math.nan
    return (ours - reference) / reference


@dataclass(frozen=True)
class PairedSuccess:
    """Two arms on the same ``n`` runs: successes in each (``first``, ``second``), the discordant
    runs (``first_only``, ``second_only``) and McNemar's exact two-sided p-value."""

    n: int
    first: int
    second: int
    first_only: int
    second_only: int
    p_value: float


def paired_success(pairs: Iterable[tuple[bool, bool]]) -> PairedSuccess:
    """McNemar's exact test of (first arm reached, second arm reached) pairs: the two-sided
    binomial test of the first-only count among the discordant runs at 1/2 (p = 1 without any)."""
    a = np.asarray([tuple(map(bool, p)) for p in pairs], dtype=bool).reshape(-1, 2)
    b, c = int(np.sum(a[:, 0] & ~a[:, 1])), int(np.sum(~a[:, 0] & a[:, 1]))
    p = float(_st.binomtest(b, b + c, 0.5).pvalue) if b + c else 1.0
    return PairedSuccess(len(a), int(a[:, 0].sum()), int(a[:, 1].sum()), b, c, p)


@dataclass(frozen=True)
class PairedRatio:
    """Two arms' path ratios on the same ``n`` runs (each reached in both): the medians
    (``first``, ``second``), the runs the second arm flew shorter or longer, and Wilcoxon's
    two-sided signed-rank p-value over the runs whose ratio changed."""

    n: int
    first: float
    second: float
    shorter: int
    longer: int
    p_value: float


def paired_ratio(pairs: Iterable[tuple[float, float]]) -> PairedRatio:
    """Wilcoxon's signed-rank test of (first arm's, second arm's) path ratios of runs both arms
    reached (medians NaN and p = 1 without runs; p = 1 when no ratio changed)."""
    a = np.asarray(list(pairs), dtype=float).reshape(-1, 2)
    d = a[:, 1] - a[:, 0]
    changed = d != 0.0
    p = float(_st.wilcoxon(a[changed, 0], a[changed, 1]).pvalue) if changed.any() else 1.0
    med = (float(np.median(a[:, 0])), float(np.median(a[:, 1]))) if len(a) else (math.nan, math.nan)
    return PairedRatio(len(a), *med, int(np.sum(d < 0.0)), int(np.sum(d > 0.0)), p)


def success_rate(flags: Iterable[bool], confidence: float = 0.95) -> tuple[float, float, float]:
    """Fraction of ``True`` and its Wilson score interval (valid also at 0% and 100%)."""
    f = np.asarray(list(flags), dtype=bool)
    n = f.size
    if n == 0:
        return math.nan, math.nan, math.nan
    p = float(f.mean())
    z = float(_st.norm.ppf(0.5 + confidence / 2))
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    lo = 0.0 if p == 0.0 else max(0.0, centre - half)  # exact bounds at 0% and 100%
    hi = 1.0 if p == 1.0 else min(1.0, centre + half)
    return p, lo, hi
