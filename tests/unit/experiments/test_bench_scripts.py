"""benchmarks/bench_probes.py, bench_training_runs.py, bench_ladder.py, bench_truth_field.py, bench_paired.py and bench_weak_gradient.py: their settings, caches and table cells."""


def _load(repo, name: str):
    """The benchmark script ``name`` as a module (with benchmarks/ importable, as when it runs)."""
    import importlib.util
    import sys

    sys.path.insert(0, str(repo / "benchmarks"))  # they import bench_ladder and bench_probes
    try:
        spec = importlib.util.spec_from_file_location(name, repo / "benchmarks" / f"{name}.py")
        bench = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(bench)
    finally:
        sys.path.remove(str(repo / "benchmarks"))
    return bench


def test_probe_benchmark_compares_the_default_with_the_meridian_probes(repo):
    from geomagnav.learning.navigators import LearnedParams

    from geomagnav.learning.config import load_training_config

    bench = _load(repo, "bench_probes")
    assert list(bench.VARIANTS)[0] == "meridian, 30° (default)" and bench.VARIANTS["meridian, 30° (default)"] == ("meridian", {})
    assert LearnedParams().probes is None  # the model's survey's
    survey = load_training_config(preset="geomagnav").data
    assert (survey.probes, survey.probe_spread_deg) == ("meridian", 30.0) == tuple(bench.MERIDIAN.values())
    for kind, params in bench.VARIANTS.values():
        assert kind in ("meridian", "north-east")
        LearnedParams(**params)  # every setting is a valid [methods.attention-dr] table


def test_probe_benchmark_cells_count_reached_runs_and_their_median_path(repo):
    bench = _load(repo, "bench_probes")
    runs = [(True, 80, 102.0, 100.0), (False, 300, 1500.0, 100.0), (True, 90, 210.0, 200.0)]
    assert bench._random_cell(runs) == "2/3 (1.035)"  # median of 1.02 and 1.05; the failure left out
    assert bench._random_cell([(False, 300, 1500.0, 100.0)]) == "0/1"
    assert bench._paper_cell(runs) == "2/3; seed 0 80, 102.0 km; reached 85.0, 156.0 km"
    assert bench._paper_cell(runs[1:]) == "1/2; seed 0 not reached; reached 90.0, 210.0 km"


def test_training_runs_benchmark_reuses_a_network_trained_with_the_same_config(repo, tmp_path, monkeypatch):
    import json

    from geomagnav.learning.config import load_training_config

    import sys

    bench = _load(repo, "bench_training_runs")
    calls = []  # the cache is bench_ladder.train_cached, shared by the three benchmarks
    monkeypatch.setattr(sys.modules["bench_ladder"], "train_and_save", lambda *args, **kwargs: calls.append(args))
    cfg = load_training_config(preset="geomagnav").model_copy(update={"seed": 3, "calibration_estimator": "robust"})
    (tmp_path / "seed-3-robust").mkdir()
    (tmp_path / "seed-3-robust" / "model.json").write_text(json.dumps({"config": cfg.model_dump(mode="json")}))
    assert bench.trained(tmp_path, 3, "robust", 1) == tmp_path / "seed-3-robust" and not calls
    bench.trained(tmp_path, 3, "mle", 1)  # another config: trained
    assert len(calls) == 1 and calls[0][0].calibration_estimator == "mle" and calls[0][0].seed == 3


def test_training_runs_benchmark_reads_the_far_band_and_the_handover(repo):
    from geomagnav.learning.io import default_model_dir, load_model

    em = load_model(None, stem="model")[1].error_model
    _, mu, sigma2, _ = em.bands[-1]
    assert _load(repo, "bench_training_runs").calibration_cell(default_model_dir()) == f"{mu:.1f}, {sigma2:.0f}; {em.handover_km:.0f} km"


