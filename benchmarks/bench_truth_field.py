"""Does the truth field's model or epoch cost a navigator, on the same missions? A paired test.

`geomagnav bench robustness --regions world` gives one world mission in three another main
field (IGRF-14, WMM2025, or WMM2020 at a later epoch) than the learned networks' training field
(WMM2020 at 2021.0), and reports success per group; but the groups are different missions. Here
each world mission of ``--seed`` with another field, and its control (without its made-up
anomalies), is flown twice per run seed: on its own field, and on the training field (``[field]
model = "wmm2020"``, ``mission.epoch = 2021.0``), the same route, anomalies, noise and run seed
(seed + i + r·10⁶ for repeat r, as ``--repeats`` flies them). A mission whose storms are dated in
decimal years cannot move to another epoch and is left out of both arms (counted).

Run:  .venv/bin/python benchmarks/bench_truth_field.py [--seed 3000] [--missions 100] [--repeats 5]
      [--methods attention-dr,broyden] [--workers 2]
"""

from __future__ import annotations

import argparse
import os
import time
import warnings
from collections import Counter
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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=3000)
    ap.add_argument("--missions", type=int, default=100)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--methods", default="attention-dr,broyden")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    a = ap.parse_args()
    import tomllib

    t0 = time.perf_counter()
    with TemporaryDirectory() as tmp:
        files = [p for entries in write_missions(Path(tmp), a.missions, a.seed, regions="world").values()
                 for p, _ in entries]
        jobs = []
        for path in sorted(files):
            doc = tomllib.loads(Path(path).read_text())
            if (doc["field"]["model"], doc["mission"]["epoch"]) == TRAINING_FIELD:
                continue
            index = int(Path(path).stem.split("-")[1])
            for method in a.methods.split(","):
                for r in range(a.repeats):
                    for swap in (False, True):
                        jobs.append((path, method, a.seed + index + r * REPEAT_SEED_STRIDE, swap))
        with ProcessPoolExecutor(a.workers) as pool:
            results = list(pool.map(_fly, jobs, chunksize=4))
    fixed = {name for name, _, _, reached in results if reached is None}
    reached, runs = Counter(), Counter()
    for name, method, swap, ok in results:
        if name not in fixed:
            key = (method, "without anomalies" if name.endswith("-control.toml") else "with anomalies", swap)
            reached[key] += ok
            runs[key] += 1
    kept = len({name for name, *_ in results} - fixed)
    print(f"world seed {a.seed}: {kept} mission files with another truth field flown, {len(fixed)} left out "
          f"(storms dated by the epoch); {a.repeats} run seeds each; {time.perf_counter() - t0:.0f} s")
    print("| method | missions | own field | training field |\n|---|---|---|---|")
    for method, kind in sorted({(m, k) for m, k, _ in runs}):
        own, train = (method, kind, False), (method, kind, True)
        print(f"| {method} | {kind} | {reached[own]}/{runs[own]} ({100 * reached[own] / runs[own]:.1f}%) "
              f"| {reached[train]}/{runs[train]} ({100 * reached[train] / runs[train]:.1f}%) |")


if __name__ == "__main__":
    main()
