"""Does the truth field's model or epoch cost a navigator, on the same missions? A paired test.

`geomagnav bench robustness --regions world` gives one world mission in three another main
field (IGRF-14, WMM2025, or WMM2020 at a later epoch) than the learned networks' training field
(WMM2020 at 2021.0), and reports success per group; but the groups are different missions. Here
each world mission of each of ``--seeds`` with another field, and its control (without its made-up
anomalies), is flown twice per run seed: on its own field, and on the training field (``[field]
model = "wmm2020"``, ``mission.epoch = 2021.0``), the same route, anomalies, noise and run seed
(seed + i + r·10⁶ for repeat r, as ``--repeats`` flies them). A mission whose storms are dated in
decimal years cannot move to another epoch and is left out of both arms (counted). Each row
gives the runs reached in each arm, those reached in one arm only, and McNemar's exact p-value
(`geomagnav.experiments.stats.paired_success`); with several seeds, a last block pools them.

Run:  .venv/bin/python benchmarks/bench_truth_field.py [--seeds 0,1000,2000,3000] [--missions 100]
      [--repeats 5] [--methods attention-dr,broyden] [--workers 2]
"""

from __future__ import annotations

import argparse
import os
import time
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from tempfile import TemporaryDirectory

from geomagnav.experiments.robustness import REPEAT_SEED_STRIDE, TRAINING_FIELD, write_missions

SWAP = {"field.model": TRAINING_FIELD[0], "mission.epoch": TRAINING_FIELD[1]}


def _fly(job: tuple[str, str, int, bool]) -> tuple[str, str, bool, bool | None]:
    """(mission file name, method, swapped, reached; None when the mission cannot move epoch)."""
    import torch

    from geomagnav.core.errors import ConfigError
    from geomagnav.experiments.run import run_scenario

    torch.set_num_threads(1)
    path, method, seed, swap = job
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            result = run_scenario(path, method, seed, SWAP if swap else None, warn_domain=False)[1]
        except ConfigError:
            return Path(path).name, method, swap, None
    return Path(path).name, method, swap, result.reached


def _rows(label: str, pairs: dict) -> list[str]:
    """Table rows of the paired results ``pairs`` ((method, kind) → [(own, training)])."""
    from geomagnav.experiments.stats import paired_success

    out = []
    for (method, kind), runs in sorted(pairs.items()):
        r = paired_success(runs)
        out.append(f"| {label} | {method} | {kind} | {r.first}/{r.n} ({100 * r.first / r.n:.1f}%) "
                   f"| {r.second}/{r.n} ({100 * r.second / r.n:.1f}%) | {r.first_only} | {r.second_only} "
                   f"| {r.p_value:.2f} |")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="3000", help="world seeds, comma-separated")
    ap.add_argument("--missions", type=int, default=100)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--methods", default="attention-dr,broyden")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    a = ap.parse_args()
    import tomllib

    seeds = [int(v) for v in a.seeds.split(",")]
    t0 = time.perf_counter()
    with TemporaryDirectory() as tmp:
        jobs, seed_of, where = [], [], {}
        for seed in seeds:
            files = [p for entries in write_missions(Path(tmp) / str(seed), a.missions, seed, regions="world").values()
                     for p, _ in entries]
            for path in sorted(files):
                doc = tomllib.loads(Path(path).read_text())
                if (doc["field"]["model"], doc["mission"]["epoch"]) == TRAINING_FIELD:
                    continue
                index = int(Path(path).stem.split("-")[1])
                where[Path(path).name, seed] = path
                for method in a.methods.split(","):
                    for r in range(a.repeats):
                        for swap in (False, True):
                            jobs.append((path, method, seed + index + r * REPEAT_SEED_STRIDE, swap))
                            seed_of.append(seed)
        with ProcessPoolExecutor(a.workers) as pool:
            results = list(pool.map(_fly, jobs, chunksize=4))
    arms: dict = {}
    for seed, (_, _, run_seed, _), (name, method, swap, ok) in zip(seed_of, jobs, results):
        arms.setdefault((seed, name, method, run_seed), {})[swap] = ok
    fixed = {(seed, name) for (seed, name, *_), arm in arms.items() if None in arm.values()}
    pairs: dict = {}
    for (seed, name, method, _), arm in arms.items():
        if (seed, name) not in fixed:
            kind = "without anomalies" if name.endswith("-control.toml") else "with anomalies"
            pairs.setdefault(seed, {}).setdefault((method, kind), []).append((arm[False], arm[True]))
    print(f"world seeds {a.seeds}: {len(where) - len(fixed)} mission files with another truth field flown, "
          f"{len(fixed)} left out (storms dated by the epoch); {a.repeats} run seeds each; "
          f"{time.perf_counter() - t0:.0f} s")
    print("| seed | method | missions | own field | training field | own field only | training field only "
          "| McNemar p |\n|---|---|---|---|---|---|---|---|")
    for seed in seeds:
        print("\n".join(_rows(str(seed), pairs.get(seed, {}))))
    if len(seeds) > 1:
        pooled: dict = {}
        for by_kind in pairs.values():
            for key, runs in by_kind.items():
                pooled.setdefault(key, []).extend(runs)
        print("\n".join(_rows("all", pooled)))


if __name__ == "__main__":
    main()
