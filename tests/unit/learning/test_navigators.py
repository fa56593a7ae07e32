"""The learned navigators (Algorithm 1 and ablations) on the shipped model."""

import math

import numpy as np
import pytest

from geomagnav.core.angles import bearing_deg, wrap180
from geomagnav.core.errors import ConfigError, ModelFileError
from geomagnav.core.registry import available_navigators, get_navigator
from geomagnav.field.elements import ELEMENT_NAMES, FieldElements
from geomagnav.learning.navigators import load_predictor, theta_components
from geomagnav.navigators.gradient import meridian_heading, newton_direction
from geomagnav.sim.objective import Objective, element_vector
from geomagnav.sim.mission import mission_generators, run_mission
from geomagnav.sim.scenario import load_scenario


LEARNED = ("attention-dr", "ta-lstm-only", "lstm-no-attention", "mle-gate")


def _run(method, scenario="paper-clean", seed=0, **params):
    sc = load_scenario(scenario)
    g = mission_generators(seed)
    return run_mission(sc.spec, get_navigator(method, {**sc.method_params(method), **params}, g["navigator"]),
                       generators=g)


def test_registered():
    assert set(LEARNED) <= set(available_navigators())


def test_attention_dr_follows_algorithm_1_and_records_diagnostics():
    r = _run("attention-dr")
    t = r.trajectory
    assert r.reached
    first = t["heading_cmd"][:2]  # the probes of the model's survey: 30° either side of the magnetic meridian
    assert wrap180(first[1] - first[0]) == pytest.approx(60.0)
    T = load_predictor(None).window
    eta = t["diag_eta"]
    assert np.isnan(eta[:2]).all() and np.isfinite(eta[2:T]).all()  # fused from the end of the probes
    moved = np.isfinite(t["heading_cmd"])
    later = moved & np.isfinite(eta)
    assert later.sum() > 10 and ((eta[later] >= 0) & (eta[later] <= 1)).all()
    alphas = np.stack([t[f"diag_alpha_{i:02d}"] for i in range(1, T + 1)], 1)
    betas = np.stack([t[f"diag_beta_{i:02d}"] for i in range(1, T + 1)], 1)
    np.testing.assert_allclose(betas[later].sum(1), 1.0, rtol=1e-5)
    assert (alphas[later] > 0).all()
    assert np.isfinite(t["diag_theta_pred"][later]).all()


def test_ta_lstm_only_steers_the_network():
    t = _run("ta-lstm-only", seed=1).trajectory
    later = np.isfinite(t["diag_theta_pred"]) & np.isfinite(t["heading_cmd"])
    np.testing.assert_allclose(t["heading_cmd"][later], t["diag_theta_pred"][later], atol=1e-9)
    assert (t["diag_eta"][later] == 0).all()


def test_fixed_eta_one_is_the_gradient_navigator():
    a = _run("attention-dr", fixed_eta=1.0, gradient_components=["D", "I"], gradient_update="secant",
             gradient_damping=1.0, probes="north-east").trajectory
    b = _run("gradient-2d").trajectory
    np.testing.assert_allclose(a["heading_cmd"], b["heading_cmd"])
    c = _run("attention-dr", fixed_eta=1.0, gradient_components=["F", "I"], gradient_update="secant",
             gradient_damping=1.0, probes="north-east").trajectory
    d = _run("gradient-2d", components=["F", "I"]).trajectory
    np.testing.assert_allclose(c["heading_cmd"], d["heading_cmd"])


