"""Why a leg did not arrive, from the truth: each kind of sentence, and the run record that carries them."""

from __future__ import annotations

import math
from importlib import resources

import numpy as np
import pytest

from geomagnav.sim import LegResult, Magnetometer
from geomagnav.sim.diagnosis import (StopResolutionWarning, destination_drift, horizontal_gradient, leg_diagnosis,
                                     reason_of, stop_notes, stop_resolution)
from geomagnav.sim.scenario import load_scenario


def _leg(**kw) -> LegResult:
    args = dict(index=0, origin=(21.9, 134.1), destination=(21.3, 134.9), reached=False, end_reason="max_iterations",
                steps=150, distance_km=750.0, deviation=0.5, heading_variance=100.0, arrival=(21.5, 134.5),
                final_objective=0.4, miss_km=50.0, straight_km=107.0, arrived=False)
    args.update(kw)
    return LegResult(**args)


def test_the_gradient_of_the_linear_field_is_weakest_towards_the_east(small_mission):
    s, weak = horizontal_gradient(small_mission(), 21.9, 134.1)
    # linear_field: Bz grows 1700 nT per degree of latitude (15.3 nT/km north), By 180 nT per
    # degree of longitude (1.74 nT/km east at 21.9°N): the weak direction is east-west
    assert s[0] == pytest.approx(1700.0 / 110.75, rel=0.02)
    assert s[1] == pytest.approx(180.0 / (111.32 * math.cos(math.radians(21.9))), rel=0.05)
    assert abs(weak - 90.0) < 5.0


def test_a_weak_gradient_is_named_only_where_one_move_cannot_see_it_through_the_noise(small_mission):
    quiet, noisy = small_mission(magnetometer=Magnetometer((1.0, 1.0, 1.0))), small_mission(magnetometer=Magnetometer((10.0, 10.0, 10.0)))
    (why,) = leg_diagnosis(quiet, _leg(), 5.0)  # 1.9 nT/km x 5 km = 9 nT > √2 nT: no limit of the field
    assert why == ("no limit of the field: the leg ended (max_iterations) after 150 steps, 50.0 km from the "
                   "destination, with the field regular and its gradient resolvable, so the navigator's own "
                   "headings failed")
    why, stop = leg_diagnosis(noisy, _leg(), 5.0)  # 9 nT < 14.1 nT
    assert why.startswith("weak gradient:") and "14.1 nT noise of two readings" in why and "eq 6" in why
    assert reason_of(stop) == "stop below the noise"  # Bx: 24 nT along the leg, √5·ε·24 = 1.1 nT < 10 nT
    assert leg_diagnosis(noisy, _leg(arrived=True, reached=True, miss_km=2.0), 5.0) == []  # it stopped there
    assert [reason_of(w) for w in leg_diagnosis(quiet, _leg(arrived=True, miss_km=2.0), 5.0)] == [
        "no limit of the field"]  # arrived without the stop: said so
    # a noise-free magnetometer resolves any gradient
    assert [reason_of(w) for w in leg_diagnosis(small_mission(), _leg(), 5.0)] == ["no limit of the field"]


def test_a_stop_short_of_the_destination_is_an_ambiguous_signature(small_mission):
    (why,) = leg_diagnosis(small_mission(magnetometer=Magnetometer((1.0, 1.0, 1.0))),
                           _leg(reached=True, end_reason="reached", miss_km=41.0), 5.0)
    assert why.startswith("ambiguous signature:") and "41.0 km from the destination" in why
    (why,) = leg_diagnosis(small_mission(), _leg(end_reason="start_in_stop_set", steps=0, miss_km=30.0), 5.0)
    assert why.startswith("ambiguous signature: F <= ε (eq 10) held at the leg's first reading, before any move, 30.0 km")


def test_a_failure_the_field_does_not_explain_says_how_the_leg_ended(small_mission):
    (lost,) = leg_diagnosis(small_mission(), _leg(), 5.0)
    assert lost.startswith("no limit of the field: the leg ended (max_iterations) after 150 steps")
    assert lost.endswith("so the navigator's own headings failed")
    (cut,) = leg_diagnosis(small_mission(), _leg(end_reason="time_limit", steps=12), 5.0)
    assert "(time_limit) after 12 steps" in cut and cut.endswith("the run's wall-clock limit (--max-seconds) ended it")


def test_a_run_record_says_why_each_leg_failed():
    from geomagnav.experiments.run import result_record, run_scenario

    def record(overrides):
        sc, result, seed = run_scenario(load_scenario("paper-clean", overrides), "gradient-2d", 0)
        return result_record(sc, "gradient-2d", seed, result)

    cut = record({"mission.max_iterations": 3})
    # 1.8 nT/km x 5 km is resolved at 1 nT: the 3-step budget, not the field, ended it
    assert not cut["arrived"] and cut["why"] == cut["legs"][0]["why"]
    assert [reason_of(w) for w in cut["why"]] == ["no limit of the field"] and "(max_iterations) after 3 steps" in cut["why"][0]
    noisy = record({"mission.max_iterations": 3, "sensors.magnetometer_noise_nt": [10.0, 10.0, 10.0]})
    assert len(noisy["why"]) == 1 and noisy["why"] == noisy["legs"][0]["why"]
    assert noisy["why"][0].startswith("weak gradient: at the leg's start the field changes 1.79 nT/km")
    with pytest.warns(StopResolutionWarning, match="leg 0: Bx changes only 74 nT along the leg"):
        noisier = record({"mission.max_iterations": 3, "sensors.magnetometer_noise_nt": [20.0, 20.0, 20.0]})
    assert [reason_of(w) for w in noisier["why"]] == ["weak gradient", "stop below the noise"]
    assert "needs it within 3.3 nT of the destination's, against a reading's 20 nT noise: 13 %" in noisier["why"][1]
    assert record({})["why"] == []  # arrived


