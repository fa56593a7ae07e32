"""The eq 5-7 gradient estimator and the Jacobian updates (geomagnav.navigators.gradient)."""

import math
import warnings

import numpy as np
import pytest

from geomagnav.core.angles import bearing_deg, wrap180
from geomagnav.field.elements import FieldElements, elements_from_xyz
from geomagnav.navigators import GradientHeadingEstimator, JacobianEstimator
from geomagnav.navigators.gradient import meridian_heading, newton_direction, noise_weights
from geomagnav.sim import Observation


def test_probes_then_exact_jacobian_and_eq7_heading(plane):
    est = GradientHeadingEstimator()
    dest = (-30000.0, 40000.0)
    est.reset(plane.destination(*dest))
    assert est.update(plane.obs(0, 0.0, 0.0)) == 0.0 and est.probing  # θ1 = 0
    assert est.update(plane.obs(1, 5000.0, 0.0, 0.0, 5000.0)) == 90.0  # θ2 = 90
    theta = est.update(plane.obs(2, 5000.0, 5000.0, 90.0, 5000.0))
    assert not est.probing
    np.testing.assert_allclose(est.jacobian, plane.G, rtol=1e-9)
    assert theta == pytest.approx(bearing_deg(dest[0] - 5000.0, dest[1] - 5000.0), abs=1e-6)


@pytest.mark.parametrize("bearing", [30.0, 120.0, 210.0, 300.0])
def test_eq7_heading_is_quadrant_correct(bearing, plane):
    t = math.radians(bearing)
    target = np.array([math.cos(t), math.sin(t)]) * 50000.0
    error = -(plane.G @ target)  # S_k - S_d with the vehicle at the origin
    dn, de = newton_direction(plane.G, error, np.ones(2))
    assert bearing_deg(dn, de) == pytest.approx(bearing, abs=1e-6)


def test_unexplained_share_is_zero_where_eq7_matches_the_signature_and_one_at_a_minimum(plane):
    est = GradientHeadingEstimator()
    est.reset(plane.destination(-30000.0, 40000.0))
    assert math.isnan(est.unexplained)  # no Δ during the probes
    for k, (n, e) in enumerate([(0, 0), (5000, 0), (5000, 5000)]):
        est.update(plane.obs(k, n, e, 0.0, 5000.0))
    assert est.unexplained == pytest.approx(0.0, abs=1e-9)  # a linear field: Δ explains all of e
    b = est.jac._diff(est._current, est.target) * est.weights
    u = np.array([-b[1], b[0]]) / est.weights  # W·u ⟂ W·e: J's only column sees none of e
    est.jac.J = np.outer(u, [1.0, 0.0]) * 1e-6
    est.solve()
    assert math.hypot(*est.delta) < 1e-12 and est.unexplained == pytest.approx(1.0)


def test_noise_weights_put_each_element_error_in_nt_of_the_measured_vector():
    b = np.array([30000.0, -2500.0, 24000.0])
    s = elements_from_xyz(*b)
    w = noise_weights(("Bx", "By", "Bz", "F", "H", "D", "I"), s)
    np.testing.assert_array_equal(w[:5], 1.0)
    rng = np.random.default_rng(0)
    for _ in range(20):  # a small change of the vector: |δB| >= the weighted change of each element
        db = rng.normal(0.0, 5.0, 3)
        t = elements_from_xyz(*(b + db))
        for c, wc in zip(("D", "I"), w[5:]):
            assert abs(wc * (getattr(t, c) - getattr(s, c))) <= np.linalg.norm(db) * (1 + 1e-3)
    horizontal = np.array([-b[1], b[0], 0.0]) / math.hypot(b[0], b[1])  # across H: D alone moves
    t = elements_from_xyz(*(b + 3.0 * horizontal))
    assert w[5] * (t.D - s.D) == pytest.approx(3.0, rel=1e-3)
    with pytest.raises(ValueError, match="weighting"):
        GradientHeadingEstimator(weighting="eq9")


def test_collinear_moves_update_only_the_observed_direction(plane):
    jac = JacobianEstimator(("D", "I"), window=2, min_angle_deg=20.0)
    for n, e in [(0, 0), (5000, 0), (5000, 5000)]:
        jac.add(plane.S0 + plane.G @ np.array([n, e]), n, e)
    J0 = jac.J.copy()
    # the field's east gradient changes; moving due east observes only that column
    G2 = plane.G.copy()
    G2[:, 1] *= 2.0
    base = plane.S0 + plane.G @ np.array([5000.0, 5000.0])
    jac.add(base + G2 @ np.array([0.0, 5000.0]), 5000.0, 10000.0)
    np.testing.assert_allclose(jac.J[:, 0], J0[:, 0])  # north column kept
    np.testing.assert_allclose(jac.J[:, 1], G2[:, 1])