def test_theta_prime_solves_on_the_measured_vector_unless_told_otherwise():
    assert theta_components(("Bx", "By", "Bz", "D", "I")) == ("Bx", "By", "Bz")
    assert theta_components(("D", "I")) == ("D", "I") and theta_components(("Bx", "Bz", "I")) == ("Bx", "Bz", "I")
    sc = load_scenario("paper-clean")
    for params, components in (({}, ("Bx", "By", "Bz")), ({"gradient_components": ["D", "I"]}, ("D", "I"))):
        g = mission_generators(0)
        nav = get_navigator("attention-dr", {**sc.method_params("attention-dr"), **params}, g["navigator"])
        run_mission(sc.spec, nav, generators=g)
        assert nav.estimator.components == components and nav.estimator.weighting == "noise"
    np.testing.assert_array_equal(nav.estimator.weights, [np.radians(1.0) * sc.spec.signature(*sc.spec.waypoints[0]).H,
                                                          np.radians(1.0) * sc.spec.signature(*sc.spec.waypoints[0]).F])
    paper = get_navigator("attention-dr-paper").params  # eq 5
    assert paper.gradient_components == ("D", "I") and paper.gradient_weighting == "objective"


# A north Atlantic leg (world-0022-control of seed 2000): 264 km due east, WMM2025 at 2028.3
NORTH_ATLANTIC = """
name = "north-atlantic"
[mission]
start = { lat = 29.094816854162357, lon = -59.4063292431827 }
waypoints = [{ lat = 29.063467898893343, lon = -56.694380052801904 }]
epoch = 2028.3092643159569
[field]
model = "wmm2025"
[projection]
zone = 21
northern = true
ellipsoid = "intl"
"""


def test_eq7_on_the_five_elements_points_far_off_where_the_vector_does_not(tmp_path):
    # With the true J at the start, D and I (which barely change over the leg, so weigh most in
    # eq 8) turn the five-element step towards a place 125 km south with the destination's D and I.
    f = tmp_path / "north-atlantic.toml"
    f.write_text(NORTH_ATLANTIC)
    sp = load_scenario(f).spec
    comps = ("Bx", "By", "Bz", "D", "I")
    objective = Objective(sp.signature(*sp.waypoints[0]), sp.signature(*sp.start), comps)

    def s(e, n):
        return element_vector(sp.signature(*sp.projection.inverse(e, n)), comps)

    e0, n0 = sp.projection.forward(*sp.start)
    e1, n1 = sp.projection.forward(*sp.waypoints[0])
    J = np.column_stack([s(e0, n0 + 1e3) - s(e0, n0 - 1e3), s(e0 + 1e3, n0) - s(e0 - 1e3, n0)]) / 2e3
    error = s(e0, n0) - objective.target
    weights = 1.0 / np.sqrt(objective.scale)
    bearing = math.degrees(math.atan2(e1 - e0, n1 - n0))

    def off(rows):
        dn, de = newton_direction(J[rows], error[rows], weights[rows])
        return abs(wrap180(math.degrees(math.atan2(de, dn)) - bearing))

    assert off([0, 1, 2, 3, 4]) > 60.0 and off([0, 1, 2]) < 25.0


def test_theta_prime_steers_the_warm_up_unless_the_trust_gate_fires():
    T = load_predictor(None).window
    for warmup in (5, T):
        t = _run("attention-dr", warmup_steps=warmup).trajectory
        records = np.minimum(t["k"], T)
        fused = np.isfinite(t["diag_eta"]) & np.isfinite(t["heading_cmd"])
        warm = fused & (records < warmup)
        assert warm.sum() >= warmup - 3  # from the end of the probes
        np.testing.assert_array_equal(t["diag_eta"][warm], 1.0)
        np.testing.assert_allclose(t["heading_cmd"][warm], t["diag_theta_calc"][warm])
    t = _run("attention-dr", warmup_steps=0, mirror_average=False).trajectory
    assert (t["diag_eta"][2:5] < 1.0).any()  # eq 34 from the first prediction: the plain network's early disagreement
    t = _run("attention-dr", "paper-anomaly", warmup_steps=T).trajectory
    untrusted = np.isfinite(t["diag_eta"]) & (np.minimum(t["k"], T) < T) & (t["diag_eta"] == 0.0)
    assert untrusted.any()  # the trust gate goes first: the anomaly's steps inside the warm-up
    assert get_navigator("attention-dr-paper", {}, np.random.default_rng(0)).params.warmup_steps == 0  # as printed


