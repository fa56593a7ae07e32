"""Training data: survey legs, records and windows (eq 18-22), the feature builder, the
destination track and the anchor frame of the region-free inputs.
"""

import math

import numpy as np
import pytest

from geomagnav.core.angles import wrap180
from geomagnav.learning.config import load_training_config
from geomagnav.learning.data import (
    DestinationTrack,
    FeatureBuilder,
    LegRecords,
    Windows,
    anchor_frame,
    make_windows,
    mirror_across,
    sample_legs,
    split_missions,
    to_anchor_frame,
    window_starts,
)
from helpers.geometry import reflect_across


def _legs(n=4, length=(70, 45, 90, 41), F=2):
    out = []
    for i in range(n):
        m = length[i]
        j = np.arange(m, dtype=float)
        out.append(LegRecords(x=np.stack([j + 1000 * i] * F, 1), y=j + 1000 * i, t=j + 1000 * i + 0.5,
                              theta_calc=np.full(m, np.nan)))
    return out


def test_window_starts():
    assert list(window_starts(45, 20, 20)) == [0]
    assert list(window_starts(40, 20, 20)) == [0]
    assert list(window_starts(39, 20, 20)) == []
    assert list(window_starts(44, 20, 2)) == [0, 2, 4]
    assert list(window_starts(44, 20, 2, offset=1)) == [1, 3]
    assert list(window_starts(45, 20, 20, offset=5)) == [5]


def test_window_offsets_shift_each_leg():
    legs = _legs()
    w = make_windows(legs, 20, 20, [0, 2], offsets=[3, 7])
    assert list(zip(w.mission, w.start)) == [(0, 3), (0, 23), (2, 7), (2, 27), (2, 47)]
    np.testing.assert_array_equal(w.Y[0], legs[0].y[3:23])


def test_windows_follow_eq_18_22():
    legs = _legs()
    w = make_windows(legs, 20, 20)
    assert w.X.shape[1:] == (20, 2) and w.Y.shape[1:] == (20,) and w.target.shape[1:] == (20,)
    for X, Y, tg, m, s in zip(w.X, w.Y, w.target, w.mission, w.start):
        base = 1000 * m
        np.testing.assert_array_equal(Y, base + np.arange(s, s + 20))  # Y_n: records s..s+T-1
        np.testing.assert_array_equal(X[:, 0], Y)
        np.testing.assert_array_equal(tg, base + np.arange(s + 20, s + 40) + 0.5)  # next window's truth
    assert sorted(set(w.mission)) == [0, 1, 2, 3]


def test_split_by_mission_shares_no_window_or_step():
    rng = np.random.default_rng(3)
    fit, val, test = split_missions(50, 0.7, 0.2, rng)
    assert (len(fit), len(val), len(test)) == (28, 7, 15)
    assert not (set(fit) & set(val) or set(fit) & set(test) or set(val) & set(test))
    assert sorted([*fit, *val, *test]) == list(range(50))
    legs = _legs(4)
    fit, val, test = split_missions(4, 0.7, 0.2, rng)
    steps = [set(make_windows(legs, 20, 5, ids).Y.ravel()) for ids in (fit, val, test)]
    assert not (steps[0] & steps[1] or steps[0] & steps[2] or steps[1] & steps[2])
    with pytest.raises(ValueError):
        split_missions(2, 0.7, 0.2, rng)


def test_survey_legs_avoid_the_anomaly_box_and_respect_lengths(base_spec):
    rng = np.random.default_rng(0)
    proj = base_spec.projection
    cfg = load_training_config(preset="paper").model_copy(update={"data": load_training_config(preset="paper").data.model_copy(
        update={"n_missions": 12, "min_leg_km": 150.0, "max_leg_km": 250.0})})
    pairs = sample_legs(cfg, proj, rng)
    assert len(pairs) == cfg.data.n_missions
    box = cfg.data.exclude[0]
    for a, b in pairs:
        lat = np.linspace(a[0], b[0], 200)
        lon = np.linspace(a[1], b[1], 200)
        inside = (lat >= box.lat_min) & (lat <= box.lat_max) & (lon >= box.lon_min) & (lon <= box.lon_max)
        assert not inside.any()
        ea, na = proj.forward(*a)
        eb, nb = proj.forward(*b)
        assert 150.0 <= math.hypot(ea - eb, na - nb) / 1000 <= 250.0


