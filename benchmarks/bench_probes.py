"""attention-dr's probe moves: the meridian probes against Algorithm 1's north-then-east, in
flight and in the survey the network was trained on.

Flies attention-dr with each probe setting on random missions of `geomagnav bench robustness`
(``--sets``: region and seed of mission 0; each mission with its anomalies and without them)
and on the paper's scenarios (seeds 0..``--seeds``-1), with the shipped network (its survey flew
the meridian probes, 30°) and with the geomagnav preset retrained with Algorithm 1's probes in its
survey (same seed; cached in ``--out``). Prints one Markdown table: success and the median km over
the straight line of the reached missions, and on the paper scenarios success, steps and km at
seed 0 and the mean steps and km of the reached seeds.

Run:  .venv/bin/python benchmarks/bench_probes.py [--sets world:0,world:1000,paper:0] [--seeds 10]
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from bench_ladder import _data, _fly, train_cached  # _fly: one run (scenario, navigator, parameters, seed) → reached, steps, km, straight km
from geomagnav.experiments.robustness import write_missions

MERIDIAN = {"probes": "meridian", "probe_spread_deg": 30.0}
VARIANTS = {  # label: (the survey's probes, the flight's settings)
    "meridian, 30° (default)": ("meridian", {}),
    "meridian, 45°": ("meridian", {"probe_spread_deg": 45.0}),
    "north-east": ("meridian", {"probes": "north-east"}),
    "north-east, survey north-east (the default before)": ("north-east", {}),
    "meridian, 30°, survey north-east": ("north-east", MERIDIAN),
}


def north_east_survey(out: Path) -> Path:
    """The geomagnav preset trained with Algorithm 1's probes in its survey (trained unless its
    sidecar in ``out`` has this config)."""
    from geomagnav.learning.config import load_training_config

    directory = out / "survey-north-east"
    train_cached(_data(load_training_config(preset="geomagnav"), probes="north-east"), directory)
    return directory


def _random_cell(runs) -> str:
    ratio = [km / s for ok, _, km, s in runs if ok]
    return f"{sum(r[0] for r in runs)}/{len(runs)} ({np.median(ratio):.3f})" if ratio else f"0/{len(runs)}"


def _paper_cell(runs) -> str:
    ok = [r for r in runs if r[0]]
    first = f"{runs[0][1]}, {runs[0][2]:.1f} km" if runs[0][0] else "not reached"
    mean = f"; reached {np.mean([r[1] for r in ok]):.1f}, {np.mean([r[2] for r in ok]):.1f} km" if ok else ""
    return f"{len(ok)}/{len(runs)}; seed 0 {first}{mean}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sets", default="world:0,world:1000,paper:0", help="region:seed,... of 100-mission sets")
    ap.add_argument("--missions", type=int, default=100)
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--out", type=Path, default=Path("/tmp/geomagnav-probes"))
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    t0 = time.perf_counter()
    sets = [(region, int(seed)) for region, seed in (s.split(":") for s in a.sets.split(","))]
    files = {(region, seed): write_missions(a.out / f"{region}-{seed}", a.missions, seed, regions=region)
             for region, seed in sets}
    header = [f"{region} seed {seed}{kind}" for region, seed in sets for kind in (", anomalies", ", without")]
    header += ["paper-clean", "paper-anomaly"]
    rows = []
    with ProcessPoolExecutor(a.workers) as pool:
        models = {"meridian": {}, "north-east": {"model": str(north_east_survey(a.out))}}
        for label, (survey, flight) in VARIANTS.items():
            params = {**models[survey], **flight}
            cells = []
            for region, seed in sets:
                for suffix in ("", "-control"):
                    jobs = [(path, "attention-dr", params, seed + i) for i, (path, _) in enumerate(files[(region, seed)][suffix])]
                    cells.append(_random_cell(list(pool.map(_fly, jobs))))
            for scenario in ("paper-clean", "paper-anomaly"):
                cells.append(_paper_cell(list(pool.map(_fly, [(scenario, "attention-dr", params, s) for s in range(a.seeds)]))))
            rows.append((label, *cells))
            print(" | ".join(rows[-1]), flush=True)
    print("\n| probes | " + " | ".join(header) + " |\n|---|" + "---|" * len(header))
    for r in rows:
        print("| " + " | ".join(r) + " |")
    print(f"\n{time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
