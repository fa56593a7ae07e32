"""The mission loop (geomagnav.sim.mission): its result and metrics, end reasons, seeding, graceful
degradation, and map-free navigators ignoring the truth.
"""

import dataclasses
import math

import numpy as np
import pytest

from geomagnav.core.errors import InputError
from geomagnav.navigators import Navigator, get_navigator
from geomagnav.sim import (
    BlackoutBox,
    Command,
    ExecutionErrors,
    Magnetometer,
    OceanCurrent,
    mission_generators,
    run_mission,
)
from geomagnav.sim.metrics import deviation, path_length_km


NOISY = dict(
    magnetometer=Magnetometer(noise_nt=(1.0, 1.0, 1.0)),
    execution=ExecutionErrors(heading_noise_deg=0.5, speed_sigma=0.01),
)


def _run(spec, method="gradient-2d", seed=0):
    g = mission_generators(seed)
    return run_mission(spec, get_navigator(method, rng=g["navigator"]), generators=g)


class _ReplayMagnetometer(Magnetometer):
    """A magnetometer that replays recorded readings, whatever the truth position."""

    def __init__(self, readings):
        super().__init__()
        self.readings = list(readings)
        self.i = 0

    def measure(self, true, lat, lon, rng):
        r = self.readings[min(self.i, len(self.readings) - 1)]
        self.i += 1
        return r


@pytest.mark.parametrize("method", ["gradient-2d", "broyden", "evolutionary", "signature", "mpc"])
def test_map_free_navigator_ignores_the_truth(method, small_mission):
    """Same measurements, different truth (a current) → identical commands."""
    from geomagnav.field.elements import FieldElements

    spec = small_mission(**NOISY)
    first = _run(spec, method, seed=3)
    t = first.trajectory
    cols = ("Bx", "By", "Bz", "F", "H", "I", "D")
    readings = [FieldElements(*(t[c][i] for c in cols)) for i in range(len(t["k"]))]
    spec2 = dataclasses.replace(
        spec, magnetometer=_ReplayMagnetometer(readings), current=OceanCurrent("uniform", 0.3, -0.2)
    )
    second = _run(spec2, method, seed=3)
    n = len(first.trajectory["heading_cmd"])
    np.testing.assert_array_equal(second.trajectory["heading_cmd"][:n], first.trajectory["heading_cmd"])
    assert np.max(np.abs(second.trajectory["truth_east"][:n] - first.trajectory["truth_east"])) > 1000.0


def test_same_seed_bitwise_identical_and_seeds_differ(small_mission):
    spec = small_mission(**NOISY)
    a, b, c = _run(spec, seed=5), _run(spec, seed=5), _run(spec, seed=6)
    for name, col in a.trajectory.items():
        np.testing.assert_array_equal(col, b.trajectory[name])
    assert a.summary() == b.summary()
    assert not np.array_equal(a.trajectory["truth_north"][:5], c.trajectory["truth_north"][:5])


def test_result_arrays_metrics_and_reached(small_mission):
    spec = small_mission(**NOISY)
    r = _run(spec)
    t = r.trajectory
    rows = len(t["k"])
    assert all(len(col) == rows for col in t.values())
    assert r.reached and r.end_reason == "reached" and r.steps == rows - 1
    assert t["objective"][-1] <= 0.02 < t["objective"][-2]
    assert r.distance_km == pytest.approx(path_length_km(t["truth_north"], t["truth_east"]))
    (o_e, o_n), (d_e, d_n) = (spec.projection.forward(*p) for p in (spec.start, spec.waypoints[0]))
    dev = deviation(d_n, d_e, t["truth_north"][-1], t["truth_east"][-1], o_n, o_e)
    assert r.deviation == pytest.approx(dev) and dev < 0.03
    assert set(f"F_{c}" for c in spec.components) <= set(t)
    assert np.isnan(t["heading_cmd"][-1]) and np.all(np.isfinite(t["heading_cmd"][:-1]))
    assert "diag_theta_calc" in t
    noise = t["Bx"] - t["true_Bx"]  # 1 nT magnetometer noise on top of the truth field
    assert 0.3 < np.std(noise) < 3.0


def test_iteration_limit_and_multi_leg_continue(small_mission):
    spec = small_mission(max_iterations=5, waypoints=((21.3, 134.9), (21.9, 134.1)), epsilon=(0.02, 0.02))
    r = _run(spec)
    assert [leg.end_reason for leg in r.legs] == ["max_iterations", "max_iterations"]
    assert [leg.steps for leg in r.legs] == [5, 5] and not r.reached
    assert r.end_reason == "max_iterations"
    assert list(np.unique(r.trajectory["leg"])) == [0, 1]