def test_nan_reading_is_skipped_and_predicted(plane):
    est = GradientHeadingEstimator()
    est.reset(plane.destination(-30000.0, 40000.0))
    for k, (n, e) in enumerate([(0, 0), (5000, 0), (5000, 5000)]):
        est.update(plane.obs(k, n, e, 0.0, 5000.0))
    nan = FieldElements(*([math.nan] * 7))
    theta = est.update(Observation(3, 0.3, nan, 2000.0, 9000.0, 120.0, 5000.0))
    assert math.isfinite(theta)
    assert theta == pytest.approx(bearing_deg(-32000.0, 31000.0), abs=1e-6)


# evolutionary: tests/test_navigators_evolutionary.py (its search pays for evaluations in moves)


def test_relaxed_broyden_update_moves_j_by_eta_of_the_innovation(plane):
    jac = JacobianEstimator(("D", "I"), update="broyden", damping=0.5)
    for n, e in [(0, 0), (5000, 0), (5000, 5000)]:
        jac.add(plane.S0 + plane.G @ np.array([n, e]), n, e)
    np.testing.assert_allclose(jac.J, plane.G, rtol=1e-9)  # first estimate: exact from the probes
    jump = np.array([0.01, -0.02])
    jac.add(plane.S0 + plane.G @ np.array([5000.0, 10000.0]) + jump, 5000.0, 10000.0)
    np.testing.assert_allclose(jac.J[:, 1] - plane.G[:, 1], 0.5 * jump / 5000.0, rtol=1e-9)
    np.testing.assert_allclose(jac.J[:, 0], plane.G[:, 0], rtol=1e-9)


def test_quiet_damping_averages_noise_like_innovations_and_follows_a_lasting_change_at_eta(plane):
    rng = np.random.default_rng(0)
    jacs = {q: JacobianEstimator(("D", "I"), update="broyden", damping=0.25, quiet_damping=q) for q in (None, 0.05)}
    errors = {q: [] for q in jacs}
    for k in range(200):  # the probes north and east, then a straight leg east
        p = np.array([5000.0 * min(k, 1), 5000.0 * max(k - 1, 0)])
        s = plane.S0 + plane.G @ p + rng.normal(0.0, 2e-3, 2)
        for q, jac in jacs.items():
            jac.add(s, *p)
            if k > 50:
                errors[q].append(jac.J[:, 1] - plane.G[:, 1])
    rms = {q: float(np.sqrt(np.mean(np.square(e)))) for q, e in errors.items()}
    assert rms[0.05] < 0.4 * rms[None]  # J's east column averages the noise over ~20 moves, not ~4
    jac = jacs[0.05]
    jump = np.array([0.5, -0.4])  # far outside the innovations' scale, twice
    for expected in (0.05, 0.25):  # one outlier is averaged; the second in a row moves J at η
        before = jac.J.copy()
        jac.add(jac.last_s + jac.J @ np.array([0.0, 5000.0]) + jump, jac.last_p[0], jac.last_p[1] + 5000.0)
        np.testing.assert_allclose(jac.J[:, 1] - before[:, 1], expected * jump / 5000.0, rtol=1e-9)


def test_innovation_gate_tells_a_bending_field_from_noise_and_from_one_outlying_reading():
    from geomagnav.navigators.gradient import InnovationGate

    rng = np.random.default_rng(0)
    gate = InnovationGate(gate=3.0)
    verdicts = [gate(rng.normal(0.0, 1.0, 3)) for _ in range(200)]
    assert verdicts[:10] == [None] * 10 and not any(verdicts[10:])  # Gaussian noise: never loud
    outlier = np.array([0.0, 9.0, 0.0])
    assert gate(outlier) is False and gate(-outlier) is False  # one bad reading: two differences, either sign
    assert gate(np.zeros(3)) is False
    bend = np.array([0.0, 0.0, 6.0])
    assert [gate(bend) for _ in range(3)] == [False, True, True]  # the same side, move after move
    assert len(gate.innovations) == 40  # the loud ones never enter the scale


