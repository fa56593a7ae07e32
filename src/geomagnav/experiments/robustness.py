"""``geomagnav bench robustness``: random missions with random anomalies and sensor noise.

Beyond the paper. Mission i (seed ``seed + i``, one `numpy.random.Generator` each) draws:

- start and destination uniform in 20-30°N, 130-140°E, 150-500 km apart (UTM straight line);
- with probability 1/2 a peaks-type anomaly (eq 41) over a box of 1-3° a side, and 0-2 induced
  point dipoles (moment log-uniform 5e11-2e13 A·m², sea floor 1-5 km, burial 0.5-3 km); each
  centred on a uniform point of the route's middle 60% plus N(0, 0.3°) per axis, so that it
  matters; the peaks scale is s·(1, 2/3, 1/3) nT on (Bx, By, Bz) as in §4.2, s uniform in
  100-600 with a random sign;
- magnetometer white noise σ ~ U(0, 5) nT per axis, heading execution noise σ ~ U(0, 2)°, speed
  error σ ~ U(0, 3)%.

Each mission is written as a scenario file ``OUT/missions/robust-XXXX.toml`` (rerun one with
``geomagnav run FILE``), with its control ``robust-XXXX-control.toml`` (the same route, noise and
seed without the anomalies); every method flies every mission on the process pool of
`geomagnav.experiments.executor.run_tasks` (resumable). Reported per method: success rate (Wilson
95% interval), the travelled distance over the straight line (reached missions only), the
median miss (the truth distance from the arrival to the destination, every mission), and the
control's success rate.

``--repeats K`` flies every mission K times, repeat r with run seed ``seed + i + r·10⁶``
(`REPEAT_SEED_STRIDE`): the same route and anomalies under K draws of the sensor noise, the
execution noise, the currents and the navigator's own draws. The closed loop amplifies a
reading's noise into a different track, so one draw per mission can reach or not by chance;
with K > 1 the tables count runs.

``--regions world`` (`world_mission`, files ``world-XXXX.toml``) flies missions over every ocean
basin instead. Mission i is in region ``WORLD_REGIONS[i % 7]`` (paper, north-atlantic,
south-atlantic, indian, north-pacific-west, north-pacific-east, south-pacific), and draws:

- the truth field: with probability 1/3 another main-field model or epoch, uniformly one of
  IGRF-14 at U(2021, 2029.9), WMM2025 at U(2025, 2029.9) and WMM2020 at U(2021, 2024.9); else
  the training field, WMM2020 at 2021.0 (the file's ``[field] model`` and ``mission.epoch``);
- start and destination uniform in one of the region's open-ocean boxes (`WORLD_REGIONS`,
  chosen with probability proportional to its area in degrees²), 150-500 km apart. The boxes
  are hand-chosen from well-known coordinates to hold no land and no island, so the whole
  straight route, which stays inside its (convex) box, is over open water; the paper's region
  (20-30°N, 130-140°E) is kept as the paper has it, and there start and destination keep
  `ISLAND_CLEARANCE_KM` from the centres of its islands (`ISLANDS`: the Daito islands,
  Okinotorishima) and of Kikaijima and Yakushima just outside it. A route is drawn again when a
  point of it (every 5 km, `geomagnav.sim.routes.route_points`) is more than
  `ZONE_HALF_WIDTH_DEG` from the central meridian of its UTM zone (the zone of the route's
  midpoint; the hemisphere likewise), or when the truth field's main-field H there is under
  6000 nT (NOAA's blackout and caution zones; this happens south of Australia);
- anomalies: none with probability 1/5; else, each independently, a peaks box (probability 1/2)
  and 0-2 seamount dipoles as above, a storm (probability 3/10: an `ExternalDisturbance` of
  dBx = -U(50, 300) nT, dBy and dBz up to ±20% and ±30% of it, onset U(0.5, 24) h after the
  start), and (probability 1/4) a seamount dipole right under the start or the destination
  (even odds) whose moment is scaled so that |ΔB| there, of all the mission's anomalies
  together, is U(120, 600) nT (or more, where the others alone exceed that);
- sensor noise as above.

Reported per region and method, over all regions, over the missions that carry made-up
anomalies (``"with anomalies"``: the one in five drawn without any, and those whose draws all came
up empty, are left out of that row), and per truth-field group ("training field" or "other
model/epoch") and method, with the controls; `WORLD_METHODS` by default, oracle included.
Either set also counts, per method, why the missions that did not arrive failed (`why_table`,
from each run's ``why``).

``--crust`` (`with_crust`) adds the real crust, NOAA's WMMHR2025 degrees 16-133
(`geomagnav.field.anomalies.CrustAnomaly`, everywhere, on any main field), to every mission of
either set, after the draws: route, made-up anomalies, noise and seed are those of the same
mission without ``--crust``, so the two runs pair. The files are ``robust-XXXX-crust.toml`` and
``world-XXXX-crust.toml``, the tables and figure ``*-crust``. The control keeps the crust: it is
part of the real field, and the control removes only the made-up anomalies, so a mission and its
control differ by those alone.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from geomagnav.core.errors import InputError
from geomagnav.core import fileio
from geomagnav.core.config import toml_text
from geomagnav.core.registry import available_navigators
from geomagnav.sim.routes import (great_circle_km, leg_lengths_km, min_horizontal_nt, route_anomalies, route_points,
                                  wrap_lon)
from geomagnav.experiments.stats import as_float, success_rate, summarize
from geomagnav.experiments.executor import Task, check_backend, resolve_mission, run_tasks
from geomagnav.experiments.tables import Table, method_label
from geomagnav.field.anomalies import HOURS_PER_YEAR
from geomagnav.sim.diagnosis import ANOMALY_NT, REASONS, departure_nt, reason_of

REGION_LAT = (20.0, 30.0)
REGION_LON = (130.0, 140.0)
LEG_KM = (150.0, 500.0)
DEFAULT_METHODS = ("attention-dr", "gradient-2d", "evolutionary", "broyden", "signature", "mpc")
WORLD_METHODS = (*DEFAULT_METHODS, "oracle")
REGION_SETS = ("paper", "world")
REPORT_WORLD_MISSIONS = 14  # two per region in `geomagnav reproduce`'s report
WITH_ANOMALIES = "with anomalies"  # the by-region table's row over the missions that carry made-up ones
PLACEMENTS = ("at the start", "at the destination", "on the way only", "none")  # `anomaly_placement`

Box = tuple[float, float, float, float]  # lat_min, lat_max, lon_min, lon_max (deg, lon in -180..180)
# Open-ocean boxes per region: no land and no island inside (see the module docstring).
WORLD_REGIONS: dict[str, tuple[Box, ...]] = {
    "paper": ((*REGION_LAT, *REGION_LON),),
    "north-atlantic": ((25.0, 40.0, -60.0, -35.0),  # between Bermuda (64.8°W) and the Azores (31.2°W)
                       (45.0, 55.0, -40.0, -20.0)),  # Newfoundland to Ireland
    "south-atlantic": ((-35.0, -22.0, -30.0, -8.0),  # south of Trindade, north of Tristan da Cunha
                       (-50.0, -42.0, -40.0, -15.0)),  # north of South Georgia, west of Gough
    "indian": ((-35.0, -22.0, 68.0, 100.0),  # east of Rodrigues, north of Amsterdam Island
               (-15.0, -5.0, 75.0, 95.0),  # between Chagos (72.5°E) and the Cocos (96.8°E)
               (-60.0, -44.0, 100.0, 140.0)),  # south of Australia, west of Tasmania
    "north-pacific-west": ((30.0, 42.0, 150.0, 175.0),),  # east of Japan, south of the Kurils
    "north-pacific-east": ((15.0, 30.0, -150.0, -125.0),  # east of Hawaii, west of Clarion
                           (35.0, 50.0, -160.0, -135.0)),
    "south-pacific": ((-45.0, -30.0, -125.0, -90.0),  # south of Easter Island, west of Juan Fernández
                      (-20.0, -5.0, -125.0, -100.0)),  # east of the Marquesas, west of Galápagos
}
# Islands in or next to the paper's box (lat, lon of their centres).
ISLANDS = ((25.93, 131.30), (25.85, 131.23), (24.47, 131.18),  # Kita-, Minami-, Oki-Daito
           (20.42, 136.08),  # Okinotorishima
           (28.32, 129.98), (30.35, 130.53))  # Kikaijima, Yakushima
ISLAND_CLEARANCE_KM = 40.0
ZONE_HALF_WIDTH_DEG = 3.0  # a UTM zone's own band: 6° of longitude about its central meridian
TRAINING_FIELD = ("wmm2020", 2021.0)
OTHER_FIELDS = (("igrf14", (2021.0, 2029.9)), ("wmm2025", (2025.0, 2029.9)), ("wmm2020", (2021.0, 2024.9)))
OTHER_FIELD_SHARE = 1.0 / 3.0
NO_ANOMALY_SHARE = 0.2
STORM_PROBABILITY = 0.3
ENDPOINT_PROBABILITY = 0.25
ENDPOINT_NT = (120.0, 600.0)
MAX_DRAWS = 10_000
CRUST_SUFFIX = "-crust"
REPEAT_SEED_STRIDE = 1_000_000  # run seed of repeat r of mission i: seed + i + r·stride


def random_mission(index: int, seed: int) -> dict[str, Any]:
    """The scenario mapping of robustness mission ``index`` (see the module docstring)."""
    from geomagnav.geo.utm import UTMProjection, utm_zone

    rng = np.random.default_rng(np.random.SeedSequence([seed, index]))
    while True:
        a = (rng.uniform(*REGION_LAT), rng.uniform(*REGION_LON))
        b = (rng.uniform(*REGION_LAT), rng.uniform(*REGION_LON))
        zone = utm_zone(0.5 * (a[1] + b[1]))
        if LEG_KM[0] <= leg_lengths_km(UTMProjection(zone, True, "intl"), (a, b))[0] <= LEG_KM[1]:
            break
    anomalies = route_anomalies(rng, a, b)
    sigma = rng.uniform(0.0, 5.0)
    return {
        "name": f"robust-{index:04d}",
        "description": f"robustness benchmark mission {index} (seed {seed}): "
                       f"{len(anomalies)} random anomalies, random sensor noise",
        "seed": seed + index,
        "mission": {"start": {"lat": a[0], "lon": a[1]}, "waypoints": [{"lat": b[0], "lon": b[1]}],
                    "epoch": 2021.0, "epsilon": 0.02, "max_iterations": 300},
        "field": {"model": "wmm2020"},
        "projection": {"zone": zone, "northern": True, "ellipsoid": "intl"},
        "sensors": {"magnetometer_noise_nt": [sigma] * 3, "heading_noise_deg": rng.uniform(0.0, 2.0),
                    "speed_sigma": rng.uniform(0.0, 0.03)},
        "anomaly": anomalies,
    }


def truth_group(doc: dict[str, Any]) -> str:
    """"training field" when a mission flies WMM2020 at 2021.0, else "other model/epoch"."""
    same = (doc["field"]["model"], doc["mission"]["epoch"]) == TRAINING_FIELD
    return "training field" if same else "other model/epoch"


def anomaly_placement(doc: dict[str, Any]) -> str:
    """Where mission ``doc``'s made-up anomalies sit: `PLACEMENTS`' "at the start" where, at sea
    level at the mission's epoch, they depart from the main field (`departure_nt`, as the run's
    diagnosis measures it) by more than its `ANOMALY_NT` at the start (wherever else they do);
    "at the destination" where they do so at the last waypoint and not at the start; "on the way
    only" where they do neither (a storm, which begins after the start, is on the way); "none"
    without any (the real crust aside)."""
    from geomagnav.field import GeomagneticField, anomalies_from_config, get_model

    made_up = [a for a in doc.get("anomaly", ()) if a["type"] != "crust"]  # a file omits an empty list
    if not made_up:
        return PLACEMENTS[3]
    start, end = doc["mission"]["start"], doc["mission"]["waypoints"][-1]
    epoch = doc["mission"]["epoch"]
    field = GeomagneticField(get_model(doc["field"]["model"]),  # induced dipoles follow the main field
                             anomalies_from_config(made_up, epoch))
    at_start, at_end = departure_nt(field, [start["lat"], end["lat"]], [start["lon"], end["lon"]], 0.0,
                                    epoch) > ANOMALY_NT
    return PLACEMENTS[0] if at_start else PLACEMENTS[1] if at_end else PLACEMENTS[2]


def route_ok(a, b, region: str, model, epoch: float) -> dict[str, Any] | None:
    """The ``[projection]`` table of the route a → b if it passes the world benchmark's tests
    (open water, length, UTM zone width, H >= 6000 nT along it; module docstring), else None."""
    from geomagnav.field.models import CAUTION_H_NT
    from geomagnav.geo.utm import UTMProjection, utm_zone

    if region == "paper" and any(great_circle_km(p, c) < ISLAND_CLEARANCE_KM for p in (a, b) for c in ISLANDS):
        return None
    mid_lat, mid_lon = 0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])
    zone, northern = utm_zone(wrap_lon(mid_lon)), mid_lat >= 0.0
    proj = UTMProjection(zone, northern, "intl")
    if not LEG_KM[0] <= leg_lengths_km(proj, (a, b))[0] <= LEG_KM[1]:
        return None
    lat, lon = route_points(proj, (a, b))
    if np.max(np.abs(wrap_lon(lon - proj.central_meridian))) > ZONE_HALF_WIDTH_DEG:
        return None
    if min_horizontal_nt(model, lat, lon, epoch) < CAUTION_H_NT:
        return None
    return {"zone": zone, "northern": northern, "ellipsoid": "intl"}


def _in_box(rng: np.random.Generator, box: Box) -> tuple[float, float]:
    return float(rng.uniform(box[0], box[1])), float(rng.uniform(box[2], box[3]))


def _endpoint_dipole(rng: np.random.Generator, point, model_name: str, epoch: float,
                     others: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """A seamount dipole under ``point`` whose moment makes the anomalies' total |ΔB| there (sea
    level, at ``epoch``, with ``others``) a draw T from ``ENDPOINT_NT``: the induced dipole's
    ΔB is k·u, linear in its moment, so |o + k·u| = T is a quadratic in k (o: the others' ΔB).
    Where no k >= 0 solves it, every k gives more than T, and k = T / |u| is taken."""
    from geomagnav.field import DipoleAnomaly, GeomagneticField, anomalies_from_config, get_model

    doc = {"type": "dipole", "lat": point[0], "lon": point[1],
           "seafloor_depth_m": rng.uniform(1000.0, 5000.0), "burial_depth_m": rng.uniform(500.0, 3000.0),
           "moment": 1.0}
    model = get_model(model_name)
    field = GeomagneticField(model, [*anomalies_from_config(list(others)),
                                     DipoleAnomaly(**{k: v for k, v in doc.items() if k != "type"})])
    at = (point[0], point[1], 0.0, epoch)
    u = np.array(field.anomalies[-1].delta_xyz(*at))
    o = np.array(field.xyz(*at)) - np.array(model.xyz(*at)) - u
    target = rng.uniform(*ENDPOINT_NT)
    uu, ou = float(u @ u), float(o @ u)
    disc = ou * ou - uu * (float(o @ o) - target * target)
    k = (-ou + math.sqrt(disc)) / uu if disc >= 0.0 else -1.0
    return {**doc, "moment": float(k if k > 0.0 else target / math.sqrt(uu))}


def world_mission(index: int, seed: int) -> dict[str, Any]:
    """The scenario mapping of world robustness mission ``index`` (see the module docstring)."""
    from geomagnav.field import get_model

    rng = np.random.default_rng(np.random.SeedSequence([seed, index]))
    region = mission_region(index, "world")
    if rng.random() < OTHER_FIELD_SHARE:
        model_name, years = OTHER_FIELDS[int(rng.integers(len(OTHER_FIELDS)))]
        epoch = float(rng.uniform(*years))
    else:
        model_name, epoch = TRAINING_FIELD
    model = get_model(model_name)
    boxes = WORLD_REGIONS[region]
    area = np.array([(b[1] - b[0]) * (b[3] - b[2]) for b in boxes])
    for _ in range(MAX_DRAWS):
        box = boxes[int(rng.choice(len(boxes), p=area / area.sum()))]
        a, b = _in_box(rng, box), _in_box(rng, box)
        projection = route_ok(a, b, region, model, epoch)
        if projection is not None:
            break
    else:
        raise InputError(f"no route in region {region!r} passed the tests in {MAX_DRAWS} draws")
    anomalies: list[dict[str, Any]] = []
    if rng.random() >= NO_ANOMALY_SHARE:
        anomalies = route_anomalies(rng, a, b)
        if rng.random() < STORM_PROBABILITY:
            dbx = -rng.uniform(50.0, 300.0)
            anomalies.append({"type": "external", "amplitude": [dbx, 0.2 * dbx * rng.uniform(-1, 1),
                                                                0.3 * dbx * rng.uniform(-1, 1)],
                              "onset": epoch + rng.uniform(0.5, 24.0) / HOURS_PER_YEAR})
        if rng.random() < ENDPOINT_PROBABILITY:
            anomalies.append(_endpoint_dipole(rng, a if rng.random() < 0.5 else b, model_name, epoch,
                                              anomalies))
    sigma = rng.uniform(0.0, 5.0)
    kinds = ", ".join(sorted({x["type"] for x in anomalies})) or "no"
    return {
        "name": f"world-{index:04d}",
        "description": f"world robustness mission {index} (seed {seed}), region {region}, truth field "
                       f"{model_name} at {epoch:.3f}: {len(anomalies)} random anomalies ({kinds}), "
                       f"random sensor noise",
        "seed": seed + index,
        "mission": {"start": {"lat": a[0], "lon": a[1]}, "waypoints": [{"lat": b[0], "lon": b[1]}],
                    "epoch": epoch, "epsilon": 0.02, "max_iterations": 300},
        "field": {"model": model_name},
        "projection": projection,
        "sensors": {"magnetometer_noise_nt": [sigma] * 3, "heading_noise_deg": rng.uniform(0.0, 2.0),
                    "speed_sigma": rng.uniform(0.0, 0.03)},
        "anomaly": anomalies,
    }


def crust_anomaly() -> dict[str, Any]:
    """The ``[[anomaly]]`` table of the real crust: WMMHR2025 over its default degree band."""
    from geomagnav.field.anomalies import CrustConfig

    c = CrustConfig()
    return {"type": c.type, "source": c.source, "degrees": list(c.degrees)}


def with_crust(doc: dict[str, Any]) -> dict[str, Any]:
    """Mission ``doc`` with the real crust (`crust_anomaly`) before its anomalies, named
    ``<name>-crust``; everything else unchanged."""
    return {**doc, "name": doc["name"] + CRUST_SUFFIX,
            "description": doc["description"] + "; plus the real crust (WMMHR2025 degrees 16-133)",
            "anomaly": [crust_anomaly(), *doc["anomaly"]]}


def _crust_of(doc: dict[str, Any]) -> list[dict[str, Any]]:
    """A mission's real-crust anomalies: what its control keeps (the rest are made up)."""
    return [a for a in doc["anomaly"] if a["type"] == "crust"]


def has_made_up_anomalies(doc: dict[str, Any]) -> bool:
    """Whether a mission carries an anomaly its control removes (any but the real crust)."""
    return len(doc["anomaly"]) > len(_crust_of(doc))


def _in_row(row: str, label: str, made_up: bool) -> bool:
    """Whether a run labelled ``label`` (its region or truth-field group), with made-up
    anomalies or not, counts in a world table's or figure's ``row``."""
    return row == "all" or row == label or (row == WITH_ANOMALIES and made_up)


def mission_region(index: int, regions: str) -> str:
    """The region of mission ``index``: "paper", or for ``world`` the round-robin of
    `WORLD_REGIONS`."""
    return "paper" if regions == "paper" else list(WORLD_REGIONS)[index % len(WORLD_REGIONS)]


def _rate_cell(recs: Sequence[dict[str, Any]], key: str = "reached") -> str:
    """The share of ``recs`` whose ``key`` is true ("reached" or "arrived"), Wilson 95% CI."""
    p, lo, hi = success_rate(bool(r.get(key)) for r in recs)
    return f"{100 * p:.1f}% [{100 * lo:.1f}, {100 * hi:.1f}]"


ARRIVED_NOTE = ("Reached (success): the map-free stop F(M_k) <= ε within 300 steps; arrived: the true "
                "position ends within the arrival radius of the destination (2 cruise moves, about 10 km).")


def _tile(per_mission: Sequence[Any], runs: int) -> list[Any]:
    """A per-mission sequence repeated for ``runs`` runs in repeat-major order (`fly`)."""
    if runs % len(per_mission):
        raise ValueError(f"{runs} runs are not a whole number of repeats of {len(per_mission)} missions")
    return list(per_mission) * (runs // len(per_mission))


def _ratios(recs: Sequence[dict[str, Any]], straight: Sequence[float]) -> list[float]:
    return [r["distance_km"] / s for r, s in zip(recs, _tile(straight, len(recs))) if r["reached"]]


def _repeats(results: dict[str, list[dict[str, Any]]], missions: int) -> int:
    """How many runs of each mission ``results`` holds (`fly`'s ``repeats``)."""
    return len(next(iter(results.values()))) // missions


def _run_labels(docs: Sequence[dict[str, Any]], runs: int) -> tuple[list[str], list[str]]:
    """The region and the truth-field group of each of ``runs`` runs of world missions ``docs``."""
    return (_tile([mission_region(i, "world") for i in range(len(docs))], runs),
            _tile([truth_group(d) for d in docs], runs))


def _count_header(repeats: int) -> str:
    return "Runs" if repeats > 1 else "Missions"


def _repeat_note(missions: int, repeats: int) -> tuple[str, ...]:
    if repeats == 1:
        return ()
    return (f"Each of the {missions} missions flown {repeats} times, with run seeds seed + i + r·10⁶ "
            f"(r = 0..{repeats - 1}): the cells count runs.",)


def _median_cell(values: Sequence[float], digits: int = 3) -> str:
    finite = [v for v in values if v is not None and math.isfinite(v)]
    return f"{np.median(finite):.{digits}f}" if finite else "—"


PLACEMENT_NOTE = (f"Anomalies at the start: the made-up anomalies depart from the main field by more "
                  f"than {ANOMALY_NT:.0f} nT at the start (sea level, the mission's epoch), wherever "
                  f"else they do; at the destination: there and not at the start; on the way only: "
                  f"at neither (a storm, which begins after the start, is on the way); none: no "
                  f"made-up anomalies.")

CRUST_NOTE = ("Real crust: NOAA's WMMHR2025 degrees 16-133 added to every mission's main field; "
              "the control keeps it (part of the real field) and removes only the made-up "
              "anomalies, so \"without anomalies\" means without those.")


def _control_header(crust: bool) -> str:
    kept = " (crust kept)" if crust else ""
    return f"Success without the anomalies{kept} [95% CI]"


def _crust_title(crust: bool) -> str:
    return ", over the real crust (WMMHR2025)" if crust else ""


def robustness_table(results: dict[str, list[dict[str, Any]]], straight: Sequence[float],
                     control: dict[str, list[dict[str, Any]]] | None = None, crust: bool = False
                     ) -> Table:
    """Per method: success rate with its Wilson 95% CI, the distance over the straight line, the
    median miss, and (with ``control``) the success rate on the same routes and noise without
    the anomalies; ``crust``: the missions carry the real crust (name, title and notes say so)."""
    repeats = _repeats(results, len(straight))
    rows = []
    for m, recs in results.items():
        ratio = _ratios(recs, straight)
        st = summarize(ratio)
        rows.append((method_label(m), str(len(recs)), _rate_cell(recs),
                     f"{st.mean:.3f} ± {st.std:.3f}" if st.n > 1 else "—", _median_cell(ratio),
                     _median_cell([as_float(r.get("miss_km")) for r in recs], 1),
                     _rate_cell(recs, "arrived"), *((_rate_cell(control[m]),) if control else ())))
    header = ("Method", _count_header(repeats), "Reached [95% CI]", "Distance / straight line (mean ± std)",
              "Median ratio", "Median miss (km)", "Arrived [95% CI]",
              *((_control_header(crust),) if control else ()))
    return Table(f"robustness{CRUST_SUFFIX if crust else ''}",
                 f"Robustness: random missions, random anomalies, sensor noise{_crust_title(crust)}",
                 header, tuple(rows),
                 ("Distance ratio over reached missions only.", ARRIVED_NOTE,
                  "Miss: the truth distance from the arrival to the destination (UTM), every mission.",
                  "Without the anomalies: the same routes, noise and seeds with the anomalies removed "
                  "(what the anomalies cost, apart from the route's geometry).",
                  *((CRUST_NOTE,) if crust else ()), *_repeat_note(len(straight), repeats)))


def world_tables(results: dict[str, list[dict[str, Any]]], straight: Sequence[float],
                 docs: Sequence[dict[str, Any]], control: dict[str, list[dict[str, Any]]] | None = None,
                 name: str = "robustness-world") -> tuple[Table, Table, Table]:
    """Three tables over world missions ``docs``: per region and method (then every region), per
    truth-field group and method, and per placement of the anomalies (`anomaly_placement`) and
    method; cells as `robustness_table`'s, medians for the ratio.
    Missions with the real crust (`with_crust`) add a note; "without anomalies" counts the
    made-up ones only."""
    repeats = _repeats(results, len(docs))
    runs = repeats * len(docs)
    regions, groups = _run_labels(docs, runs)
    straight = _tile(straight, runs)
    crust = any(_crust_of(d) for d in docs)
    header = ("Method", _count_header(repeats), "Reached [95% CI]", "Median distance / straight line",
              "Median miss (km)", "Arrived [95% CI]", *((_control_header(crust),) if control else ()))
    clean = sum(not has_made_up_anomalies(d) for d in docs)
    same = " (their control is the same mission)" if control else ""
    notes = (f"{len(docs)} missions, {clean} of them without anomalies{same}; \"{WITH_ANOMALIES}\": "
             f"the other {len(docs) - clean}, all regions; distance ratio over "
             "reached missions, miss (truth distance from the arrival to the destination, UTM) over "
             "every mission.", ARRIVED_NOTE,
             "Truth field: the training field is WMM2020 at 2021.0 (what the learned navigators were "
             "trained and calibrated on); other: IGRF-14, WMM2025 or WMM2020 at another epoch.",
             *((CRUST_NOTE,) if crust else ()), *_repeat_note(len(docs), repeats))

    made_up = _tile([has_made_up_anomalies(d) for d in docs], runs)

    def rows(labels: Sequence[str], order: Sequence[str]) -> tuple[tuple[str, ...], ...]:
        out = []
        for label in order:
            pick = [i for i, x in enumerate(labels) if _in_row(label, x, made_up[i])]
            if not pick:
                continue
            for m, recs in results.items():
                mine = [recs[i] for i in pick]
                out.append((label, method_label(m), str(len(pick)), _rate_cell(mine),
                            _median_cell(_ratios(mine, [straight[i] for i in pick])),
                            _median_cell([as_float(r.get("miss_km")) for r in mine], 1),
                            _rate_cell(mine, "arrived"),
                            *((_rate_cell([control[m][i] for i in pick]),) if control else ())))
        return tuple(out)

    by_region = Table(name, "World robustness: per ocean region (random missions, anomalies, noise)"
                      + _crust_title(crust), ("Region", *header),
                      rows(regions, [*WORLD_REGIONS, "all", WITH_ANOMALIES]),
                      notes)
    by_field = Table(f"{name}-fields", "World robustness: per truth field (main-field model and epoch)"
                     + _crust_title(crust), ("Truth field", *header),
                     rows(groups, ["training field", "other model/epoch"]), notes)
    placement = _tile([anomaly_placement(d) for d in docs], runs)
    by_placement = Table(f"{name}-placement", "World robustness: per placement of the anomalies"
                         + _crust_title(crust), ("Anomalies", *header), rows(placement, PLACEMENTS),
                         (PLACEMENT_NOTE, *notes))
    return by_region, by_field, by_placement


def why_table(results: dict[str, list[dict[str, Any]]], name: str, title: str,
              control: dict[str, list[dict[str, Any]]] | None = None) -> Table:
    """Per method (and, with ``control``, again on the missions without their anomalies), the
    missions that did not arrive and, for each of `geomagnav.sim.diagnosis`'s `REASONS`, how
    many of them name it in their ``why`` (a mission naming several counts under each)."""
    rows = []
    for label, group in (("with anomalies", results), ("without anomalies", control or {})):
        for m, recs in group.items():
            failed = [r for r in recs if not r.get("arrived")]
            kinds = [{reason_of(w) for w in r.get("why", ())} for r in failed]
            rows.append((label, method_label(m), f"{len(failed)}/{len(recs)}",
                         *(str(sum(k in ks for ks in kinds)) for k in REASONS)))
    return Table(f"{name}-why", f"{title}: why the missions that did not arrive failed",
                 ("Missions", "Method", "Not arrived", *(k[0].upper() + k[1:] for k in REASONS)), tuple(rows),
                 ("Told from the truth field after each run (`geomagnav.sim.diagnosis`): an anomaly is "
                  "a departure of more than 100 nT from the main field at the start, the destination "
                  "or a reading on the way (storms apart); a storm, one that has moved the field at the "
                  "destination beyond ε of its signature by the leg's end; a weak gradient, one a cruise "
                  "move cannot resolve through the magnetometer's noise; a stop below the noise, a "
                  "component that F <= ε needs closer to the destination's than its noise allows; an "
                  "ambiguous signature, a stop (F <= ε) short of the arrival radius; no limit of the "
                  "field, none of these, so the navigator's own headings failed. A mission naming "
                  "several reasons counts under each.", ARRIVED_NOTE,
                  *(("Without anomalies: the same missions with their made-up anomalies removed (the "
                     "controls).",) if control else ())))


def plot_robustness(path: Path, results: dict[str, list[dict[str, Any]]], straight: Sequence[float],
                    control: dict[str, list[dict[str, Any]]] | None = None) -> Path:
    """Success rate (with Wilson CI; hatched: without the anomalies) and the distribution of the
    distance ratio per method."""
    from geomagnav.experiments import figures as F

    plt = F.plt
    methods = list(results)
    with plt.rc_context(F.STYLE):
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.6))
        sets = [(results, 0.0, "with anomalies", None)]
        if control:
            sets = [(results, -0.2, "with anomalies", None), (control, 0.2, "without", "//")]
        for data, dx, label, hatch in sets:
            rates = [success_rate(r["reached"] for r in data[m]) for m in methods]
            a1.bar(np.arange(len(methods)) + dx, [100 * r[0] for r in rates], width=0.4 if control else 0.8,
                   yerr=np.array([[100 * (r[0] - r[1]) for r in rates], [100 * (r[2] - r[0]) for r in rates]]),
                   capsize=3, color=[F.method_color(m, i) for i, m in enumerate(methods)], alpha=0.85,
                   hatch=hatch, edgecolor="k" if hatch else None, label=label)
        if control:
            a1.legend(loc="lower right")
        a1.set_xticks(range(len(methods)), [method_label(m) for m in methods], rotation=20)
        a1.set_ylabel("success rate (%)")
        a1.set_ylim(0, 105)
        ratios = [_ratios(results[m], straight) or [np.nan] for m in methods]
        a2.boxplot(ratios, showfliers=True)
        a2.set_xticks(range(1, len(methods) + 1), [method_label(m) for m in methods], rotation=20)
        a2.axhline(1.0, color="k", ls="--", lw=1)
        a2.set_ylabel("distance / straight line (reached)")
        repeats = _repeats(results, len(straight))
        fig.suptitle(f"Robustness over {len(straight)} random missions"
                     + (f", {repeats} runs each" if repeats > 1 else ""))
        fig.tight_layout()
        return F.save(fig, path)


