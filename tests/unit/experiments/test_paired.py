"""geomagnav.experiments.paired: both arms on the same runs, unloadable missions left out of both."""

from geomagnav.experiments.paired import PairedResults, fly_paired, header, paired_rows, seed_rows


def _runs(*flags):
    return [((a, 1.0), (b, 1.0)) for a, b in flags]


def test_rows_count_the_discordant_runs_and_compare_the_paths_of_runs_reached_in_both():
    both = [((True, 1.0 + 0.1 * i), (True, 1.0 + 0.1 * i - 0.05 * (i < 5))) for i in range(6)]
    runs = both + [((True, 1.0), (False, 9.0))] * 3 + [((False, 9.0), (True, 1.0))]
    (row,) = paired_rows("all", {("broyden", "with anomalies"): runs})
    assert row.startswith("| all | broyden | with anomalies | 9/10 (90.0%) | 7/10 (70.0%) | 3 | 1 | 0.62 | ")
    assert row.endswith(" | 1.250 → 1.200 (6) | 5, 0 | 0.062 |")  # all 5 shorter: 2 · 2⁻⁵
    assert header("all").splitlines()[0].count("|") == row.count("|")
    assert header("seed", "own field", "training field").startswith("| seed | method | missions | own field | training field | own field only |")


def test_pooled_joins_the_seeds_runs():
    res = PairedResults({0: {("m", "k"): _runs((True, False))},
                         1: {("m", "k"): _runs((False, False)), ("m", "j"): _runs((True, True))}})
    assert res.pooled() == {("m", "k"): _runs((True, False), (False, False)), ("m", "j"): _runs((True, True))}


def test_seed_rows_give_each_seed_then_the_pool_only_with_several_seeds():
    one = PairedResults({7: {("m", "k"): _runs((True, False))}})
    assert [r.split(" | ")[0] for r in seed_rows(one)] == ["| 7"]
    two = PairedResults({7: {("m", "k"): _runs((True, False))}, 9: {("m", "k"): _runs((True, True))}})
    assert [r.split(" | ")[0] for r in seed_rows(two)] == ["| 7", "| 9", "| all"]
    assert seed_rows(two)[-1] == paired_rows("all", two.pooled())[0]


def test_equal_arms_agree_run_by_run_and_an_arm_that_cannot_load_leaves_the_mission_out():
    same = fly_paired([0], 2, 1, ["broyden"], None, {"methods.broyden.damping": 0.25}, progress=False)
    assert same.flown == {0: 4} and same.left_out == {0: 0}  # two missions and their controls
    runs = [pair for pairs in same.by_seed[0].values() for pair in pairs]
    assert len(runs) == 4 and all(a == b for a, b in runs)  # the shipped damping: the same flights
    by_region = {region: sum(len(r) for r in pairs.values()) for region, pairs in same.by_region.items()}
    assert by_region == {"paper": 2, "north-atlantic": 2}  # mission i flies region i mod 7
    assert sorted(p for pairs in same.by_region.values() for r in pairs.values() for p in r) == sorted(runs)
    assert sorted(p for pairs in same.by_placement.values() for r in pairs.values() for p in r) == sorted(runs)
    placed = {label: {kind: len(r) for (_, kind), r in pairs.items()} for label, pairs in same.by_placement.items()}
    assert placed["none"]["without anomalies"] == 2  # the controls carry no made-up anomaly
    bad = fly_paired([0], 2, 1, ["broyden"], None, {"methods.broyden.damping": 2.0}, progress=False)
    assert bad.by_seed == {} and bad.left_out == {0: 4} and bad.flown == {0: 0}
