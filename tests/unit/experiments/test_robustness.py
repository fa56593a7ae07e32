"""The robustness benchmarks: the world mission sampler (regions, open water, UTM zone width,
NOAA zones, truth fields, anomalies, seeding), the paper-region random missions and their
files, and tiny end-to-end runs of both.
"""

import hashlib
import json
import math
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from geomagnav.core.config import toml_text
from geomagnav.core.errors import InputError
from geomagnav.experiments.reproduce import straight_line_km
from geomagnav.experiments.robustness import (
    CRUST_NOTE,
    ENDPOINT_NT,
    ISLAND_CLEARANCE_KM,
    ISLANDS,
    LEG_KM,
    OTHER_FIELDS,
    PLACEMENTS,
    REPEAT_SEED_STRIDE,
    WITH_ANOMALIES,
    WORLD_REGIONS,
    ZONE_HALF_WIDTH_DEG,
    anomaly_placement,
    crust_anomaly,
    has_made_up_anomalies,
    mission_docs,
    mission_region,
    random_mission,
    route_ok,
    run_robustness,
    truth_group,
    world_mission,
    why_table,
    world_tables,
    write_missions,
)
from geomagnav.field import get_model
from geomagnav.sim.routes import great_circle_km, route_points
from geomagnav.sim.scenario import load_scenario


PNG = b"\x89PNG\r\n\x1a\n"
MISSIONS = 70  # ten per region


@pytest.fixture(scope="module")
def docs():
    return mission_docs(MISSIONS, 0, "world")


def _box_of(point, region):
    return [b for b in WORLD_REGIONS[region] if b[0] <= point[0] <= b[1] and b[2] <= point[1] <= b[3]]


def _ends(doc):
    m = doc["mission"]
    return (m["start"]["lat"], m["start"]["lon"]), (m["waypoints"][0]["lat"], m["waypoints"][0]["lon"])


def test_regions_are_round_robin_over_every_basin_and_routes_stay_in_one_open_water_box(docs):
    assert list(WORLD_REGIONS) == ["paper", "north-atlantic", "south-atlantic", "indian",
                                   "north-pacific-west", "north-pacific-east", "south-pacific"]
    assert WORLD_REGIONS["paper"] == ((20.0, 30.0, 130.0, 140.0),)
    for i, doc in enumerate(docs):
        region = mission_region(i, "world")
        assert region == list(WORLD_REGIONS)[i % 7] and f"region {region}," in doc["description"]
        a, b = _ends(doc)
        assert abs(a[0]) <= 60 and abs(b[0]) <= 60
        assert set(_box_of(a, region)) & set(_box_of(b, region)), (i, a, b)  # one convex box
        if region == "paper":
            assert all(great_circle_km(p, c) >= ISLAND_CLEARANCE_KM for p in (a, b) for c in ISLANDS)
    assert mission_region(3, "paper") == "paper"


def test_routes_fit_their_utm_zone_and_avoid_noaa_zones(tmp_path, docs):
    for doc in docs[:21]:
        path = tmp_path / f"{doc['name']}.toml"
        path.write_text(toml_text(doc))
        sc = load_scenario(path)
        a, b = _ends(doc)
        assert doc["projection"]["northern"] == (a[0] + b[0] >= 0)
        assert LEG_KM[0] <= straight_line_km(str(path)) <= LEG_KM[1]
        lat, lon = route_points(sc.projection, [a, b])
        off = (lon - sc.projection.central_meridian + 180.0) % 360.0 - 180.0
        assert np.max(np.abs(off)) <= ZONE_HALF_WIDTH_DEG
        assert sc.route_h_nt() >= 6000.0