def test_ladder_rungs_fly_each_network_with_a_gate_fitted_on_the_heading_it_steers(repo):
    from geomagnav.learning.io import default_model_dir
    from geomagnav.learning.navigators import LearnedParams, PaperParams

    bench = _load(repo, "bench_ladder")
    dirs = {name: f"/models/{name}" for name in ("inputs", "no-headings", "world", "anomaly", "broyden")}
    rungs = bench.rungs(dirs)
    assert [r[1] for r in rungs] == ["attention-dr-paper"] * 4 + ["attention-dr"] * 21
    assert [r[2].get("model") for r in rungs[:4]] == [str(default_model_dir())] * 3 + ["/models/broyden"]
    assert [r[2].get("model") for r in rungs[4:]] == [f"/models/{n}" for n in ("inputs", "no-headings", "world")] + [
        "/models/anomaly"] * 2 + [None] * 16  # the retrained rungs' surveys flew Algorithm 1's probes
    assert rungs[3][2]["gradient_update"] == "broyden" and rungs[-1][2] == {}
    assert all(r[2]["warmup_steps"] == 0 for r in rungs[4:-15])  # the warm-up is one rung's one change
    in_flight = {"restore_across": "off", "hold_until_regular": False, "track_innovation_gate": False,
                 "track_weighting": "constant", "track_rewind": 0, "reprobe_unexplained": 1.0,
                 "gradient_components": ["Bx", "By", "Bz", "D", "I"], "gradient_weighting": "objective",
                 "mirror_average": False, "track_source": "features", "refute_estimate": False,
                 "rewarm_after_hold": False, "contradiction_deg": 180.0, "fallback_track": False}
    for i, rung in enumerate(rungs[-15:]):  # the in-flight rules, one a rung, in the order the ladder adds them
        assert rung[2] == dict(list(in_flight.items())[i:])
    assert all(in_flight.items() <= r[2].items() for r in rungs[4:-14])
    for _, method, params in rungs:  # every rung is a valid [methods.<method>] table
        (PaperParams if method == "attention-dr-paper" else LearnedParams)(**params)


def test_truth_field_benchmark_moves_a_mission_to_the_training_field_and_nothing_else(repo, tmp_path):
    import tomllib

    from geomagnav.experiments.robustness import TRAINING_FIELD, write_missions
    from geomagnav.sim.scenario import load_scenario

    bench = _load(repo, "bench_truth_field")
    paths = [p for p, _ in write_missions(tmp_path, 12, 3000, control=False, regions="world")[""]]
    other = [p for p in paths if (lambda d: (d["field"]["model"], d["mission"]["epoch"]))(
        tomllib.loads(open(p).read())) != TRAINING_FIELD]
    assert other  # a third of the missions on average
    own, moved = load_scenario(other[0]), load_scenario(other[0], bench.SWAP)
    assert (moved.config.field.model, moved.spec.epoch) == TRAINING_FIELD
    assert (own.spec.start, own.spec.waypoints, own.config.sensors) == (moved.spec.start, moved.spec.waypoints,
                                                                       moved.config.sensors)


def test_paired_benchmark_reads_toml_values_and_names_a_bad_override(repo):
    import pytest

    bench = _load(repo, "bench_paired")
    assert bench.overrides(["methods.broyden.damping=0.1", 'field.model = "igrf14"', "a.b=[1, 2]"]) == {
        "methods.broyden.damping": 0.1, "field.model": "igrf14", "a.b": [1, 2]}
    for bad in ("methods.broyden.damping", "x=", "=1", "x=igrf"):
        with pytest.raises(SystemExit, match=r"^error: override"):
            bench.overrides([bad])


def test_weak_gradient_benchmark_recovers_a_noiseless_field(repo):
    import numpy as np

    bench = _load(repo, "bench_weak_gradient")
    ratios, along = bench.simulate(0.25, 0.54, 8.2, 0.0, 5.0, 20, 200.0, 3, np.random.default_rng(0))
    assert np.allclose(ratios, 1.0) and np.allclose(along, 0.54)  # no noise: J and Δ exact
    noisy, _ = bench.simulate(0.25, 0.54, 8.2, 4.1, 5.0, 20, 200.0, 20, np.random.default_rng(0))
    assert np.std(noisy) > 0.05  # the noise reaches Δ along the weak direction