def test_the_estimator_reports_the_gates_verdict_on_each_reading(plane):
    assert JacobianEstimator(("D", "I"), update="broyden", damping=0.25).innovation_gate is None  # no one asks
    jac = JacobianEstimator(("D", "I"), update="broyden", damping=0.25, judge_innovations=True)
    rng = np.random.default_rng(1)
    for k in range(30):
        p = np.array([5000.0 * min(k, 1), 5000.0 * max(k - 1, 0)])
        jac.add(plane.S0 + plane.G @ p + rng.normal(0.0, 2e-3, 2), *p)
        assert jac.loud is (None if k < 13 else False)  # the probes give J; then 10 innovations give the scale
    for _ in range(2):
        p = jac.last_p + np.array([0.0, 5000.0])
        jac.add(jac.last_s + jac.J @ np.array([0.0, 5000.0]) + np.array([0.0, 0.1]), *p)
    assert jac.loud is True
    jac.add(np.array([math.nan, 1.0]), *(jac.last_p + 5000.0))
    assert jac.loud is None  # no innovation without a reading


def _elements(D, I):  # noqa: E741 -- the paper's symbol
    return FieldElements(Bx=math.nan, By=math.nan, Bz=math.nan, F=math.nan, H=math.nan, I=I, D=D)


@pytest.mark.parametrize(("d", "i_dest", "expected"), [(-4.0, 40.0, 356.0), (-4.0, 20.0, 176.0), (170.0, 31.0, 170.0)])
def test_meridian_heading_points_to_magnetic_north_where_the_destination_dips_more(d, i_dest, expected):
    assert meridian_heading(_elements(d, 30.0), _elements(0.0, i_dest)) == pytest.approx(expected)


def test_meridian_heading_is_nan_without_a_reading():
    assert math.isnan(meridian_heading(_elements(math.nan, 30.0), _elements(0.0, 40.0)))
    assert math.isnan(meridian_heading(_elements(3.0, 30.0), _elements(0.0, math.nan)))


def test_meridian_heading_faces_the_destination_on_the_real_field():
    """WMM2020: for 500 random routes of 150-500 km within 60° of the equator, the heading lies
    within 90° of the true bearing for most (a dipole's meridian, not the real field's)."""
    from pyproj import Geod

    from geomagnav.field.models import CautionWarning, get_model

    rng = np.random.default_rng(0)
    n = 500
    lat, lon = rng.uniform(-60, 60, n), rng.uniform(-180, 180, n)
    az, dist = rng.uniform(0, 360, n), rng.uniform(150e3, 500e3, n)
    lon2, lat2, _ = Geod(ellps="WGS84").fwd(lon, lat, az, dist)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CautionWarning)  # a few points near the south magnetic pole
        model = get_model("wmm2020")
        a, b = model(lat, lon, 0.0, 2021.0), model(lat2, lon2, 0.0, 2021.0)
    off = np.abs(wrap180(meridian_heading(a, b) - az))
    assert np.mean(off < 90.0) > 0.85


def test_probe_headings_north_east_as_printed_or_either_side_of_the_meridian():
    from geomagnav.navigators.gradient import PROBE_HEADINGS, probe_headings

    here, there = _elements(-4.0, 30.0), _elements(0.0, 40.0)  # the meridian towards there: 356°
    assert probe_headings("north-east", 30.0, here, there) == PROBE_HEADINGS
    assert probe_headings("meridian", 30.0, here, there) == pytest.approx((326.0, 26.0))
    assert probe_headings("meridian", 30.0, _elements(math.nan, 30.0), there) == PROBE_HEADINGS
    with pytest.raises(ValueError, match="unknown probes"):
        probe_headings("south", 30.0, here, there)


class _VectorPlane:
    """(Bx, By, Bz) nT linear in (north, east) m: a main field's 6.2 nT/km (Frobenius)."""

    G = np.array([[3e-3, 1e-3], [-2e-3, 2.5e-3], [4e-3, -1.5e-3]])
    S0 = np.array([25000.0, -3000.0, 40000.0])

    def obs(self, k, n, e, last=math.nan):
        from geomagnav.field.elements import FieldElements
        from geomagnav.sim.observation import Observation

        bx, by, bz = self.S0 + self.G @ np.array([n, e])
        return Observation(k, 0.1 * k, FieldElements(bx, by, bz, math.nan, math.nan, math.nan, math.nan),
                           n, e, last, 5000.0 if k else 0.0)

    def estimator(self):
        from geomagnav.field.elements import FieldElements
        from geomagnav.navigators.gradient import GradientHeadingEstimator
        from geomagnav.sim.observation import Destination

        sd, so = (FieldElements(*(self.S0 + self.G @ np.array(p)), math.nan, math.nan, math.nan, math.nan)
                  for p in ((-100000.0, 250000.0), (0.0, 0.0)))
        est = GradientHeadingEstimator(("Bx", "By", "Bz"), update="broyden", damping=0.25)
        est.reset(Destination(sd, so, 0.02, ("Bx", "By", "Bz"), "rms"))
        return est