def test_route_ok_refuses_caution_zones_wide_routes_and_islands():
    wmm = get_model("wmm2020")
    assert route_ok((-59.0, 130.0), (-57.5, 131.0), "indian", wmm, 2021.0) is None  # H < 6000 nT
    assert route_ok((-49.0, 122.0), (-47.5, 123.0), "indian", wmm, 2021.0) == {
        "zone": 51, "northern": False, "ellipsoid": "intl"}
    assert route_ok((50.0, -40.0), (50.5, -34.5), "north-atlantic", wmm, 2021.0) is None  # 5.5° wide
    assert route_ok((50.0, -41.5), (51.5, -37.0), "north-atlantic", wmm, 2021.0) is not None
    assert route_ok((25.9, 131.25), (24.0, 133.5), "paper", wmm, 2021.0) is None  # on the Daito islands
    assert route_ok((25.9, 132.5), (24.0, 133.5), "paper", wmm, 2021.0) is not None
    assert route_ok((30.0, -40.0), (30.1, -40.1), "north-atlantic", wmm, 2021.0) is None  # too short


def test_truth_fields_and_anomaly_kinds_are_drawn_and_recorded(docs):
    groups = [truth_group(d) for d in docs]
    assert 0.15 < groups.count("other model/epoch") / len(docs) < 0.55
    for doc, group in zip(docs, groups):
        model, epoch = doc["field"]["model"], doc["mission"]["epoch"]
        if group == "other model/epoch":
            low, high = dict(OTHER_FIELDS)[model]
            assert low <= epoch <= high and (model, epoch) != ("wmm2020", 2021.0)
            assert get_model(model).valid_from <= epoch < get_model(model).valid_to
        else:
            assert (model, epoch) == ("wmm2020", 2021.0)
        assert f"truth field {model} at {epoch:.3f}" in doc["description"]
    kinds = {a["type"] for d in docs for a in d["anomaly"]}
    assert kinds == {"peaks", "dipole", "external"}
    assert any(not d["anomaly"] for d in docs) and sum(bool(d["anomaly"]) for d in docs) > MISSIONS / 2
    storms = [a for d in docs for a in d["anomaly"] if a["type"] == "external"]
    assert all(a["amplitude"][0] < 0 for a in storms)


def test_an_anomaly_on_the_start_or_destination_exceeds_100_nt_there(tmp_path, docs):
    found = 0
    for doc in docs:
        ends = _ends(doc)
        on_end = [a for a in doc["anomaly"] if a["type"] == "dipole" and (a["lat"], a["lon"]) in ends]
        if not on_end:
            continue
        found += 1
        path = tmp_path / f"{doc['name']}.toml"
        path.write_text(toml_text(doc))
        sc = load_scenario(path)
        point = (on_end[0]["lat"], on_end[0]["lon"])
        total = sc.field.xyz(*point, 0.0, sc.spec.epoch)
        main = sc.field.model.xyz(*point, 0.0, sc.spec.epoch)
        assert math.hypot(*(t - m for t, m in zip(total, main))) >= ENDPOINT_NT[0] - 1e-6 > 100.0
    assert found >= 5


def test_the_placement_of_a_missions_anomalies_is_where_they_exceed_100_nt(docs):
    start, end = docs[0]["mission"]["start"], docs[0]["mission"]["waypoints"][-1]
    far = {"lat": start["lat"] + 0.5 * (end["lat"] - start["lat"]), "lon": start["lon"] + 0.5 * (end["lon"] - start["lon"])}

    def dipole(at, moment):
        return {"type": "dipole", "lat": at["lat"], "lon": at["lon"], "seafloor_depth_m": 3000.0,
                "burial_depth_m": 1000.0, "moment": moment}

    storm = {"type": "external", "amplitude": [-300.0, 0.0, 0.0], "onset": docs[0]["mission"]["epoch"] + 1e-4}
    big, small = 4e11, 1e9  # hundreds of nT 4 km above the source; a fraction of one
    placed = {
        "at the start": [dipole(start, big), dipole(end, big)],
        "at the destination": [dipole(end, big), storm],
        "on the way only": [dipole(far, big), dipole(start, small), storm],
        "none": [crust_anomaly()],
    }
    for where, anomalies in placed.items():
        assert anomaly_placement({**docs[0], "anomaly": anomalies}) == where
    assert anomaly_placement({**docs[0], "anomaly": []}) == "none"
    assert set(placed) == set(PLACEMENTS)
    recs = [{"reached": True, "distance_km": 200.0 + 10 * i, "miss_km": 1.0} for i in range(4)]
    table = world_tables({"oracle": recs}, [200.0] * 4, [{**docs[0], "anomaly": a} for a in placed.values()],
                         None, "w")[2]
    assert [(r[0], r[2], r[4]) for r in table.rows] == [(w, "1", f"{1 + i / 20:.3f}") for i, w in enumerate(PLACEMENTS)]