def test_legs_anywhere_are_seeded_long_enough_and_outside_the_caution_zones(tiny_config, base_spec):
    import pyproj

    from geomagnav.field.field import GeomagneticField

    field = GeomagneticField("wmm2020")
    cfg = tiny_config.model_copy(update={"data": tiny_config.data.model_copy(update={"n_missions": 40, "min_h_nt": 20000.0})})
    pairs = sample_legs(cfg, base_spec.projection, np.random.default_rng(5), field, 2021.0)
    assert pairs == sample_legs(cfg, base_spec.projection, np.random.default_rng(5), field, 2021.0)
    geod = pyproj.Geod(ellps="WGS84")
    for a, b in pairs:
        assert 150.0 - 1e-6 <= geod.inv(a[1], a[0], b[1], b[0])[2] / 1000.0 <= 250.0 + 1e-6
        assert cfg.data.region.contains(*a) and cfg.data.region.contains(*b)
        pts = [(a[0], a[1]), (b[0], b[1])] + [(la, lo) for lo, la in geod.npts(a[1], a[0], b[1], b[0], 7)]
        assert all(field(la, lo, 0.0, 2021.0).H >= 20000.0 for la, lo in pts)
    lats = np.array([a[0] for a, _ in pairs])
    assert lats.min() < -10.0 and lats.max() > 10.0  # both hemispheres


def test_leg_projection_is_the_zone_of_the_midpoint(base_spec):
    from geomagnav.learning.data import leg_projection

    base = base_spec.projection
    assert leg_projection((22.6, 132.9), (20.8, 136.0), base, "pairs") is base
    p = leg_projection((-30.0, -41.0), (-32.0, -38.0), base, "anywhere")
    assert (p.zone, p.northern, p.ellipsoid) == (24, False, base.ellipsoid)


def test_generated_records_are_consistent(tiny_config, tiny_legs):
    legs = tiny_legs
    assert len(legs) == tiny_config.data.n_missions
    for rec in legs:
        assert rec.x.shape == (len(rec), 6)  # delta, anchor, grad
        assert np.all(np.isfinite(rec.x)) and np.all(np.isfinite(rec.y)) and np.all(np.isfinite(rec.t))
        spread = tiny_config.data.probe_spread_deg  # the survey's probes: either side of the magnetic meridian
        assert wrap180(rec.y[1] - rec.y[0]) == pytest.approx(2.0 * spread)
        np.testing.assert_array_equal(rec.x[0, :4], 0.0)  # Δ unknown after one probe
        assert np.all(np.hypot(rec.x[2:, 2], rec.x[2:, 3]) > 0.0)  # the anchor exists after both
        assert set(np.unique(rec.x[:, 5])) <= {0.0, 1.0}  # the regular-gradient flag
        # after the probes, the survey flies the true bearing ± its excursion
        assert np.median(np.abs(wrap180(rec.y[2:] - rec.t[2:]))) < 3 * tiny_config.data.excursion_deg
        # the calculated heading θ' (eq 7) is replayed along the leg
        assert np.isfinite(rec.theta_calc[2:]).all()


def test_feature_builder_holds_last_reading_on_dropout():
    from geomagnav.field.elements import FieldElements
    from geomagnav.sim.observation import Destination, Observation

    def fe(d, i):
        return FieldElements(1.0, 1.0, 1.0, 1.0, 1.0, i, d)

    dest = Destination(fe(-3.0, 27.0), fe(-4.0, 31.0), 0.02, ("D", "I"), "rms")
    first = Observation(0, 0.0, fe(-4.0, 31.0), 1000.0, 2000.0, math.nan, 0.0)
    fb = FeatureBuilder(("dr", "sig", "sig_err", "leg", "origin"), dest, first)
    v = fb(Observation(1, 0.1, fe(-3.9, 30.5), 6000.0, 2000.0, 0.0, 5000.0))
    np.testing.assert_allclose(v, [5.0, 0.0, -3.9, 30.5, -0.9, 3.5, -1.0, 4.0, -4.0, 31.0])
    v2 = fb(Observation(2, 0.2, fe(math.nan, math.nan), 11000.0, 2000.0, 0.0, 5000.0))
    np.testing.assert_allclose(v2[2:4], [-3.9, 30.5])
    with pytest.raises(ValueError):
        FeatureBuilder(("nope",), dest, first)