class _Quitter(Navigator):
    def reset(self, destination, first_observation):
        pass

    def step(self, observation):
        return Command(math.nan) if observation.k == 2 else Command(90.0, stop=observation.k == 3)


def test_navigator_stop_and_invalid_command_end_the_leg(small_mission):
    r = run_mission(small_mission(), _Quitter(), seed=0)
    assert r.legs[0].end_reason == "invalid_command" and r.steps == 2


def test_dropouts_and_blackout_degrade_gracefully(small_mission):
    spec = small_mission(
        magnetometer=Magnetometer(noise_nt=(1.0, 1.0, 1.0), dropout_probability=0.2,
                                  blackout=(BlackoutBox(21.6, 21.7, 134.0, 135.0),)),
    )
    for method in ("gradient-2d", "broyden", "evolutionary", "signature", "mpc"):
        r = _run(spec, method, seed=1)
        assert np.isnan(r.trajectory["D"]).any()
        assert np.all(np.isfinite(r.trajectory["heading_cmd"][:-1])), method
        assert r.end_reason in ("reached", "max_iterations"), method


def test_oracle_is_handed_the_truth_and_goes_straight(small_mission):
    r = _run(small_mission(), "oracle")
    assert not r.map_free and r.reached
    assert r.heading_variance < 1e-6


def test_bad_seed_and_spec(small_mission):
    with pytest.raises(InputError, match="seed"):
        mission_generators(-1)
    with pytest.raises(InputError, match="one ε per leg"):
        small_mission(epsilon=(0.02, 0.05))


class _FallsBack(Navigator):
    """Heads east and reports ``fallback`` = 1 on every other move and ``contradicts`` = 1 on the third, then stops."""

    def reset(self, destination, first_observation):
        pass

    def step(self, observation):
        return Command(90.0, stop=observation.k == 4, diagnostics={"fallback": float(observation.k % 2),
                                                                   "contradicts": float(observation.k == 2)})


def test_miss_straight_line_and_fallback_steps_per_leg_and_mission(small_mission):
    spec = small_mission(max_iterations=5, waypoints=((21.3, 134.9), (21.9, 134.1)), epsilon=(0.02, 0.02))
    r = _run(spec)
    pts = [spec.projection.forward(*p) for p in (spec.start, *spec.waypoints)]
    t = r.trajectory
    for leg in r.legs:
        rows = np.flatnonzero(t["leg"] == leg.index)
        (o_e, o_n), (d_e, d_n) = pts[leg.index], pts[leg.index + 1]
        assert leg.straight_km == pytest.approx(math.hypot(d_e - o_e, d_n - o_n) / 1000.0)
        assert leg.miss_km == pytest.approx(math.hypot(d_e - t["truth_east"][rows[-1]],
                                                       d_n - t["truth_north"][rows[-1]]) / 1000.0)
        assert leg.miss_km / leg.straight_km == pytest.approx(leg.deviation)
        assert leg.fallback_steps == 0
    s = r.summary()
    assert s["miss_km"] == r.legs[-1].miss_km and s["fallback_steps"] == 0
    assert s["straight_km"] == pytest.approx(sum(leg.straight_km for leg in r.legs))
    assert {"miss_km", "straight_km", "fallback_steps", "contradicted_steps"} <= set(s["legs"][0])

    stopped = run_mission(spec, _FallsBack(), seed=0)
    assert [leg.fallback_steps for leg in stopped.legs] == [2, 2]  # moves k = 1, 3 of each leg
    assert stopped.summary()["fallback_steps"] == 4
    assert [leg.contradicted_steps for leg in stopped.legs] == [1, 1] and stopped.summary()["contradicted_steps"] == 2
    assert [leg.end_reason for leg in stopped.legs] == ["navigator_stopped"] * 2


def test_mission_miss_is_to_the_final_destination_when_a_leg_breaks_off(small_mission):
    spec = small_mission(waypoints=((21.3, 134.9), (21.9, 134.1)), epsilon=(0.02, 0.02))
    r = run_mission(spec, _Quitter(), seed=0)
    d_e, d_n = spec.projection.forward(*spec.waypoints[-1])
    t = r.trajectory
    assert r.miss_km == pytest.approx(math.hypot(d_e - t["truth_east"][-1], d_n - t["truth_north"][-1]) / 1000.0)
