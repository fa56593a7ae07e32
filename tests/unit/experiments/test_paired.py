"""geomagnav.experiments.paired: both arms on the same runs, unloadable missions left out of both."""

from geomagnav.experiments.paired import PairedResults, fly_paired, paired_rows


def test_rows_count_the_discordant_runs():
    runs = [(True, True)] * 6 + [(True, False)] * 3 + [(False, True)]
    (row,) = paired_rows("all", {("broyden", "with anomalies"): runs})
    assert row == "| all | broyden | with anomalies | 9/10 (90.0%) | 7/10 (70.0%) | 3 | 1 | 0.62 |"


def test_pooled_joins_the_seeds_runs():
    res = PairedResults({0: {("m", "k"): [(True, False)]}, 1: {("m", "k"): [(False, False)], ("m", "j"): [(True, True)]}})
    assert res.pooled() == {("m", "k"): [(True, False), (False, False)], ("m", "j"): [(True, True)]}


def test_equal_arms_agree_run_by_run_and_an_arm_that_cannot_load_leaves_the_mission_out():
    same = fly_paired([0], 2, 1, ["broyden"], None, {"methods.broyden.damping": 0.25}, progress=False)
    assert same.flown == {0: 4} and same.left_out == {0: 0}  # two missions and their controls
    runs = [pair for pairs in same.by_seed[0].values() for pair in pairs]
    assert len(runs) == 4 and all(a == b for a, b in runs)  # the shipped damping: the same flights
    bad = fly_paired([0], 2, 1, ["broyden"], None, {"methods.broyden.damping": 2.0}, progress=False)
    assert bad.by_seed == {} and bad.left_out == {0: 4} and bad.flown == {0: 0}