def test_padded_windows_cover_the_first_steps_and_mask_the_end():
    T = 20
    m = 45
    j = np.arange(m, dtype=float)
    r = np.stack([j, -j], 1)
    leg = LegRecords(x=np.stack([j, j], 1), y=j, t=j + 0.5, theta_calc=np.full(m, np.nan), x0=np.array([-1.0, -1.0]), r=r)
    w = make_windows([leg], T, T, pad=True)
    assert list(w.start) == [-20, 0, 20]  # prediction at readings 0, 20 and 40
    np.testing.assert_array_equal(w.X[0], np.full((T, 2), -1.0))  # no record yet: x_0 repeated
    assert np.isnan(w.Y[0]).all()
    np.testing.assert_array_equal(w.target[0], j[:T] + 0.5)  # the first window's truth is records 0..T-1
    np.testing.assert_array_equal(w.displacement[0], r[:T])
    assert np.isfinite(w.target[2][:5]).all() and np.isnan(w.target[2][5:]).all()  # past the leg's end: masked
    assert np.isnan(w.displacement[2][5:]).all()
    assert list(window_starts(45, 20, 20, pad=True)) == [-20, 0, 20]


def test_feature_builder_signature_elements():
    from geomagnav.field.elements import FieldElements
    from geomagnav.sim.observation import Destination, Observation

    def fe(f, i):
        return FieldElements(1.0, 1.0, 1.0, f, 1.0, i, -3.0)

    dest = Destination(fe(45000.0, 27.0), fe(46000.0, 31.0), 0.02, ("F", "I"), "rms")
    first = Observation(0, 0.0, fe(46000.0, 31.0), 0.0, 0.0, math.nan, 0.0)
    fb = FeatureBuilder(("sig", "leg", "origin"), dest, first, signature=("F", "I"))
    np.testing.assert_allclose(fb(Observation(1, 0.1, fe(45900.0, 30.5), 0.0, 5000.0, 90.0, 5000.0)),
                               [45900.0, 30.5, 1000.0, 4.0, 46000.0, 31.0])
    with pytest.raises(ValueError, match="2 elements"):
        FeatureBuilder(("sig",), dest, first, signature=("F",))


def test_survey_records_carry_the_remaining_displacement(tiny_legs):
    legs = tiny_legs
    for rec in legs:
        assert rec.r.shape == (len(rec), 2) and rec.x0.shape == (rec.x.shape[1],)
        # the remaining displacement's direction is the true bearing of the record
        brg = np.degrees(np.arctan2(rec.r[:, 1], rec.r[:, 0])) % 360.0
        assert np.abs(wrap180(brg - rec.t)).max() < 1e-6


def test_destination_track_holds_through_irregular_or_inconsistent_steps_and_resets_on_agreement():
    track = DestinationTrack()
    dest = np.array([100.0, 50.0])
    assert np.allclose(track.update((0.0, 0.0), dest), dest) and track.accepted
    # a regular, consistent step moves P̂ by 20 % towards the implied destination
    p = np.array([10.0, 0.0])
    est = track.update(p, dest - p + (2.0, 0.0))
    assert track.accepted and np.allclose(est, dest + (0.4, 0.0))
    # an irregular gradient and a wild Δ are both ignored: P̂ holds (dead reckoning)
    held = est.copy()
    assert np.allclose(track.update((20.0, 0.0), (500.0, 500.0), regular=False), held) and not track.accepted
    assert np.allclose(track.update((30.0, 0.0), (-400.0, 300.0)), held) and not track.accepted
    # five consistent steps that disagree with P̂ reset it to their mean
    elsewhere = np.array([300.0, -200.0])
    for k in range(5):
        q = np.array([40.0 + 5 * k, 0.0])
        est = track.update(q, elsewhere - q)
    assert track.accepted and np.allclose(est, elsewhere)


def test_anchor_frame_is_invariant_to_the_legs_direction_and_length():
    rng = np.random.default_rng(0)
    groups = ("delta", "anchor", "grad")
    X = rng.normal(0, 100, (1, 20, 6))
    X[..., 4:] = rng.uniform(0, 1, (1, 20, 2))
    a = math.radians(73.0)
    rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    Y = X.copy()
    for c in (0, 2):
        Y[..., c : c + 2] = 3.0 * X[..., c : c + 2] @ rot.T  # rotated and 3x longer
    fx, phi_x, rho_x = anchor_frame(X, groups)
    fy, phi_y, rho_y = anchor_frame(Y, groups)
    np.testing.assert_allclose(fx, fy, atol=1e-9)
    np.testing.assert_allclose(rho_y, 3.0 * rho_x)
    np.testing.assert_allclose(fx[0, -1, 2:4], [1.0, 0.0], atol=1e-12)  # the last anchor is the unit axis
    np.testing.assert_allclose(fx[..., 4:], X[..., 4:])  # grad is not a vector