def test_anomalies_at_the_endpoints_and_on_the_way_are_named():
    import numpy as np

    from geomagnav.experiments.run import result_record, run_scenario
    from geomagnav.sim.diagnosis import anomaly_nt
    from geomagnav.sim.scenario import load_scenario

    clean, anomaly = load_scenario("paper-clean").spec, load_scenario("paper-anomaly").spec
    assert anomaly_nt(clean, 21.7, 134.5, 2021.0).tolist() == [0.0]  # no anomaly: no departure
    sc, result, seed = run_scenario(load_scenario("paper-anomaly"), "gradient-2d", 0)  # lost in the anomaly
    record = result_record(sc, "gradient-2d", seed, result)
    assert not record["arrived"] and any(w.startswith("anomaly on the way: at ") for w in record["why"])
    t = result.trajectory
    worst = int(np.argmax(anomaly_nt(anomaly, t["lat"], t["lon"], 2021.0)))
    inside = (float(t["lat"][worst]), float(t["lon"][worst]))
    assert anomaly_nt(anomaly, *inside, 2021.0)[0] > 100.0
    why = leg_diagnosis(anomaly, _leg(origin=inside, destination=(20.8, 136.0)), 5.0)
    assert [w.split(":")[0] for w in why] == ["anomaly at the start"]


def test_the_stop_resolution_is_each_components_tolerance_against_its_noise(small_mission):
    spec = small_mission(magnetometer=Magnetometer((2.0, 2.0, 2.0)))
    rows = {c: r for c, *r in stop_resolution(spec, spec.start, spec.waypoints[0], 0.02)}
    # linear_field over the leg: Bx changes 40 nT/° x -0.6° = 24 nT, By 180 x 0.8 + 60 x 0.6 = 180 nT
    assert rows["Bx"][0] == pytest.approx(24.0, rel=1e-6) and rows["By"][0] == pytest.approx(180.0, rel=1e-6)
    assert rows["Bx"][1] == pytest.approx(math.sqrt(5) * 0.02 * 24.0, rel=1e-6)  # rms over 5 components
    assert rows["Bx"][2] == 2.0 and rows["I"][2] == pytest.approx(math.degrees(2.0 / 40000.0), rel=0.2)
    mse = stop_resolution(small_mission(measure="mse"), spec.start, spec.waypoints[0], 0.02)
    assert mse[0][2] == pytest.approx(math.sqrt(5 * 0.02) * 24.0, rel=1e-6)
    assert stop_notes(spec) == []  # 1.07 nT against 2 nT: 41 % of readings come within it
    (note,) = stop_notes(small_mission(magnetometer=Magnetometer((5.0, 5.0, 5.0))))  # 17 %: only Bx
    assert note.startswith("leg 0: Bx changes only 24 nT") and "17 % of readings" in note
    assert "drop Bx from [objective] components" in note
    assert stop_notes(small_mission(components=("By", "Bz"), magnetometer=Magnetometer((5.0, 5.0, 5.0)))) == []


def test_a_storm_is_named_by_the_signature_it_moves_not_as_an_anomaly_on_the_way(tmp_path):
    src = (resources.files("geomagnav") / "scenarios" / "paper-clean.toml").read_text()
    storm = "\n[[anomaly]]\ntype = \"external\"\namplitude = [-300.0, 20.0, 40.0]\nonset_hours = 1.0\n"
    path = tmp_path / "storm.toml"
    path.write_text(src + storm)
    spec = load_scenario(path).spec
    leg = _leg(origin=spec.start, destination=spec.waypoints[0], miss_km=12.0)
    track = (np.linspace(22.6, 21.0, 60), np.linspace(132.9, 135.8, 60))
    assert destination_drift(spec, leg, 2021.0) == pytest.approx(0.0, abs=1e-12)  # before onset: the signature
    late = 2021.0 + np.linspace(0.0, 12.0, 60) / 8766.0  # the main phase peaks 10 h after onset
    (why,) = leg_diagnosis(spec, leg, 5.0, (*track, late))
    assert why.startswith("storm: by the leg's last reading the field at the destination itself")
    assert destination_drift(spec, leg, float(late[-1])) > 0.02
    early = 2021.0 + np.linspace(0.0, 0.9, 60) / 8766.0  # the leg ended before the onset
    assert [reason_of(w) for w in leg_diagnosis(spec, leg, 5.0, (*track, early))] == ["no limit of the field"]