def test_missions_are_seeded_per_index_and_seed():
    a = world_mission(9, 4)
    assert a == world_mission(9, 4) and a["seed"] == 13
    assert world_mission(10, 4) != a and world_mission(9, 5) != a
    assert mission_docs(3, 4, "world")[2] == world_mission(2, 4)
    with pytest.raises(InputError, match="unknown --regions 'moon'"):
        mission_docs(1, 0, "moon")


def test_tiny_world_benchmark_writes_region_and_truth_field_tables(tmp_path):
    tables, fig = run_robustness(tmp_path, missions=7, methods=("gradient-2d", "oracle"),
                                 backend="serial", progress=False, regions="world")
    by_region, by_field, by_placement, why = tables
    assert by_placement.name == "robustness-world-placement"
    assert {r[0] for r in by_placement.rows} <= set(PLACEMENTS)
    assert why.name == "robustness-world-why" and [r[1] for r in why.rows] == ["2-D approach", "Oracle (truth)"] * 2
    assert fig.name == "robustness-world.png" and fig.read_bytes().startswith(PNG)
    assert [r[0] for r in by_region.rows] == [r for r in [*WORLD_REGIONS, "all", WITH_ANOMALIES] for _ in range(2)]
    assert all(r[2] == "1" for r in by_region.rows[:-4]) and by_region.rows[-3][2] == "7"
    assert {r[0] for r in by_field.rows} <= {"training field", "other model/epoch"}
    oracle = by_region.rows[-3]
    assert oracle[1] == "Oracle (truth)" and oracle[3].startswith("100.0%") and "%" in oracle[6]
    for t in tables:
        assert (tmp_path / f"{t.name}.md").read_text() == t.markdown()
    assert len(list((tmp_path / "missions").glob("world-*.toml"))) == 14
    saved = tomllib.loads((tmp_path / "missions" / "world-0003.toml").read_text())
    assert saved == json.loads(json.dumps({k: v for k, v in world_mission(3, 0).items() if v != []}))
    runs = [json.loads(f.read_text())["result"] for f in (tmp_path / "runs").glob("*.json")]
    assert len(runs) == 28 and all({"miss_km", "straight_km", "fallback_steps"} <= set(r) for r in runs)


def test_repeats_fly_each_mission_with_its_own_noise_seeds_and_count_runs(tmp_path):
    tables, fig = run_robustness(tmp_path, missions=7, methods=("oracle",), backend="serial",
                                 progress=False, regions="world", control=False, repeats=2)
    by_region, by_field, by_placement, why = tables
    assert by_placement.name == "robustness-world-placement"
    assert {r[0] for r in by_placement.rows} <= set(PLACEMENTS)
    assert by_region.header[2] == "Runs" and all(r[2] == "2" for r in by_region.rows[:-2])
    assert by_region.rows[-2][2] == "14" and why.rows[0][2].endswith("/14")
    assert any("flown 2 times" in n for n in by_region.notes)
    runs = [json.loads(f.read_text())["result"] for f in (tmp_path / "runs").glob("*.json")]
    seeds = sorted((r["scenario"].rsplit("/", 1)[-1], r["seed"]) for r in runs)
    assert seeds == sorted((f"world-{i:04d}", i + r * REPEAT_SEED_STRIDE) for i in range(7) for r in (0, 1))
    with pytest.raises(InputError, match="--repeats must be >= 1"):
        run_robustness(tmp_path, missions=1, methods=("oracle",), progress=False, repeats=0)