def plot_world(path: Path, results: dict[str, list[dict[str, Any]]], docs: Sequence[dict[str, Any]]) -> Path:
    """Success rate (%) per region, over all, over the missions with made-up anomalies, and per
    truth-field group (rows) and method (columns), as annotated heat maps."""
    from geomagnav.experiments import figures as F

    plt = F.plt
    methods = list(results)
    repeats = _repeats(results, len(docs))
    regions, groups = _run_labels(docs, repeats * len(docs))
    made_up = _tile([has_made_up_anomalies(d) for d in docs], repeats * len(docs))
    panels = []
    for labels, order in ((regions, [*WORLD_REGIONS, "all", WITH_ANOMALIES]),
                          (groups, ["training field", "other model/epoch"])):
        counts = {g: sum(_in_row(g, x, m) for x, m in zip(labels, made_up)) for g in order}
        order = [g for g in order if counts[g] or g == "all"]
        grid = np.array([[100 * success_rate(r["reached"] for i, r in enumerate(results[m])
                                             if _in_row(g, labels[i], made_up[i]))[0] for m in methods]
                         for g in order])
        panels.append((grid, [f"{g} ({counts[g]})" for g in order]))
    with plt.rc_context({**F.STYLE, "axes.grid": False}):
        fig, axes = plt.subplots(2, 1, figsize=(1.1 * len(methods) + 3, 6.8), layout="constrained",
                                 gridspec_kw={"height_ratios": [len(panels[0][1]), len(panels[1][1])]})
        for ax, (grid, labels) in zip(axes, panels):
            im = ax.imshow(grid, cmap="RdYlGn", vmin=0, vmax=100, aspect="auto")
            for (r, c), v in np.ndenumerate(grid):
                ax.text(c, r, "—" if np.isnan(v) else f"{v:.0f}", ha="center", va="center", fontsize=8)
            ax.set_yticks(range(len(labels)), labels)
            ax.set_xticks(range(len(methods)), [method_label(m) for m in methods], rotation=20)
        fig.colorbar(im, ax=axes, label="success rate (%)", shrink=0.8)
        fig.suptitle(f"World robustness over {len(docs)} random missions"
                     + (f", {repeats} runs each" if repeats > 1 else "") + ": success rate (%)")
        return F.save(fig, path)


