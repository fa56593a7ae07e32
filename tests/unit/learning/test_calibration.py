"""MLE calibration (eq 33-35)."""

import math

import numpy as np
import pytest
from hypothesis import given, strategies as st

from geomagnav.core.errors import InputError
from geomagnav.learning.calibration import (
    ErrorModel,
    anomaly_weight,
    fit_error_mle,
    fuse_headings,
    window_error,
)


def test_window_error_wraps_and_skips_nan():
    assert window_error([359.0, 10.0], [1.0, 20.0]) == pytest.approx(6.0)  # 2° and 10°
    assert window_error([math.nan, 10.0], [0.0, 20.0]) == pytest.approx(10.0)
    assert math.isnan(window_error([math.nan], [0.0]))


def test_mle_is_mean_and_biased_variance():
    rng = np.random.default_rng(1)
    e = rng.normal(5.0, 2.0, 20000)
    m = fit_error_mle(e)
    assert m.mu == pytest.approx(e.mean()) and m.sigma2 == pytest.approx(e.var())
    assert m.mu == pytest.approx(5.0, abs=0.05) and m.sigma2 == pytest.approx(4.0, rel=0.05)
    with pytest.raises(InputError, match="at least 2"):
        fit_error_mle([1.0, math.nan])
    assert fit_error_mle([3.0, 3.0, 3.0]).sigma2 == pytest.approx(0.25)  # floor 0.5°



def test_robust_fit_estimates_the_same_normal_and_ignores_a_few_gross_errors():
    rng = np.random.default_rng(2)
    e = rng.normal(5.0, 2.0, 20000)
    m = fit_error_mle(e, estimator="robust")
    assert m.mu == pytest.approx(5.0, abs=0.05) and m.sigma2 == pytest.approx(4.0, rel=0.05)
    gross = np.concatenate([e, np.full(1000, 120.0)])  # 5 % of windows where θ' and θ̄ disagree by 120°
    mle, robust = fit_error_mle(gross), fit_error_mle(gross, estimator="robust")
    assert mle.sigma2 > 100 * 4.0  # the normal MLE's σ² is dominated by them
    assert robust.mu == pytest.approx(5.0, abs=0.2) and robust.sigma2 == pytest.approx(4.0, rel=0.15)
    bands = fit_error_mle(gross, togo_km=np.where(np.arange(gross.size) % 2 == 0, 10.0, 200.0), edges_km=(25.0,),
                          estimator="robust")
    assert all(b[1] == pytest.approx(5.0, abs=0.3) and b[2] == pytest.approx(4.0, rel=0.2) for b in bands.bands)
    assert fit_error_mle([3.0, 3.0, 3.0], estimator="robust").sigma2 == pytest.approx(0.25)  # floor 0.5°
    with pytest.raises(InputError, match="unknown eq 34 estimator 'median'"):
        fit_error_mle(e, estimator="median")

def test_eta_eq34():
    m = ErrorModel(mu=5.0, sigma2=4.0, n=10, one_sided=False)
    assert anomaly_weight(5.0, m) == pytest.approx(1.0)
    assert anomaly_weight(7.0, m) == pytest.approx(math.exp(-1.0))
    assert anomaly_weight(3.0, m) == pytest.approx(math.exp(-1.0))  # printed: symmetric
    one = ErrorModel(mu=5.0, sigma2=4.0, n=10, one_sided=True)
    assert anomaly_weight(3.0, one) == 1.0 and anomaly_weight(7.0, one) == pytest.approx(math.exp(-1.0))
    assert anomaly_weight(60.0, one) < 1e-100
    assert anomaly_weight(math.nan, one) == 0.0
    np.testing.assert_allclose(anomaly_weight(np.array([5.0, 7.0]), m), [1.0, math.exp(-1.0)])
    with pytest.raises(InputError):
        ErrorModel(mu=1.0, sigma2=0.0, n=3)


def test_fuse_on_the_circle():
    assert fuse_headings(350.0, 10.0, 0.5) == pytest.approx(0.0, abs=1e-9) or fuse_headings(350.0, 10.0, 0.5) == pytest.approx(360.0)
    assert fuse_headings(90.0, 180.0, 1.0) == pytest.approx(90.0)
    assert fuse_headings(90.0, 180.0, 0.0) == pytest.approx(180.0)
    assert fuse_headings(0.0, 180.0, 0.5) == pytest.approx(0.0)  # tie keeps θ'
    assert fuse_headings(math.nan, 42.0, 0.0) == pytest.approx(42.0)


@given(st.floats(0, 360, exclude_max=True), st.floats(0, 360, exclude_max=True), st.floats(0, 1))
def test_fused_heading_lies_on_the_short_arc(a, b, eta):
    f = fuse_headings(a, b, eta)
    assert 0.0 <= f < 360.0
    arc = abs((b - a + 180.0) % 360.0 - 180.0)
    da = abs((f - a + 180.0) % 360.0 - 180.0)
    db = abs((f - b + 180.0) % 360.0 - 180.0)
    if arc < 179.0:
        assert da + db == pytest.approx(arc, abs=1e-6)


def test_banded_fit_and_handover():
    rng = np.random.default_rng(0)
    togo = np.concatenate([np.full(200, 10.0), np.full(200, 300.0)])
    e = np.concatenate([rng.normal(30.0, 10.0, 200), rng.normal(3.0, 1.0, 200)])
    m = fit_error_mle(e, togo_km=togo, edges_km=(25.0,), handover_km=5.0)
    (edge0, mu0, s0, n0), (edge1, mu1, s1, n1) = m.bands
    assert (edge0, n0, n1) == (25.0, 200, 200) and math.isinf(edge1)
    assert mu0 == pytest.approx(30.0, abs=2.0) and mu1 == pytest.approx(3.0, abs=0.3)
    assert m.at(10.0) == (mu0, s0) and m.at(300.0) == (mu1, s1) and m.at(math.nan) == (m.mu, m.sigma2)
    # 15° off is an anomaly far out and normal close in
    assert anomaly_weight(15.0, m, 300.0) < 1e-6 and anomaly_weight(15.0, m, 10.0) == 1.0
    assert anomaly_weight(200.0, m, 4.0) == 1.0  # inside the hand-over radius θ' steers
    with pytest.raises(InputError, match="ascend"):
        ErrorModel(1.0, 1.0, 2, bands=((50.0, 1.0, 1.0, 2), (25.0, 1.0, 1.0, 2)))
    with pytest.raises(InputError, match="handover"):
        ErrorModel(1.0, 1.0, 2, handover_km=-1.0)