def test_straddle_probes_need_a_model_that_predicts_before_any_move():
    with pytest.raises(ModelFileError, match="region-free inputs.*needs probes = 'north-east'"):
        get_navigator("attention-dr", {"probes": "straddle"})


def test_meridian_probes_straddle_the_magnetic_meridian_towards_the_destination():
    t = _run("attention-dr", probes="meridian", probe_spread_deg=30.0).trajectory
    sc = load_scenario("paper-clean")
    reading = FieldElements(*(t[name][0] for name in ELEMENT_NAMES))
    meridian = meridian_heading(reading, sc.spec.signature(*sc.spec.waypoints[0]))
    np.testing.assert_allclose(t["heading_cmd"][:2], [meridian - 30.0, meridian + 30.0])
    assert abs(wrap180(meridian - t["bearing_true"][0])) < 90.0  # the destination's side


def test_north_east_probes_as_printed():
    t = _run("attention-dr", probes="north-east").trajectory
    np.testing.assert_allclose(t["heading_cmd"][:2], [0.0, 90.0])  # θ1, θ2 of Algorithm 1
    t = _run("attention-dr-paper").trajectory  # the method as printed, whose survey flew them too
    np.testing.assert_allclose(t["heading_cmd"][:2], [0.0, 90.0])


def test_unset_probes_and_spread_are_those_of_the_models_survey():
    default = get_navigator("attention-dr", {}, np.random.default_rng(0))
    survey = default.predictor.meta.config.data
    assert (default.probes, default.probe_spread_deg) == (survey.probes, survey.probe_spread_deg) == ("meridian", 30.0)
    printed = get_navigator("attention-dr-paper", {}, np.random.default_rng(0))
    assert printed.predictor.meta.config.data.probes == printed.probes == "north-east"


def test_same_seed_same_trajectory():
    a = _run("attention-dr", "paper-anomaly", seed=3).trajectory
    b = _run("attention-dr", "paper-anomaly", seed=3).trajectory
    np.testing.assert_array_equal(a["heading_cmd"], b["heading_cmd"])


def test_window_prediction_mode_and_mle_gate_run():
    r = _run("attention-dr", prediction="window")
    assert r.steps > 0 and math.isfinite(r.distance_km)
    r = _run("mle-gate")
    assert r.reached


def test_bad_params_and_model_path(tmp_path):
    with pytest.raises(ConfigError, match="prediction"):
        get_navigator("attention-dr", {"prediction": "sometimes"})
    with pytest.raises(ModelFileError, match="not found"):
        get_navigator("attention-dr", {"model": str(tmp_path)})


def test_paper_clean_bounds_at_the_default_seed():
    r = _run("attention-dr")
    assert r.reached and r.steps <= 85  # Table 1: 85 steps
    assert r.deviation <= 0.0131  # Table 1 (a straight approach stops at the edge of F <= ε; the oracle: 0.0166)


def test_paper_clean_distance_bound():
    assert _run("attention-dr").distance_km <= 381.0  # Table 1: 380.721 km


def test_bend_heading_geometry():
    from geomagnav.learning.navigators import bend_heading

    # leg due north, destination 100 km ahead, via point 10 km back and 10·tan 20° km east
    assert bend_heading((100.0, 0.0), 0.0, 10.0, 20.0, 1.0) == pytest.approx(math.degrees(math.atan2(3.64, 90.0)), abs=0.01)
    assert bend_heading((100.0, 0.0), 0.0, 10.0, 20.0, -1.0) == pytest.approx(360.0 - 2.316, abs=0.01)
    # at the via point the destination lies 20° off the leg line: the final leg enters at that angle
    via = (10.0, -10.0 * math.tan(math.radians(20.0)))  # destination seen from the via point
    assert math.degrees(math.atan2(-via[1], via[0])) == pytest.approx(20.0)
    assert bend_heading((50.0, 50.0), 45.0, 0.0, 20.0, 1.0) == pytest.approx(45.0)  # no via offset: the bearing