def mission_docs(missions: int, seed: int, regions: str = "paper", crust: bool = False
                 ) -> list[dict[str, Any]]:
    """The scenario mappings of missions 0..``missions``-1 of ``seed`` for ``regions``; with
    ``crust``, each `with_crust`."""
    if regions not in REGION_SETS:
        raise InputError(f"unknown --regions {regions!r}; available: {', '.join(REGION_SETS)}")
    make = random_mission if regions == "paper" else world_mission
    docs = [make(i, seed) for i in range(missions)]
    return [with_crust(d) for d in docs] if crust else docs


def write_missions(root: Path, missions: int, seed: int, control: bool = True, regions: str = "paper",
                   crust: bool = False) -> dict[str, list[tuple[str, str | None]]]:
    """Write missions 0..``missions``-1 of ``seed`` (and, with ``control``, each without its
    made-up anomalies, suffix ``-control``; the crust stays) to ``root/missions``; suffix →
    [(path, content hash)]."""
    return _write_docs(root, mission_docs(missions, seed, regions, crust), control)


def _mission_toml(doc: dict[str, Any]) -> str:
    """A mission file: ``doc`` as TOML, without an empty ``anomaly`` list."""
    return toml_text({k: v for k, v in doc.items() if k != "anomaly" or v})


def _write_docs(root: Path, docs: Sequence[dict[str, Any]], control: bool
                ) -> dict[str, list[tuple[str, str | None]]]:
    variants = {"": list(docs)}
    if control:
        variants["-control"] = [{**d, "name": d["name"] + "-control", "anomaly": _crust_of(d)}
                                for d in docs]
    return {suffix: [resolve_mission(str(fileio.atomic_write_text(fileio.safe_path(root, f"missions/{d['name']}.toml"),
                                                              _mission_toml(d))), None) for d in group]
            for suffix, group in variants.items()}