def test_mirror_across_is_the_anchor_frame_of_the_reflected_window():
    rng = np.random.default_rng(1)
    groups = ("delta", "anchor", "grad")
    X = rng.normal(0, 100, (1, 20, 6))
    X[..., 4:] = rng.uniform(0, 1, (1, 20, 2))
    R = reflect_across(X, groups, math.degrees(math.atan2(X[0, -1, 3], X[0, -1, 2])))  # across the last anchor's line
    fx, phi_x, _ = anchor_frame(X, groups)
    fr, phi_r, _ = anchor_frame(R, groups)
    np.testing.assert_allclose(phi_r, phi_x, atol=1e-9)  # the anchor lies on its own mirror line
    np.testing.assert_allclose(mirror_across(fx, groups), fr, atol=1e-9)
    np.testing.assert_array_equal(mirror_across(mirror_across(fx, groups), groups), fx)
    np.testing.assert_array_equal(mirror_across(fx, groups)[..., 4:], fx[..., 4:])  # grad is not a vector


def test_windows_that_end_during_the_probes_are_dropped_and_targets_follow_the_frame():
    X = np.zeros((2, 3, 6))
    X[1, -1, 2:4] = (0.0, 50.0)  # anchor due east, 50 km
    disp = np.zeros((2, 3, 2))
    disp[1] = (0.0, 40.0)  # (north, east): 40 km east
    w = Windows(X, np.zeros((2, 3)), np.full((2, 3), 90.0), np.arange(2), np.arange(2), disp)
    f = to_anchor_frame(w, ("delta", "anchor", "grad"))
    assert len(f) == 1 and f.frame_km.tolist() == [50.0]
    np.testing.assert_allclose(f.target, 0.0, atol=1e-9)  # due east is straight along the anchor
    np.testing.assert_allclose(f.displacement[0], [[40.0, 0.0]] * 3, atol=1e-9)


@pytest.mark.parametrize(("probes", "expected"), [("north-east", [0.0, 90.0]), ("meridian", [323.0, 23.0])])
def test_survey_flies_the_configured_probes_then_the_bearing(probes, expected):
    from geomagnav.field.elements import FieldElements
    from geomagnav.learning.data import SurveyNavigator
    from geomagnav.sim.observation import Destination, Observation

    def fe(i):  # D = -7°: the meridian towards a steeper inclination heads 353°
        return FieldElements(1.0, 1.0, 1.0, 45000.0, 1.0, i, -7.0)

    nav = SurveyNavigator(0.0, 0.5, np.random.default_rng(0), probes=probes, probe_spread_deg=30.0)
    nav.attach_truth(lambda: (0.0, 0.0, 0.0, 1000.0))  # the destination due east
    nav.reset(Destination(fe(35.0), fe(30.0), 0.02, ("F", "I"), "rms"), Observation(0, 0.0, fe(30.0), 0.0, 0.0, math.nan, 0.0))
    headings = [nav.step(Observation(k, 0.0, fe(30.0), 0.0, 0.0, 0.0, 0.0)).heading_deg for k in range(3)]
    np.testing.assert_allclose(headings, expected + [90.0])



