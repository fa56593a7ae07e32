"""UTMProjection: the paper's L_o, L_d (zone 53N, International 1924), round trips, bad input."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from geomagnav.core.errors import ConfigError, InputError
from geomagnav.geo import UTMProjection, available_ellipsoids

from helpers.config_edits import FUZZ, one_line
from helpers.numbers import LAT, LON


PAPER = {  # §4.1: (lat, lon) -> (easting, northing) as printed
    (22.6, 132.9): (284116.65, 2500794.34),
    (20.8, 136.0): (604074.88, 2300365.07),
}


@pytest.fixture(scope="module")
def utm53():
    return UTMProjection(53, northern=True, ellipsoid="intl")


@pytest.mark.parametrize(("latlon", "printed"), PAPER.items())
def test_paper_positions_within_5_cm(utm53, latlon, printed):
    easting, northing = utm53.forward(*latlon)
    assert isinstance(easting, float) and isinstance(northing, float)
    assert abs(easting - printed[0]) <= 0.05
    assert abs(northing - printed[1]) <= 0.05


def test_wgs84_does_not_reproduce_the_paper():
    easting, northing = UTMProjection(53, ellipsoid="WGS84").forward(22.6, 132.9)
    assert math.hypot(easting - 284116.65, northing - 2500794.34) > 1.0


def test_straight_line_is_377_55_km(utm53):
    (e0, n0), (e1, n1) = (utm53.forward(*p) for p in PAPER)
    assert math.hypot(e1 - e0, n1 - n0) / 1000.0 == pytest.approx(377.55, abs=0.005)


def test_arrays_match_scalars(utm53):
    lats, lons = np.array([22.6, 20.8]), np.array([132.9, 136.0])
    easting, northing = utm53.forward(lats, lons)
    assert easting.shape == (2,)
    for k in range(2):
        assert (easting[k], northing[k]) == utm53.forward(lats[k], lons[k])
    lat, lon = utm53.inverse(easting, northing)
    np.testing.assert_allclose(lat, lats, atol=1e-9)
    np.testing.assert_allclose(lon, lons, atol=1e-9)
    for k in range(2):  # the one-point path gives the array path's bits, as Python floats
        point = utm53.inverse(float(easting[k]), float(northing[k]))
        assert point == (lat[k], lon[k]) and all(type(v) is float for v in point)
        assert utm53.inverse(np.float64(easting[k]), int(northing[k])) == tuple(
            float(v) for v in utm53.inverse(np.array(easting[k]), np.array(float(int(northing[k])))))


@settings(max_examples=200, deadline=None, derandomize=True)
@given(
    lat=st.floats(-79.0, 83.0),
    dlon=st.floats(-6.0, 6.0),
    zone=st.integers(1, 60),
    ellipsoid=st.sampled_from(["intl", "WGS84", "GRS80", "clrk66"]),
)
def test_forward_inverse_round_trip(lat, dlon, zone, ellipsoid):
    projection = UTMProjection(zone, northern=lat >= 0.0, ellipsoid=ellipsoid)
    central = projection.central_meridian
    easting, northing = projection.forward(lat, (central + dlon + 180.0) % 360.0 - 180.0)
    lat2, lon2 = projection.inverse(easting, northing)
    assert lat2 == pytest.approx(lat, abs=1e-8)
    assert ((lon2 - central - dlon + 180.0) % 360.0 - 180.0) == pytest.approx(0.0, abs=1e-8)


def test_central_meridian_and_wrapped_longitude(utm53):
    assert utm53.central_meridian == 135.0
    assert utm53.forward(0.0, 135.0) == pytest.approx((500000.0, 0.0))
    assert UTMProjection(1).forward(10.0, 180.5) == pytest.approx(UTMProjection(1).forward(10.0, -179.5))


def test_southern_hemisphere_false_northing():
    north = UTMProjection(53, northern=True).forward(-10.0, 135.0)[1]
    south = UTMProjection(53, northern=False).forward(-10.0, 135.0)[1]
    assert south - north == pytest.approx(10_000_000.0)


@pytest.mark.parametrize("zone", [0, 61, -3, 5.5, True])
def test_bad_zone(zone):
    with pytest.raises(InputError, match="zone"):
        UTMProjection(zone)


def test_unknown_ellipsoid_lists_valid_names():
    with pytest.raises(InputError, match="unknown ellipsoid 'hayford'.*intl.*WGS84"):
        UTMProjection(53, ellipsoid="hayford")
    assert "intl" in available_ellipsoids()


@pytest.mark.parametrize(
    ("lat", "lon"),
    [(91.0, 135.0), (math.nan, 135.0), (22.0, math.inf), (0.0, 400.0), (0.0, -45.0), (10.0, 225.0)],
)
def test_bad_forward_input(utm53, lat, lon):
    with pytest.raises(InputError):
        utm53.forward(lat, lon)


def test_inverse_outside_domain(utm53):
    with pytest.raises(InputError):
        utm53.inverse(1e12, 1e12)
    with pytest.raises(InputError):
        utm53.inverse(math.nan, 0.0)


@FUZZ
@given(lat=LAT, lon=LON, zone=st.integers(-5, 70), inverse=st.booleans())
def test_random_utm_inputs_raise_input_error_or_give_finite_values(lat, lon, zone, inverse):
    try:
        proj = UTMProjection(zone, northern=True, ellipsoid="intl")
        out = proj.inverse(np.asarray(lon, float) * 1e3, np.asarray(lat, float) * 1e4) if inverse else proj.forward(lat, lon)
    except (InputError, ConfigError) as err:
        assert one_line(str(err))
        return
    assert all(np.all(np.isfinite(v)) for v in out)
