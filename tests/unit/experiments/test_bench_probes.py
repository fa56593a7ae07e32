"""benchmarks/bench_probes.py: its probe settings and the cells of its table."""


def _bench(repo):
    import importlib.util
    import sys

    sys.path.insert(0, str(repo / "benchmarks"))  # it flies through bench_ladder's _fly
    try:
        spec = importlib.util.spec_from_file_location("bench_probes", repo / "benchmarks" / "bench_probes.py")
        bench = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(bench)
    finally:
        sys.path.remove(str(repo / "benchmarks"))
    return bench


def test_probe_benchmark_compares_the_default_with_the_meridian_probes(repo):
    from geomagnav.learning.navigators import LearnedParams

    bench = _bench(repo)
    assert list(bench.VARIANTS)[0] == "north-east (default)" and bench.VARIANTS["north-east (default)"] == {}
    assert LearnedParams().probes == "north-east"
    for params in bench.VARIANTS.values():
        LearnedParams(**params)  # every setting is a valid [methods.attention-dr] table


def test_probe_benchmark_cells_count_reached_runs_and_their_median_path(repo):
    bench = _bench(repo)
    runs = [(True, 80, 102.0, 100.0), (False, 300, 1500.0, 100.0), (True, 90, 210.0, 200.0)]
    assert bench._random_cell(runs) == "2/3 (1.035)"  # median of 1.02 and 1.05; the failure left out
    assert bench._random_cell([(False, 300, 1500.0, 100.0)]) == "0/1"
    assert bench._paper_cell(runs) == "2/3; seed 0 80, 102.0 km; reached 85.0, 156.0 km"
    assert bench._paper_cell(runs[1:]) == "1/2; seed 0 not reached; reached 90.0, 210.0 km"