def _fly_east(est, plane, restorer, k0, n, e0, steps):
    """Straight 5 km moves east from (n, e0); the gradient norm after each, nT/km."""
    from geomagnav.navigators.gradient import gradient_nt_km

    out = []
    for j in range(1, steps + 1):
        est.update(plane.obs(k0 + j, n, e0 + 5000.0 * j, 90.0))
        out.append(gradient_nt_km(est) if restorer is None else restorer(est))
    return out


@pytest.mark.parametrize("restore", [False, True])
def test_the_across_restorer_takes_back_a_stale_anomaly_gradient_across_a_straight_track(restore):
    from geomagnav.navigators.gradient import REGULAR_GRADIENT_NT_KM, AcrossRestorer

    plane = _VectorPlane()
    est = plane.estimator()
    restorer = AcrossRestorer(patience=5) if restore else None
    for k, (n, e) in enumerate([(0.0, 0.0), (5000.0, 0.0), (5000.0, 5000.0)]):
        est.update(plane.obs(k, n, e, 0.0))
        if restorer is not None:
            restorer(est)
    np.testing.assert_allclose(est.jacobian, plane.G, rtol=1e-9)
    assert _fly_east(est, plane, restorer, 2, 5000.0, 5000.0, 10) == pytest.approx([6.20] * 10, abs=0.01)
    est.jac.J[:, 0] += np.array([0.03, -0.02, 0.01])  # a turn inside an anomaly left its gradient across
    grads = _fly_east(est, plane, restorer, 12, 5000.0, 55000.0, 12)
    np.testing.assert_allclose(est.jacobian[:, 1], plane.G[:, 1], rtol=1e-6)  # along the track: fresh
    if not restore:
        assert min(grads) > REGULAR_GRADIENT_NT_KM  # the anomaly's cross-track part stays in J
        return
    assert all(g > REGULAR_GRADIENT_NT_KM for g in grads[:4]) and grads[4] < REGULAR_GRADIENT_NT_KM
    np.testing.assert_allclose(est.jacobian, plane.G, rtol=1e-6)  # the part across is the regular J's again
    p = np.array([5000.0, 55000.0 + 5000.0 * 12])
    dn, de = est.delta
    np.testing.assert_allclose(p + np.array([dn, de]), [-100000.0, 250000.0], rtol=1e-6)  # eq 7 solved again


def test_the_across_restorer_leaves_a_regular_or_along_track_irregular_j_alone():
    from geomagnav.navigators.gradient import AcrossRestorer

    plane = _VectorPlane()
    plain, guarded, restorer = plane.estimator(), plane.estimator(), AcrossRestorer(patience=1)
    rng = np.random.default_rng(0)
    for k in range(40):  # probes, then a wandering track in the regular field, with noise
        n, e = 5000.0 * k * np.cos(0.2 * k), 5000.0 * k
        o = plane.obs(k, n + rng.normal(0, 50), e, 90.0)
        plain.update(o)
        guarded.update(o)
        restorer(guarded)
        assert plain.theta == guarded.theta
    np.testing.assert_array_equal(plain.jacobian, guarded.jacobian)
    dp = guarded.jac.moves[-1][0]
    guarded.jac.J += np.outer([0.03, -0.02, 0.01], dp / np.hypot(*dp))  # irregular along the last move
    before = guarded.jacobian.copy()
    restorer(guarded)
    np.testing.assert_array_equal(guarded.jacobian, before)


def test_the_across_restorer_probes_again_where_the_leg_had_no_regular_step():
    from geomagnav.navigators.gradient import REGULAR_GRADIENT_NT_KM, AcrossRestorer, gradient_nt_km

    plane = _VectorPlane()
    est = plane.estimator()
    for k, (n, e) in enumerate([(0.0, 0.0), (5000.0, 0.0), (5000.0, 5000.0)]):
        est.update(plane.obs(k, n, e, 0.0))
    est.jac.J[:, 0] += np.array([0.03, -0.02, 0.01])  # the probes measured an anomaly's gradient
    restorer = AcrossRestorer(patience=5)  # no J_r: the leg started inside the anomaly
    grads = _fly_east(est, plane, restorer, 2, 5000.0, 5000.0, 5)
    assert all(g > REGULAR_GRADIENT_NT_KM for g in grads[:4]) and math.isnan(grads[4])
    assert est.probing and est.jacobian is None and est.delta is None
    assert est.theta == pytest.approx(180.0)  # 90° from the last move (east)
    est.update(plane.obs(8, 0.0, 30000.0, 180.0))  # the probe move south
    assert not est.probing
    np.testing.assert_allclose(est.jacobian, plane.G, rtol=1e-6)  # eq 6 over the last two moves
    assert restorer(est) == gradient_nt_km(est) < REGULAR_GRADIENT_NT_KM
    assert restorer.j_regular is not None