def test_the_innovation_gate_keeps_a_bending_fields_delta_out_of_the_destination_track():
    from geomagnav.field.elements import FieldElements
    from geomagnav.sim.observation import Destination, Observation

    G = np.array([[3e-3, 1e-3], [-2e-3, 2.5e-3], [4e-3, -1.5e-3]])  # nT/m: a main field's 6.2 nT/km
    S0 = np.array([25000.0, -3000.0, 40000.0])

    def field(n, e, bend):  # a curvature (an anomaly's flank) from 100 km east on, if ``bend``
        s = S0 + G @ np.array([n, e])
        return s + (np.array([0.0, 0.0, 5e-8]) * max(e - 100000.0, 0.0) ** 2 if bend else 0.0)

    def fe(s):
        return FieldElements(*s, math.nan, math.nan, math.nan, math.nan)

    dest = Destination(fe(field(0.0, 400000.0, False)), fe(field(0.0, 0.0, False)), 0.02, ("Bx", "By", "Bz"), "rms")
    out = {}
    for gate in (False, True):
        rng = np.random.default_rng(3)
        track = [(5000.0 * min(k, 1), 5000.0 * max(k - 1, 0)) for k in range(40)]  # probes, then east
        first = Observation(0, 0.0, fe(field(0.0, 0.0, True)), 0.0, 0.0, math.nan, 0.0)
        fb = FeatureBuilder(("delta", "anchor", "grad"), dest, first, ("Bx", "By"), innovation_gate=gate)
        fb(first)
        flags = []
        for k, (n, e) in enumerate(track[1:], 1):
            s = field(n, e, True) + rng.normal(0.0, 1.0, 3)
            fb(Observation(k, 0.1 * k, fe(s), n, e, 0.0 if k == 1 else 90.0, 5000.0))
            flags.append((fb.regular, fb.trusted, fb.estimator.jac.loud))
        out[gate] = flags
    assert out[False][:20] == out[True][:20]  # a straight field: the same track
    assert all(regular for regular, _, _ in out[True])  # the bend stays below the main field's bound
    assert not any(loud is True and trusted for _, trusted, loud in out[True])  # a loud step is never accepted
    assert any(loud is True and trusted for _, trusted, loud in out[False])  # without the gate, some are


def test_distance_weighted_track_trusts_a_near_implied_destination_more_than_a_far_one():
    dest = np.array([0.0, 0.0])
    far = DestinationTrack(spread=0.1)
    far.update((300.0, 0.0), dest - (300.0, 0.0) + (0.0, 30.0))  # formed 300 km out, 30 km off
    near = far.update((20.0, 0.0), dest - (20.0, 0.0))  # 20 km out, exact; outside 0.5·20 + 5 km of P̂
    assert far.accepted and np.hypot(*(near - dest)) < 3.0
    # at a constant distance the gain tends to the constant rule's weight
    track = DestinationTrack(spread=0.1)
    gains = []
    for k in range(40):
        before = track.estimate
        est = track.update((0.0, 0.0), (100.0, 10.0 * (-1) ** k))
        if before is not None:
            gains.append(np.hypot(*(est - before)) / np.hypot(*((100.0, 10.0 * (-1) ** k) - before)))
    assert abs(gains[-1] - track.weight) < 1e-3 and gains[0] > gains[-1]


def test_distance_weighted_track_trusts_a_step_less_the_less_of_the_signature_error_it_explains():
    moved = []
    for unexplained in (0.0, 0.9, math.nan):
        track = DestinationTrack(spread=0.1)
        track.update((0.0, 0.0), (100.0, 0.0))
        moved.append(track.update((0.0, 0.0), (100.0, 20.0), unexplained=unexplained)[1])
    assert 0.0 < moved[1] < moved[0] and moved[2] == moved[0]  # NaN: no share known, as 0


def test_track_rewind_undoes_the_steps_before_the_field_turns_irregular():
    dest = np.array([100.0, 0.0])
    for rewind, expected in ((0, "bent"), (2, "straight")):
        track = DestinationTrack(rewind=rewind)
        for k in range(4):
            track.update((k, 0.0), dest - (k, 0.0))
        straight = track.estimate.copy()
        for k in (4, 5):  # the field bends before its gradient exceeds the bound
            track.update((k, 0.0), dest - (k, 0.0) + (0.0, 20.0))
        bent = track.estimate.copy()
        held = track.update((6.0, 0.0), (0.0, 300.0), regular=False)
        np.testing.assert_allclose(held, straight if expected == "straight" else bent)
        assert not np.allclose(bent, straight)


LINEAR_J = np.array([[3e-3, 1e-3], [-2e-3, 2.5e-3], [4e-3, -1.5e-3]])  # nT/m: d(Bx, By, Bz)/d(north, east)


def _linear_field(n, e):
    """(Bx, By, Bz) of a linear field at (north, east) m, the other elements NaN."""
    from geomagnav.field.elements import FieldElements

    s = np.array([25000.0, -3000.0, 40000.0]) + LINEAR_J @ np.array([n, e])
    return FieldElements(*s, math.nan, math.nan, math.nan, math.nan)