def test_bent_approach_stops_closer_at_a_cost_in_distance():
    straight, bent = _run("attention-dr"), _run("attention-dr", approach="bend")
    assert bent.reached and bent.deviation < 0.5 * straight.deviation
    assert straight.distance_km < bent.distance_km < straight.distance_km + 15.0  # three 5 km moves at most
    t = bent.trajectory
    flagged = np.isfinite(t["diag_bend"])
    assert flagged.any() and not flagged[-3:].any()  # bent on the way in, straight at the end
    assert "diag_bend" not in straight.trajectory


def test_gate_drops_inside_the_anomaly():
    t = _run("attention-dr", "paper-anomaly").trajectory
    eta = t["diag_eta"]
    inside = (t["lat"] >= 20.0) & (t["lat"] <= 23.0) & (t["lon"] >= 133.5) & (t["lon"] <= 135.5) & np.isfinite(eta)
    assert inside.sum() > 10 and np.min(eta[inside]) < 0.1
    clean = _run("attention-dr").trajectory["diag_eta"]
    assert np.nanmin(clean[20:]) > 0.5  # from the first window without padding (T = 20) on


def test_dropouts_do_not_break_the_loop():
    sc = load_scenario("paper-clean", overrides={"sensors.dropout_probability": 0.2})
    g = mission_generators(0)
    r = run_mission(sc.spec, get_navigator("attention-dr", {}, g["navigator"]), generators=g)
    assert r.reached and np.isfinite(r.trajectory["heading_cmd"][:-1]).all()


def test_model_and_policy_paths_are_relative_to_the_scenario_file(tmp_path, monkeypatch):
    import shutil
    from importlib import resources

    from geomagnav.learning.io import default_model_dir

    mission_dir = tmp_path / "project"
    mission_dir.mkdir()
    shutil.copytree(default_model_dir(), mission_dir / "net")
    text = (resources.files("geomagnav") / "scenarios" / "paper-clean.toml").read_text()
    (mission_dir / "mission.toml").write_text(
        text + '\n[methods.attention-dr]\nmodel = "net"\n\n[methods.td3-gradient]\npolicy = "/abs/policies"\n')
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    sc = load_scenario(str(mission_dir / "mission.toml"))
    assert sc.method_params("attention-dr")["model"] == str(mission_dir / "net")
    assert sc.method_params("td3-gradient")["policy"] == "/abs/policies"  # absolute: as written
    assert sc.navigator("attention-dr").predictor.meta.window == 20  # loaded from project/net