def _check_methods(methods: Sequence[str]) -> None:
    unknown = [m for m in methods if m not in available_navigators()]
    if unknown:
        raise InputError(f"unknown method {unknown[0]!r}; available: {', '.join(available_navigators())}")


def fly(root: Path, docs: Sequence[dict[str, Any]], seed: int, methods: Sequence[str],
        model_dir: str | None, control: bool = True, *, backend: str = "processes",
        workers: int | None = None, scheduler: str | None = None, progress: bool = True,
        desc: str = "robustness", repeats: int = 1
        ) -> tuple[dict[str, dict[str, list[dict[str, Any]]]], list[float]]:
    """Write ``docs`` (and their controls) as mission files under ``root`` and fly every method
    ``repeats`` times on each (repeat r of mission i with run seed ``seed + i + r·``
    `REPEAT_SEED_STRIDE`); returns (suffix → method → results, repeat-major in mission order,
    the missions' straight lines)."""
    from geomagnav.experiments.reproduce import LEARNED, model_context, model_overrides, straight_line_km

    ctx = model_context(model_dir)
    tasks: dict[str, dict[str, list[Task]]] = {}
    for suffix, files in _write_docs(root, docs, control).items():
        tasks[suffix] = {m: [Task(path, m, seed + i + r * REPEAT_SEED_STRIDE, model_overrides(m, model_dir),
                                  scenario_sha256=sha, context=ctx if m in LEARNED else None)
                             for r in range(repeats) for i, (path, sha) in enumerate(files)]
                         for m in methods}
    straight = [straight_line_km(t.scenario) for t in tasks[""][methods[0]][:len(docs)]]
    everything = [t for per in tasks.values() for ts in per.values() for t in ts]
    results, _ = run_tasks(everything, root, backend=backend, workers=workers,
                           scheduler=scheduler, progress=progress, desc=desc)
    per = {s: {m: [results[t.key] for t in ts] for m, ts in group.items()} for s, group in tasks.items()}
    return per, straight