def test_an_unexplained_signature_error_probes_again_once_and_mends_j_across_the_track():
    from geomagnav.sim.observation import Destination, Observation

    fe = _linear_field

    dest = Destination(fe(50000.0, 300000.0), fe(0.0, 0.0), 0.02, ("Bx", "By", "Bz"), "rms")
    runs = {}
    for threshold in (None, 0.4):
        first = Observation(0, 0.0, fe(0.0, 0.0), 0.0, 0.0, math.nan, 0.0)
        fb = FeatureBuilder(("delta", "anchor", "grad"), dest, first, ("Bx", "By"), reprobe_unexplained=threshold)
        fb(first)
        n = e = 0.0
        heading, log = 0.0, []
        for k in range(1, 40):  # north, east (the probes), then north unless the builder probes
            n, e = n + 5000.0 * math.cos(math.radians(heading)), e + 5000.0 * math.sin(math.radians(heading))
            fb(Observation(k, 0.1 * k, fe(n, e), n, e, heading, 5000.0))
            if k == 2:
                fb.estimator.jac.J[:, 1] = [1.5e-3, -1e-3, 2.2e-3]  # the probes erred across the track
                fb.estimator.solve()
            log.append((fb.estimator.unexplained, fb.trusted, fb.reprobe_started, fb.reprobing))
            heading = fb.estimator.theta if fb.reprobing else (90.0 if k == 1 else 0.0)
        runs[threshold] = (log, fb)
    log, fb = runs[None]
    assert all(rho > 0.4 for rho, *_ in log[1:10]) and not any(started or probing for _, _, started, probing in log)
    np.testing.assert_allclose(fb.estimator.jacobian[:, 1], [1.5e-3, -1e-3, 2.2e-3])  # a straight track never mends it
    log, fb = runs[0.4]
    started = [k for k, (_, _, s, _) in enumerate(log, 1) if s]
    assert len(started) == 1 and log[started[0] - 1][3]  # once per leg, and the vehicle turns to probe
    k0 = started[0]
    assert all(rho > 0.4 and trusted for rho, trusted, *_ in log[k0 - 3:k0 - 1]) and log[k0 - 1][1]  # 3 in a row
    np.testing.assert_allclose(fb.estimator.jacobian, LINEAR_J, rtol=1e-9)  # eq 6 over the probe: J across mended
    assert all(rho < 1e-9 for rho, *_ in log[k0:]) and all(trusted for _, trusted, *_ in log[-10:])


def test_a_track_estimator_feeds_the_destination_track_and_the_delta_feature_stays_the_builders():
    from types import SimpleNamespace

    from geomagnav.sim.observation import Destination, Observation

    fe = _linear_field

    dest = Destination(fe(100000.0, 200000.0), fe(0.0, 0.0), 0.02, ("Bx", "By", "Bz"), "rms")
    other = SimpleNamespace(delta=None, probing=False, unexplained=0.0)
    first = Observation(0, 0.0, fe(0.0, 0.0), 0.0, 0.0, math.nan, 0.0)
    fb = FeatureBuilder(("delta", "anchor", "grad"), dest, first, ("Bx", "By"), track_estimator=other)
    fb(first)
    moves = [(5000.0, 0.0), (5000.0, 5000.0), (10000.0, 5000.0)]
    branches = []
    for k, (n, e) in enumerate(moves, 1):
        probing = k < 3
        other.delta, other.probing = (np.array([90000.0, 215000.0]) - (n, e)), probing  # 15 km east of it
        x = fb(Observation(k, 0.1 * k, fe(n, e), n, e, 0.0 if k == 1 else 90.0, 5000.0))
        if fb.estimator.delta is None:
            continue
        own = np.asarray(fb.estimator.delta) / 1000.0
        np.testing.assert_allclose(own + (n / 1000.0, e / 1000.0), (100.0, 200.0), atol=1e-6)  # a linear field
        implied = fb.track.estimate
        branches.append(probing)
        if probing:  # the other has no step to give: the builder's own
            np.testing.assert_allclose(implied, (100.0, 200.0), atol=1e-6)
        else:
            assert fb.trusted
            assert np.hypot(*(implied - (100.0, 200.0))) > 1.0  # moved towards the other's implied destination
            np.testing.assert_allclose(x[:2], own, atol=1e-9)  # the network's delta input: the builder's Δ
    assert branches == [True, False]
