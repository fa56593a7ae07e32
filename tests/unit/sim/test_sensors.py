"""Unit tests of the sensor and environment models (geomagnav.sim.sensors)."""

import math

import numpy as np
import pytest

from geomagnav.core.errors import InputError
from geomagnav.field.elements import elements_from_xyz
from geomagnav.sim.sensors import BlackoutBox, ExecutionErrors, Magnetometer, OceanCurrent


TRUE = elements_from_xyz(35750.0, -2700.0, 21400.0)


def test_magnetometer_noise_and_bias_statistics():
    mag = Magnetometer(noise_nt=(2.0, 4.0, 8.0), bias_nt=(10.0, 0.0, -5.0))
    rng = np.random.default_rng(0)
    r = np.array([mag.measure(TRUE, 0, 0, rng).vector(("Bx", "By", "Bz")) for _ in range(4000)])
    err = r - TRUE.vector(("Bx", "By", "Bz"))
    np.testing.assert_allclose(err.mean(axis=0), [10.0, 0.0, -5.0], atol=0.5)
    np.testing.assert_allclose(err.std(axis=0), [2.0, 4.0, 8.0], rtol=0.06)


def test_derived_elements_follow_the_noisy_components():
    m = Magnetometer(noise_nt=(50.0, 50.0, 50.0)).measure(TRUE, 0, 0, np.random.default_rng(3))
    again = elements_from_xyz(m.Bx, m.By, m.Bz)
    assert (m.D, m.I, m.F) == (again.D, again.I, again.F)
    assert m.D != TRUE.D


def test_dropouts_blackout_and_outliers():
    rng = np.random.default_rng(0)
    drop = Magnetometer(dropout_probability=0.3)
    lost = [math.isnan(drop.measure(TRUE, 0, 0, rng).D) for _ in range(2000)]
    assert 0.25 < np.mean(lost) < 0.35
    box = Magnetometer(blackout=(BlackoutBox(20, 21, 133, 134),))
    assert math.isnan(box.measure(TRUE, 20.5, 133.5, rng).Bx)
    assert box.measure(TRUE, 22.0, 133.5, rng).Bx == TRUE.Bx
    spikes = Magnetometer(outlier_probability=1.0, outlier_nt=1000.0)
    assert abs(spikes.measure(TRUE, 0, 0, rng).Bx - TRUE.Bx) > 1.0


@pytest.mark.parametrize("lon, inside", [(175.0, True), (-175.0, True), (-170.0, True), (-169.0, False),
                                         (169.0, False), (0.0, False)])
def test_a_blackout_box_across_180_degrees_wraps(lon, inside):
    assert BlackoutBox(-10.0, 10.0, 170.0, 190.0).contains(0.0, lon) is inside
    assert BlackoutBox(-10.0, 10.0, -10.0, 10.0).contains(0.0, 5.0)


def test_same_generator_seed_same_readings():
    mag = Magnetometer(noise_nt=(1.0, 1.0, 1.0), dropout_probability=0.1)
    a = [mag.measure(TRUE, 0, 0, g).Bx for g in [np.random.default_rng(7)] for _ in range(50)]
    b = [mag.measure(TRUE, 0, 0, g).Bx for g in [np.random.default_rng(7)] for _ in range(50)]
    assert np.array_equal(a, b, equal_nan=True)


def test_execution_errors():
    rng = np.random.default_rng(0)
    ex = ExecutionErrors(heading_noise_deg=1.0, speed_bias=0.1, speed_sigma=0.0)
    h, d = ex.execute(359.9, 1000.0, rng)
    assert 0.0 <= h < 360.0
    assert d == pytest.approx(1100.0)
    with pytest.raises(InputError):
        ExecutionErrors(heading_noise_deg=-1.0)


def test_currents():
    rng = np.random.default_rng(0)
    assert OceanCurrent().drift(1.0, rng) == (0.0, 0.0)
    assert OceanCurrent("uniform", 0.5, -0.25).drift(0.1, rng) == pytest.approx((180.0, -90.0))
    gm = OceanCurrent("gauss-markov", 0.0, 0.0, sigma_mps=0.3, correlation_h=2.0)
    drifts = np.array([gm.drift(0.1, rng) for _ in range(20000)]) / 360.0  # m/s
    assert drifts.std(axis=0) == pytest.approx([0.3, 0.3], rel=0.15)
    assert abs(np.corrcoef(drifts[:-1, 0], drifts[1:, 0])[0, 1] - math.exp(-0.05)) < 0.02
    with pytest.raises(InputError, match="current kind"):
        OceanCurrent("tidal")