def run_robustness(out: str | Path, missions: int = 100, seed: int = 0,
                   methods: Sequence[str] = DEFAULT_METHODS, backend: str = "processes",
                   workers: int | None = None, progress: bool = True,
                   scheduler: str | None = None, control: bool = True, regions: str = "paper",
                   crust: bool = False, repeats: int = 1) -> tuple[list[Table], Path]:
    """Write the missions, fly every method on each (and, with ``control``, on the same missions
    without their made-up anomalies), and write the tables and the figure: ``robustness.*`` for
    the paper's region, ``robustness-world.*``, ``robustness-world-fields.*`` and
    ``robustness-world-placement.*`` for ``world``; with ``crust`` (every mission over the real
    crust, `with_crust`) ``robustness-crust.*`` and ``robustness-world-crust[-fields,
    -placement].*``; each with its
    ``-why`` table (`why_table`). ``repeats``: runs per mission, each with its own noise (`fly`)."""
    from geomagnav.experiments.reproduce import LEARNED, ensure_model

    if missions < 1:
        raise InputError(f"--missions must be >= 1, got {missions}")
    if repeats < 1:
        raise InputError(f"--repeats must be >= 1, got {repeats}")
    docs = mission_docs(missions, seed, regions, crust)
    _check_methods(methods)
    cores = check_backend(backend, scheduler, workers)
    root = fileio.output_dir(out)
    model_dir = None
    if any(m in LEARNED for m in methods):
        model_dir, _ = ensure_model(root, None, False, cores)
    per, straight = fly(root, docs, seed, methods, model_dir, control, backend=backend,
                        workers=workers, scheduler=scheduler, progress=progress, repeats=repeats)
    suffix = CRUST_SUFFIX if crust else ""
    if regions == "paper":
        tables = [robustness_table(per[""], straight, per.get("-control"), crust),
                  why_table(per[""], f"robustness{suffix}", "Robustness" + _crust_title(crust),
                            per.get("-control"))]
        fig = plot_robustness(root / f"robustness{suffix}.png", per[""], straight, per.get("-control"))
    else:
        tables = [*world_tables(per[""], straight, docs, per.get("-control"), f"robustness-world{suffix}"),
                  why_table(per[""], f"robustness-world{suffix}", "World robustness" + _crust_title(crust),
                            per.get("-control"))]
        fig = plot_world(root / f"robustness-world{suffix}.png", per[""], docs)
    for table in tables:
        fileio.atomic_write_text(root / f"{table.name}.md", table.markdown())
        fileio.atomic_write_text(root / f"{table.name}.csv", table.csv())
    return tables, fig


