"""geomagnav.experiments.stats: the t interval against scipy, relative change, success rates."""

import math

import numpy as np
import pytest
from scipy import stats as st

from geomagnav.core.errors import InputError
from geomagnav.experiments.stats import as_float, paired_ratio, paired_success, relative_change, success_rate, summarize


def test_summarize_matches_scipy_t_interval():
    x = np.random.default_rng(0).normal(5.0, 2.0, 50)
    s = summarize(list(x) + [math.nan])
    lo, hi = st.t.interval(0.95, 49, loc=x.mean(), scale=x.std(ddof=1) / np.sqrt(50))
    assert (s.n, s.dropped) == (50, 1)
    assert s.mean == pytest.approx(x.mean()) and s.std == pytest.approx(x.std(ddof=1))
    assert (s.ci_low, s.ci_high) == (pytest.approx(lo), pytest.approx(hi))
    assert math.isnan(summarize([1.0]).std) and summarize([]).n == 0
    assert summarize([2.0, 2.0]).ci_low == 2.0
    with pytest.raises(InputError):
        summarize([1.0], confidence=1.0)
    assert relative_change(82.6, 100.0) == pytest.approx(-0.174)
    assert math.isnan(as_float(None)) and math.isnan(as_float("x")) and as_float(True) == 1.0
    p, lo, hi = success_rate([True] * 10)
    assert p == 1.0 and 0.6 < lo < 1.0 and hi == 1.0


def test_paired_success_is_mcnemars_exact_test():
    # 2 runs reached only in the first arm, 8 only in the second, 5 in both, 3 in neither
    pairs = [(True, False)] * 2 + [(False, True)] * 8 + [(True, True)] * 5 + [(False, False)] * 3
    r = paired_success(pairs)
    assert (r.n, r.first, r.second, r.first_only, r.second_only) == (18, 7, 13, 2, 8)
    assert r.p_value == pytest.approx(2 * (1 + 10 + 45) / 2**10)  # 2·P(X <= 2), X ~ Binomial(10, 1/2)
    assert paired_success([(b, a) for a, b in pairs]).p_value == pytest.approx(r.p_value)
    assert paired_success([(True, True), (False, False)]).p_value == 1.0  # no discordant run
    assert paired_success([]).n == 0


def test_paired_ratio_is_wilcoxons_signed_rank_test_over_the_runs_that_changed():
    pairs = [(1.2, 1.1), (1.5, 1.3), (1.0, 1.0), (2.0, 1.4), (1.1, 1.15)]
    r = paired_ratio(pairs)
    assert (r.n, r.first, r.second, r.shorter, r.longer) == (5, 1.2, 1.15, 3, 1)
    assert r.p_value == pytest.approx(0.25)  # exact: rank sum 1 of the one longer run, 2·2/16
    assert paired_ratio([(1.0, 1.0)]).p_value == 1.0
    empty = paired_ratio([])
    assert empty.n == 0 and math.isnan(empty.first) and empty.p_value == 1.0