@pytest.mark.parametrize("method", ["attention-dr", "attention-dr-paper", "lstm-no-attention"])
def test_flight_does_not_import_torch(method):
    """The networks fly on NumPy weights in the compiled kernel: a navigation process never
    imports PyTorch (its import is most of a process's start-up)."""
    import subprocess
    import sys

    code = ("import sys; from geomagnav.experiments.run import run_scenario; "
            f"r = run_scenario('paper-clean', {method!r}, 0, warn_domain=False)[1]; "
            "print(r.steps, 'torch' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert int(out[0]) > 0 and out[1] == "False"


def test_a_leg_that_starts_inside_an_anomaly_holds_its_course_until_the_field_is_regular_then_warms_up(tmp_path):
    from importlib.resources import files

    text = (files("geomagnav") / "scenarios" / "paper-clean.toml").read_text()
    path = tmp_path / "start-dipole.toml"
    path.write_text(text + '\n[[anomaly]]\ntype = "dipole"\nlat = 22.6\nlon = 132.9\nseafloor_depth_m = 3700.0\n'
                           'burial_depth_m = 2100.0\nmoment = 5.3e11\n')
    held = _run("attention-dr", path).trajectory
    hold = np.nan_to_num(held["diag_hold"]) == 1.0
    k = np.flatnonzero(hold)
    assert k.size >= 3 and k[0] == 2  # from the end of the probes
    np.testing.assert_allclose(held["heading_cmd"][k], held["heading_cmd"][1])  # the last probe's heading
    after = np.flatnonzero(np.isfinite(held["diag_eta"][k[-1] + 1:]))[:3] + k[-1] + 1  # the network's first steps
    assert np.all(held["diag_eta"][after] == 1.0)  # θ' steers them, as at a leg's start (rewarm_after_hold)
    np.testing.assert_allclose(held["heading_cmd"][after], held["diag_theta_calc"][after])
    cold = _run("attention-dr", path, rewarm_after_hold=False).trajectory  # eq 34 reads the hold's disagreement
    assert cold["diag_eta"][after[0]] < 0.5 and "diag_hold" in cold  # as an anomaly: the network steers
    free = _run("attention-dr", path, hold_until_regular=False).trajectory
    assert "diag_hold" not in free and not np.allclose(free["heading_cmd"][k], free["heading_cmd"][1])
    for restore in ("off", "features"):  # θ' never probes again, so a hold would never end: none
        assert "diag_hold" not in _run("attention-dr", path, restore_across=restore).trajectory
    other = _run("attention-dr", path, gradient_damping=1.0)  # θ''s J is not the features' J: the hold turns to probe
    assert other.reached and np.nansum(other.trajectory["diag_hold"]) < 30
    assert "diag_hold" not in _run("attention-dr").trajectory  # a main field is regular from the start


def test_a_re_probe_mid_leg_turns_the_vehicle_across(monkeypatch):
    from geomagnav.learning.data import FeatureBuilder

    due = FeatureBuilder._reprobe_due
    calls = []

    def at_step_20(self, delta, rho):  # the rule itself: tests/unit/learning/test_data.py
        calls.append(due(self, delta, rho))
        return len(calls) == 20

    monkeypatch.setattr(FeatureBuilder, "_reprobe_due", at_step_20)
    r = _run("attention-dr")
    t = r.trajectory
    k = np.flatnonzero(np.nan_to_num(t["diag_reprobe"]) == 1.0)
    assert k.size == 1 and r.reached
    turn = wrap180(t["heading_cmd"][k[0]] - t["heading_cmd"][k[0] - 1])
    assert abs(turn) == pytest.approx(90.0, abs=1e-6)  # the probe: 90° from the last move
    assert not any(calls)  # paper-clean's J explains its signature error: the rule never fires
    assert "diag_reprobe" not in _run("attention-dr", reprobe_unexplained=1.0).trajectory


def test_the_destination_track_reads_theta_primes_step_unless_told_otherwise():
    sc = load_scenario("paper-clean")
    for source, expected in (("theta", True), ("features", False)):
        nav = get_navigator("attention-dr", {**sc.method_params("attention-dr"), "track_source": source},
                            np.random.default_rng(0))
        run_mission(sc.spec, nav, generators=mission_generators(0))
        assert (nav.features.track_estimator is nav.estimator) is expected
        assert (nav.features.track_estimator is None) is not expected


def test_theta_prime_steers_from_a_refuted_destination_estimate_until_the_track_accepts_again():
    t = _run("attention-dr", "paper-anomaly").trajectory
    refuted = np.nan_to_num(t["diag_refuted"]) == 1.0
    k = np.flatnonzero(refuted)
    assert k.size >= 2 and np.all(np.diff(k) == 1)  # one run, begun where the network said "there"
    assert t["diag_togo_km"][k[0]] < t["distance_m"][k[0] - 1] / 1000.0
    np.testing.assert_array_equal(t["diag_eta"][k], 1.0)
    np.testing.assert_allclose(t["heading_cmd"][k], t["diag_theta_calc"][k])
    assert t["diag_eta"][k[0] - 1] == 0.0  # the trust gate had closed
    off = _run("attention-dr", "paper-anomaly", refute_estimate=False).trajectory
    assert "diag_refuted" not in off
    np.testing.assert_allclose(off["heading_cmd"][k[0]], off["diag_theta_pred"][k[0]])  # the network, back to P̂
    assert abs(wrap180(off["heading_cmd"][k[0]] - off["heading_cmd"][k[0] - 1])) > 90.0


def test_theta_prime_steers_where_the_network_contradicts_the_destination_track(monkeypatch):
    from geomagnav.learning.navigators import Predictor

    predict = Predictor.__call__
    calls = []

    def turned_round(self, x, y, mirror_average=False):  # the network's 30th-39th predictions point back
        headings, alpha, beta, togo = predict(self, x, y, mirror_average)
        calls.append(1)
        return (headings + 180.0) % 360.0 if 30 <= len(calls) < 40 else headings, alpha, beta, togo

    monkeypatch.setattr(Predictor, "__call__", turned_round)
    r = _run("attention-dr")
    t = r.trajectory
    k = np.flatnonzero(np.nan_to_num(t["diag_contradicts"]) == 1.0)
    assert k.size == 10 and np.all(np.diff(k) == 1) and r.reached
    assert "diag_fallback" not in t  # not the out-of-range fallback
    np.testing.assert_array_equal(t["diag_eta"][k], 1.0)
    np.testing.assert_array_equal(t["heading_cmd"][k], t["diag_theta_calc"][k])
    assert np.all(np.abs(wrap180(t["diag_theta_pred"][k] - t["diag_theta_calc"][k])) > 90.0)  # θ' agrees with P̂
    calls.clear()
    off = _run("attention-dr", contradiction_deg=180.0).trajectory
    assert "diag_contradicts" not in off
    assert off["diag_eta"][k[-1]] < 0.5  # eq 34 reads the disagreement as an anomaly and follows the network


def test_a_fallback_step_whose_delta_the_track_refused_steers_towards_the_destination_estimate(tmp_path, monkeypatch):
    from importlib.resources import files

    from geomagnav.learning.navigators import AttentionDR

    text = (files("geomagnav") / "scenarios" / "paper-clean.toml").read_text()
    path = tmp_path / "mid-dipole.toml"  # a strong seamount mid-route: its gradient leaves the training range
    path.write_text(text + '\n[[anomaly]]\ntype = "dipole"\nlat = 21.7\nlon = 134.45\nseafloor_depth_m = 1600.0\n'
                           'burial_depth_m = 1000.0\nmoment = 1.5e13\n')
    fused, seen = AttentionDR._fused, {}

    def spy(self, observation):
        command = fused(self, observation)
        seen[observation.k] = (self.features.trusted, self.features.to_estimate)
        return command

    monkeypatch.setattr(AttentionDR, "_fused", spy)
    r = _run("attention-dr", path)
    t = r.trajectory
    k = np.flatnonzero(np.nan_to_num(t["diag_fallback"]) == 1.0)
    refused = [j for j in k if not seen[j][0] and seen[j][1] is not None]
    assert r.reached and r.summary()["fallback_steps"] == k.size and len(refused) >= 10
    np.testing.assert_allclose(t["heading_cmd"][refused], [bearing_deg(*seen[j][1]) for j in refused])
    accepted = [j for j in k if j not in refused]
    np.testing.assert_array_equal(t["heading_cmd"][accepted], t["diag_theta_calc"][accepted])
    off = _run("attention-dr", path, fallback_track=False)  # θ' at every fallback step: the dipole's gradient
    k_off = np.flatnonzero(np.nan_to_num(off.trajectory["diag_fallback"]) == 1.0)
    np.testing.assert_array_equal(off.trajectory["heading_cmd"][k_off], off.trajectory["diag_theta_calc"][k_off])
    assert not off.reached