def test_world_missions_over_the_crust_pair_with_the_plain_ones(docs):
    crusted = mission_docs(7, 0, "world", crust=True)
    for plain, doc in zip(docs, crusted):
        assert doc["name"] == plain["name"] + "-crust" and "real crust" in doc["description"]
        assert doc["anomaly"] == [crust_anomaly(), *plain["anomaly"]]
        assert {k: v for k, v in doc.items() if k not in ("name", "description", "anomaly")} == \
            {k: v for k, v in plain.items() if k not in ("name", "description", "anomaly")}
    rec = {"reached": True, "distance_km": 200.0, "miss_km": 1.0}
    results = {"oracle": [rec] * 7}
    by_region, *_ = world_tables(results, [190.0] * 7, crusted, results, "w")
    clean = sum(not d["anomaly"] for d in docs[:7])
    assert CRUST_NOTE in by_region.notes and f"7 missions, {clean} of them without anomalies" in by_region.notes[0]
    assert "(crust kept)" in by_region.header[-1] and "real crust" in by_region.title
    plain_table, *_ = world_tables(results, [190.0] * 7, docs[:7], results, "w")
    assert CRUST_NOTE not in plain_table.notes and "(crust kept)" not in plain_table.header[-1]


def test_the_why_table_counts_each_failed_mission_once_under_each_reason_it_names():
    ok = {"arrived": True, "why": []}
    storm = {"arrived": False, "why": ["anomaly on the way: at 3 of 40 readings", "anomaly at the destination: 200 nT",
                                       "anomaly on the way: again, on leg 2", "storm: F = 0.1 at the destination"]}
    multi = {"arrived": False, "why": ["leg 0: weak gradient: 0.4 nT/km", "leg 1: ambiguous signature: 41 km",
                                       "leg 1: stop below the noise: By within 0.1 nT"]}
    lost = {"arrived": False, "why": ["no limit of the field: the leg ended (max_iterations)"]}
    table = why_table({"broyden": [ok, storm, multi, lost], "oracle": [ok, ok, ok, ok]}, "w", "World",
                      {"broyden": [ok, ok, ok, lost], "oracle": [ok, ok, ok, ok]})
    assert table.name == "w-why" and table.header[:4] == ("Missions", "Method", "Not arrived", "Anomaly at the start")
    assert table.rows == (("with anomalies", "Broyden", "3/4", "0", *"1111111"),
                          ("with anomalies", "Oracle (truth)", "0/4", *"00000000"),
                          ("without anomalies", "Broyden", "1/4", *"00000001"),
                          ("without anomalies", "Oracle (truth)", "0/4", *"00000000"))
    assert len(why_table({"oracle": [ok]}, "w", "World").rows) == 1
    with pytest.raises(ValueError, match="not a diagnosis"):
        why_table({"broyden": [{"arrived": False, "why": ["lost at sea"]}]}, "w", "World")


def test_random_missions_are_seeded_valid_scenarios(tmp_path):
    a, b = random_mission(3, 7), random_mission(3, 7)
    assert a == b and random_mission(4, 7) != a
    for i in range(12):
        doc = random_mission(i, 0)
        path = tmp_path / f"m{i}.toml"
        path.write_text(toml_text(doc))
        assert tomllib.loads(path.read_text()) == json.loads(json.dumps(doc))
        sc = load_scenario(path)
        start, dest = sc.spec.start, sc.spec.waypoints[0]
        for lat, lon in (start, dest):
            assert 20 <= lat <= 30 and 130 <= lon <= 140
        assert LEG_KM[0] <= straight_line_km(str(path)) <= LEG_KM[1]
        assert all(a["type"] in ("peaks", "dipole") for a in doc["anomaly"])
    kinds = [a["type"] for i in range(40) for a in random_mission(i, 0)["anomaly"]]
    assert "peaks" in kinds and "dipole" in kinds


