"""What a run says of itself: reached (map-free) beside arrived (truth), why it ended, and the
defaults and refusals a mission file meets (zone, usable width, storm onset, ε)."""

from __future__ import annotations

import math
import warnings

import pytest

from geomagnav.core.errors import ConfigError
from geomagnav.experiments.run import result_record, run_scenario
from geomagnav.learning.domain import DomainWarning
from geomagnav.sim import ARRIVAL_MOVES, StopSetWarning
from geomagnav.sim.scenario import load_scenario

BASE = ('name = "t"\n[mission]\nstart = {{ lat = {lat}, lon = {lon} }}\nwaypoints = [{{ lat = {lat2}, lon = {lon2} }}]\n'
        "max_iterations = {steps}\n{extra}")


def _file(tmp_path, extra="", lat=22.6, lon=132.9, lat2=20.8, lon2=136.0, steps=300, name="m.toml"):
    path = tmp_path / name
    path.write_text(BASE.format(lat=lat, lon=lon, lat2=lat2, lon2=lon2, steps=steps, extra=extra))
    return path


def test_arrived_is_the_truth_within_two_cruise_moves():
    sc, result, seed = run_scenario("paper-clean", "gradient-2d")
    rec = result_record(sc, "gradient-2d", seed, result)
    assert rec["arrival_radius_km"] == pytest.approx(ARRIVAL_MOVES * 27.0 * 1.852 * 6 / 60)
    assert rec["reached"] and rec["arrived"] == (rec["miss_km"] <= rec["arrival_radius_km"])
    assert all(leg["arrived"] == (leg["miss_km"] <= rec["arrival_radius_km"]) for leg in rec["legs"])


def test_reached_is_not_arrived_when_the_stopping_set_is_wide():
    with pytest.warns(DomainWarning, match="leg 3 is 145 km long"):  # shorter than the trained legs: said
        sc, result, seed = run_scenario("paper-multi", "attention-dr")
    legs = result_record(sc, "attention-dr", seed, result)["legs"]
    assert any(leg["reached"] and not leg["arrived"] for leg in legs)  # F <= ε far from the point


def test_a_start_inside_the_stopping_set_says_so(tmp_path):
    from geomagnav.field import get_model

    wmm = get_model("wmm2020")
    start, dest = wmm(22.6, 132.9, 0.0, 2021.0), wmm(20.8, 136.0, 0.0, 2021.0)
    bias = [dest.Bx - start.Bx, dest.By - start.By, dest.Bz - start.Bz]  # the start reads as the destination
    path = _file(tmp_path, extra=f"[projection]\nzone = 53\n[sensors]\nmagnetometer_bias_nt = {bias}\n")
    with pytest.warns(StopSetWarning, match="starts inside its stopping set"):
        sc, result, _ = run_scenario(path, "gradient-2d")
    assert result.legs[0].end_reason == "start_in_stop_set" and not result.reached and result.steps == 0


@pytest.mark.parametrize("eps", ["1.0", "1e300", "0.0", "-0.1"])
def test_epsilon_must_lie_between_zero_and_one(tmp_path, eps):
    with pytest.raises(ConfigError, match=r"epsilon must lie in \(0, 1\)"):
        load_scenario(_file(tmp_path, extra=f"epsilon = {eps}\n"))


def test_the_zone_comes_from_the_start_point_with_a_note(tmp_path):
    sc = load_scenario(_file(tmp_path, lat=35.0, lon=-40.0, lat2=36.0, lon2=-38.0))
    assert sc.projection.zone == 24 and sc.notes and "zone 24" in sc.notes[0]
    assert result_record(sc, "gradient-2d", 0, run_scenario(sc, "gradient-2d")[1])["notes"] == sc.notes


def test_a_route_beyond_the_zones_usable_width_is_refused_with_a_zone_that_holds_it(tmp_path):
    path = _file(tmp_path, extra="[projection]\nzone = 50\n")
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    text = str(info.value)
    assert text.startswith(f"{path}: projection.zone:") and "usable width" in text and "zone = 53" in text


def test_a_storm_onset_in_hours_counts_from_the_mission_epoch(tmp_path):
    storm = '[projection]\nzone = 53\n[[anomaly]]\ntype = "external"\namplitude = [-100.0, 0.0, 0.0]\n'
    sc = load_scenario(_file(tmp_path, extra=storm + "onset_hours = 3.0\n"))
    assert sc.field.anomalies[0].config.onset == pytest.approx(2021.0 + 3.0 / (365.25 * 24))
    with pytest.raises(ConfigError, match="onset_hours"):
        load_scenario(_file(tmp_path, extra=storm + "onset = 3.0\n", name="years.toml"))
    with pytest.raises(ConfigError, match="not both or neither"):
        load_scenario(_file(tmp_path, extra=storm + "onset = 2021.0\nonset_hours = 3.0\n", name="both.toml"))


def test_max_seconds_ends_a_long_run_with_its_reason(tmp_path):
    path = _file(tmp_path, steps=100000, extra="epsilon = 1e-12\n[projection]\nzone = 53\n")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, result, _ = run_scenario(path, "gradient-2d", max_seconds=0.5)
    assert result.legs[0].end_reason == "time_limit" and 0 < result.steps < 100000
    assert math.isfinite(result.legs[0].final_objective)