def world_report(root: Path, missions: int, seed: int, methods: Sequence[str], model_dir: str | None,
                 *, backend: str = "processes", workers: int | None = None,
                 scheduler: str | None = None, progress: bool = True) -> tuple[list[Table], list[Any]]:
    """The world robustness section of ``geomagnav reproduce``: ``missions`` world missions flown
    by the `WORLD_METHODS` among ``methods`` (without the controls, which would double its time),
    into ``root`` (missions/, runs/, tables/, figures/); returns its four tables (per region, per
    truth field, per placement of the anomalies, why the failures failed) and one figure (`report.Figure`)."""
    from geomagnav.experiments.report import Figure

    chosen = [m for m in WORLD_METHODS if m in methods]
    docs = mission_docs(missions, seed, "world")
    per, straight = fly(root, docs, seed, chosen, model_dir, False, backend=backend, workers=workers,
                        scheduler=scheduler, progress=progress, desc="world robustness")
    label = (f"beyond the paper, {missions} missions of seed {seed}; `geomagnav bench robustness "
             f"--regions world` flies 100 and their controls")
    tables = [Table(t.name, f"{t.title}; {label}", t.header, t.rows, t.notes)
              for t in (*world_tables(per[""], straight, docs, None, "world-robustness"),
                        why_table(per[""], "world-robustness", "World robustness"))]
    for t in tables:
        fileio.atomic_write_text(root / "tables" / f"{t.name}.md", t.markdown())
        fileio.atomic_write_text(root / "tables" / f"{t.name}.csv", t.csv())
    path = plot_world(root / "figures" / "world_robustness.png", per[""], docs)
    return tables, [Figure("world-robustness", path, f"World robustness ({label}): success rate per "
                           f"ocean region and per truth field, with anomalies.")]