def _missions_sha256(folder: Path) -> str:
    """The files' hash with every float literal rounded to 10 significant digits: a dipole's
    moment solves a quadratic in field values, whose last bits differ between CPUs."""
    h = hashlib.sha256()
    for p in sorted(folder.iterdir()):
        text = re.sub(r"-?\d+\.\d+(e[-+]?\d+)?", lambda m: f"{float(m.group()):.10g}", p.read_text())
        h.update(p.name.encode() + b"\0" + text.encode())
    return h.hexdigest()


def test_mission_files_without_the_crust_are_unchanged(tmp_path):
    """The files of missions 0-1 (and controls) as written without the crust option (tomli-w's
    formatting; their tables parse equal to those of the hand-written writer before it)."""
    for regions, sha in (("paper", "a6ff81b9e20ceef3a843a6776f3ece2fc59b30800a0c206ae46583989c71c8c7"),
                         ("world", "3ccd335d8816bc16e17aa9a0d9a0d2e384ffdca0c9b72144f42458dd180bb974")):
        write_missions(tmp_path / regions, 2, 0, True, regions)
        assert _missions_sha256(tmp_path / regions / "missions") == sha


def test_robustness_benchmark(tmp_path):
    (table, why), fig = run_robustness(tmp_path, missions=4, methods=("gradient-2d", "signature"),
                                        backend="serial", progress=False)
    assert fig.read_bytes().startswith(PNG)
    assert [r[0] for r in table.rows] == ["2-D approach", "Signature"]
    assert all(r[1] == "4" and "%" in r[2] and "%" in r[6] for r in table.rows)
    runs = [json.loads(f.read_text())["result"] for f in (tmp_path / "runs").glob("*.json")]
    miss = [r["miss_km"] for r in runs if r["method"] == "gradient-2d" and "control" not in r["scenario"]]
    assert table.rows[0][5] == f"{np.median(miss):.1f}"
    failed = [r for r in runs if r["method"] == "gradient-2d" and "control" not in r["scenario"] and not r["arrived"]]
    assert why.rows[0][2] == f"{len(failed)}/4" and all(r["why"] for r in failed)
    assert len(list((tmp_path / "missions").glob("*.toml"))) == 8
    control = tomllib.loads((tmp_path / "missions" / "robust-0000-control.toml").read_text())
    full = tomllib.loads((tmp_path / "missions" / "robust-0000.toml").read_text())
    assert "anomaly" not in control and control["mission"] == full["mission"]
    assert control["sensors"] == full["sensors"] and control["seed"] == full["seed"]
    assert (tmp_path / "robustness.md").read_text() == table.markdown()
    with pytest.raises(InputError, match="unknown method"):
        run_robustness(tmp_path, missions=1, methods=("nope",), progress=False)
    bad = subprocess.run([str(Path(sys.executable).parent / "geomagnav"), "bench", "nope"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "unknown benchmark 'nope'" in bad.stderr


def test_the_with_anomalies_row_counts_only_the_missions_that_carry_made_up_ones(docs):
    crusted = mission_docs(7, 0, "world", crust=True)
    made_up = [has_made_up_anomalies(d) for d in crusted]
    assert made_up == [bool(d["anomaly"]) for d in docs[:7]] and any(made_up) and not all(made_up)
    recs = [{"reached": m, "distance_km": 300.0 if m else 200.0, "miss_km": 1.0} for m in made_up]
    by_region, *_ = world_tables({"oracle": recs}, [200.0] * 7, crusted, None, "w")
    row = by_region.rows[-1]
    assert row[0] == WITH_ANOMALIES and row[2] == str(sum(made_up))
    assert row[3].startswith("100.0%") and row[4] == "1.500"
    assert by_region.rows[-2][0] == "all" and by_region.rows[-2][2] == "7"
    assert f"the other {sum(made_up)}" in by_region.notes[0]
